// The constructed traps of tests/execution/path_traps_test.cpp executed end to end in the
// MuJoCo world with whole-arm contact (sim/mujoco_world.h arm_contact): perception of
// rendered Kinect frames, planning, motion. Each trap is first shown to be one in MuJoCo
// (executed unchecked, the world reports contacts), then executed checked: refused before
// anything moves, or run with no contact at all (docs/safety.md "Constructed traps").
// The third trap, the other arm parked in the way, has no MuJoCo counterpart: the model
// makes no contact between the arms (mujoco_world.h), so only path_traps_test's geometric
// check judges it.
#include <algorithm>
#include <iostream>
#include <random>

#include "pbd/planning/collision.h"
#include "pbd/planning/kinematics.h"
#include "pbd/sim/sim_robot.h"
#include "sim_pipeline.h"
#include "util/arm_traps.h"
#include "util/test_util.h"

namespace pbd::apps {
namespace {

#if PBD_WITH_MUJOCO && PBD_WITH_COLLISION

constexpr double kTableTop = 0.70;  // the scenes below
constexpr double kTool = 0.18;      // tool point ahead of the wrist (PR2)

// The table of datasets/scenes/tabletop.json, and `objects` (scene JSON) on it.
sim::World sceneWith(const std::string& objects) {
  sim::World w;
  const std::string text = R"({"name": "trap", "table": {"center": [0.80, 0.0, 0.70], "size": [0.70, 1.20]},
                               "objects": [)" + objects + "]}";
  EXPECT_THAT(sim::parseWorld(text, "trap", &w), IsOk());
  return w;
}

// Every contact event the world reported: an object pushed (by a hand or an arm link) or
// an arm link in the table top (one event per arm sample it is in). The traps intend none.
std::vector<std::string> contactsOf(const std::vector<sim::WorldEvent>& events) {
  std::vector<std::string> out;
  for (const sim::WorldEvent& e : events)
    if (e.kind == sim::WorldEvent::Kind::kPushed || e.kind == sim::WorldEvent::Kind::kArmInTable)
      out.push_back(e.object + " by " + (e.detail.empty() ? std::string(toString(e.arm)) + " hand" : e.detail));
  return out;
}

// The distinct pairs of `contacts`, joined.
std::string joined(std::vector<std::string> contacts) {
  std::sort(contacts.begin(), contacts.end());
  contacts.erase(std::unique(contacts.begin(), contacts.end()), contacts.end());
  std::string s;
  for (const auto& x : contacts) s += (s.empty() ? "" : "; ") + x;
  return s;
}


class SafetyTrapsInMujocoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_THAT(sim::SimRobot::create(rig.robot, &robot), IsOk());
    rig.physics = Physics::kMujoco;
    rig.mujoco.arm_contact = true;
    rig.refine_objects = false;
  }

  // The right gripper pointing down, its tool point at (x, y, table top + h); the left
  // hand where it starts.
  Step rightAt(double x, double y, double h) const {
    Step s;
    s.arm(Arm::kRight).pose = makePose(x, y, kTableTop + h + kTool, 0, M_PI / 2, 0);
    s.arm(Arm::kLeft).pose = robot->endEffectorPose(Arm::kLeft);
    return s;
  }

  // Executed unchecked, then checked, in the same world: the unchecked run must touch
  // something (else it is no trap), the checked one is refused before moving or touches
  // nothing. Returns the checked run's contacts (expected empty).
  void expectTrapAvoided(const Action& action, const sim::World& world) {
    SimRigOptions unchecked = rig;
    unchecked.executor.collision_aware = false;
    const SimExecution blind = executeInSim(action, world, unchecked);
    const std::vector<std::string> blind_contacts = contactsOf(blind.events);
    ASSERT_FALSE(blind_contacts.empty()) << "not a trap in MuJoCo: the unchecked run (" << blind.message
                                         << ") touched nothing";
    RecordProperty("unchecked_contacts", static_cast<int>(blind_contacts.size()));
    SimRigOptions checked = rig;
    checked.executor.collision_aware = true;
    const SimExecution safe = executeInSim(action, world, checked);
    const std::vector<std::string> contacts = contactsOf(safe.events);
    EXPECT_TRUE(contacts.empty()) << joined(contacts) << " (unchecked: " << joined(blind_contacts) << ")";
    if (safe.reason != FailureReason::kNone) {
      EXPECT_EQ(safe.execution_failure, ExecutionFailure::kPathCollision) << safe.message;
      EXPECT_FALSE(safe.robot_moved) << safe.message;
    }
    RecordProperty("checked_contacts", static_cast<int>(contacts.size()));
    const std::string verdict = safe.reason == FailureReason::kNone ? "re-planned, ran" : "refused: " + safe.message;
    RecordProperty("checked", verdict);
    // The figures of docs/safety.md "Constructed traps".
    std::cout << "trap " << action.name << ": unchecked " << blind_contacts.size() << " contact event(s) (" << joined(blind_contacts)
              << "), checked " << contacts.size() << " (" << verdict << ")\n";
  }

  SimRigOptions rig;
  std::unique_ptr<sim::SimRobot> robot;
};

TEST_F(SafetyTrapsInMujocoTest, ATallBoxBetweenTwoKeyframesIsNotKnockedOver) {
  // 30 cm tall, 20 cm from either keyframe's tool point (8 cm above the table): the hand's
  // straight joint-space move between them sweeps through it.
  const sim::World world =
      sceneWith(R"({"name": "tall box", "shape": "box", "size": [0.06, 0.06, 0.30], "position": [0.60, -0.25]})");
  Action action;
  action.name = "sweep";
  action.steps = {rightAt(0.60, -0.45, 0.08), rightAt(0.60, -0.05, 0.08)};
  expectTrapAvoided(action, world);
}

TEST_F(SafetyTrapsInMujocoTest, AnElbowPathThroughTheTableDoesNotEnterIt) {
  // Found by a seeded search (as path_traps_test's): two right-arm keyframes clear of this
  // table by the margin, the straight move between them taking the upper arm, elbow or
  // forearm through the table top, 2 cm deep at least (MuJoCo ignores 5 mm).
  // A scene needs an object: a small block in the far corner, out of every path.
  const sim::World world =
      sceneWith(R"({"name": "block", "shape": "box", "size": [0.04, 0.04, 0.04], "position": [1.05, 0.50]})");
  planning::RobotModel model;
  ASSERT_THAT(planning::RobotModel::fromUrdfFile(rig.robot.urdf_path, &model), IsOk());
  planning::CollisionWorld cw(model);
  std::map<std::string, double> joints = {{"torso_lift_joint", rig.robot.torso_height}};
  const std::vector<double> left = robot->armJointPositions(Arm::kLeft);
  const planning::ChainModel& right = robot->armChain(Arm::kRight);
  for (std::size_t j = 0; j < robot->armChain(Arm::kLeft).jointNames().size(); ++j)
    joints[robot->armChain(Arm::kLeft).jointNames()[j]] = left[j];
  ASSERT_THAT(cw.setJointPositions(joints), IsOk());
  const double thickness = world.table.thickness;
  ASSERT_THAT(cw.addBox("table",
                        cw.linkPose("base_link") * world.table.pose * Eigen::Translation3d(0, 0, -0.5 * thickness),
                        Eigen::Vector3d(world.table.size.x(), world.table.size.y(), thickness)),
              IsOk());
  planning::ArmCollisionChecker checker(cw, right);
  auto deepInTable = [&](const Eigen::VectorXd& q) {
    std::string what;
    const bool arm_link = checker.minimumDistance(q, &what) < -0.02 &&
                          (what.rfind("r_upper_arm", 0) == 0 || what.rfind("r_elbow", 0) == 0 ||
                           what.rfind("r_forearm", 0) == 0);
    return arm_link && what.find("table") != std::string::npos;
  };
  std::mt19937_64 rng(11);
  Action action;
  for (int attempt = 0; attempt < 5000 && action.steps.empty(); ++attempt) {
    const Eigen::VectorXd qa = test::randomConfiguration(right, rng), qb = test::randomConfiguration(right, rng);
    if (checker.inCollision(qa, true) || checker.inCollision(qb, true)) continue;
    bool through = false;
    for (int i = 1; i < 50 && !through; ++i) through = deepInTable(qa + (qb - qa) * (i / 50.0));
    if (!through) continue;
    action = test::rightArmMoveBetween("elbow", right, robot->torsoPose(), robot->endEffectorPose(Arm::kLeft), qa, qb);
  }
  ASSERT_FALSE(action.steps.empty()) << "no elbow trap found";
  expectTrapAvoided(action, world);
}

#endif

}  // namespace
}  // namespace pbd::apps
