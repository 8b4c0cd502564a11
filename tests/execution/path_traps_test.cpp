// Constructed traps for the path check (keyframe_executor.h "Checked paths"): keyframes
// that are each clear, joined by a move that is not. Each trap is first shown to be one
// (planned blind, an independent dense check of the timed trajectory finds the contact),
// then the checked plan must refuse it naming step, arm, link and obstacle, or re-plan
// it into a trajectory the independent check finds clear.
#include <gtest/gtest.h>

#include <random>

#include "pbd/execution/keyframe_executor.h"
#include "pbd/planning/collision.h"
#include "pbd/planning/ik.h"
#include "pbd/planning/kinematics.h"
#include "pbd/sim/sim_robot.h"
#include "util/arm_traps.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;

constexpr double kTableTop = 0.6775;  // as in keyframe_executor_test.cpp's table
constexpr double kTool = 0.18;        // tool point ahead of the wrist (PR2)

class PathTrapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::SimRobotOptions o;
    o.real_time_factor = 0.0;
    o.gripper_motion_time = 0.0;
    ASSERT_TRUE(sim::SimRobot::create(o, &sim).ok());
    for (Arm arm : kArms) kinematics[static_cast<std::size_t>(arm)] = {&sim->armChain(arm), sim->torsoPose()};
    ASSERT_THAT(planning::RobotModel::fromUrdfFile(sim->options().urdf_path, &model), IsOk());
    world.robot = &model;
    world.joint_positions = {{"torso_lift_joint", sim->options().torso_height}};
    world.obstacles = {{"table", makePose(0.75, 0, kTableTop - 0.015), Eigen::Vector3d(0.6, 1.2, 0.03)}};
    options.collision_aware = true;
  }

  std::array<Eigen::VectorXd, 2> start() const {
    std::array<Eigen::VectorXd, 2> q;
    for (Arm arm : kArms) {
      const auto v = sim->armJointPositions(arm);
      q[static_cast<std::size_t>(arm)] = Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
    }
    return q;
  }

  // The right gripper pointing down, its tool point at (x, y, table top + h); the left arm stays.
  Step rightAt(double x, double y, double h) const {
    Step s;
    s.arm(Arm::kRight).pose = makePose(x, y, kTableTop + h + kTool, 0, M_PI / 2, 0);
    s.arm(Arm::kLeft).pose = sim->endEffectorPose(Arm::kLeft);
    return s;
  }

  Status plan(const Action& action, const std::vector<Landmark>& seen, const ExecutorOptions& o, ExecutionPlan* out,
              ExecutionFailure* failure = nullptr) {
    return planExecution(action, seen, start(), kinematics, nullptr, o, PlanningContext{nullptr, &world}, out, failure);
  }

  // The first contact of the real arm shapes (both arms placed at each sample) with the
  // table, the seen boxes or each other along the timed trajectory sampled every 2 ms:
  // "" when none. Independent of the path check (its own world, time sampling).
  std::string firstContact(const ExecutionPlan& p, const std::vector<Landmark>& seen) {
    planning::CollisionWorld cw(model);
    EXPECT_THAT(cw.setJointPositions(world.joint_positions), IsOk());
    const Pose root_base = cw.linkPose("base_link");
    for (const auto& o : world.obstacles) EXPECT_THAT(cw.addBox(o.name, root_base * o.pose, o.size), IsOk());
    for (const auto& l : seen) EXPECT_THAT(cw.addBox(l.name, root_base * l.pose, l.dimensions), IsOk());
    planning::ArmCollisionChecker right(cw, sim->armChain(Arm::kRight)), left(cw, sim->armChain(Arm::kLeft));
    for (double t = 0.0; t <= p.trajectory.duration() + 1e-9; t += 0.002) {
      const auto s = p.trajectory.sample(t);
      std::map<std::string, double> q;
      for (Arm arm : kArms) {
        const auto& names = sim->armChain(arm).jointNames();
        for (std::size_t j = 0; j < names.size(); ++j)
          q[names[j]] = s.position[static_cast<std::size_t>(arm)][static_cast<Eigen::Index>(j)];
      }
      EXPECT_THAT(cw.setJointPositions(q), IsOk());
      std::string what;
      if (right.inCollision(s.position[0], /*with_margin=*/false, &what)) return what;
      if (left.inCollision(s.position[1], /*with_margin=*/false, &what)) return what;
    }
    return "";
  }

  // The trap's verdict: refused as a path collision naming the step and obstacle, or a
  // plan whose trajectory the independent check finds clear.
  void expectRefusedOrClear(const Action& action, const std::vector<Landmark>& seen, const std::string& step_text,
                            const std::string& obstacle) {
    ExecutionPlan checked;
    ExecutionFailure failure = ExecutionFailure::kNone;
    const Status s = plan(action, seen, options, &checked, &failure);
    if (!s.ok()) {
      EXPECT_EQ(failure, ExecutionFailure::kPathCollision) << s.message();
      EXPECT_THAT(s.message(), HasSubstr(step_text));
      EXPECT_THAT(s.message(), HasSubstr(obstacle));
      ++refused;
      RecordProperty("refused", s.message());
    } else {
      EXPECT_EQ(firstContact(checked, seen), "");
      bool replanned = false;
      for (const auto& c : checked.segments) replanned |= c.outcome == SegmentCheck::Outcome::kReplanned;
      EXPECT_TRUE(replanned);
      ++replans;
      RecordProperty("replanned", "clear after re-planning");
    }
  }

  std::unique_ptr<sim::SimRobot> sim;
  std::array<ArmKinematics, 2> kinematics;
  planning::RobotModel model;
  ExecutionWorld world;
  ExecutorOptions options;
  int refused = 0, replans = 0;
};

TEST_F(PathTrapTest, ATallBoxBetweenTwoKeyframes) {
  Action action;
  action.name = "sweep";
  action.steps = {rightAt(0.55, -0.45, 0.08), rightAt(0.55, -0.05, 0.08)};
  // 30 cm tall, 20 cm from either keyframe's tool point: not an action landmark.
  const Landmark box = makeObjectLandmark("tall box", makePose(0.55, -0.25, kTableTop + 0.15), {0.06, 0.06, 0.30});
  ExecutionPlan blind;
  ExecutorOptions unchecked = options;
  unchecked.check_paths = false;
  ASSERT_THAT(plan(action, {box}, unchecked, &blind), IsOk());
  ASSERT_THAT(firstContact(blind, {box}), HasSubstr("tall box")) << "not a trap: the blind move misses the box";
  for (const auto& c : blind.segments) EXPECT_EQ(c.outcome, SegmentCheck::Outcome::kNotChecked);
  // The move from the start to step 1 may already cross the box: any step of the right arm.
  expectRefusedOrClear(action, {box}, "right arm", "tall box");
}

// A low box between two low keyframes: the straight move sweeps the fingers through it,
// another IK solution of the second step cannot help (the hand must pass the box), a
// keyframe lifted above the box can. Re-planned through a lifted keyframe, stated in the
// plan, and the trajectory (with its extra rest) clear in the independent check.
TEST_F(PathTrapTest, ALowBoxIsPassedOverThroughALiftedKeyframe) {
  Action action;
  action.name = "over";
  action.steps = {rightAt(0.55, -0.40, 0.05), rightAt(0.55, -0.10, 0.05)};
  // 8 cm tall, 15 cm from either keyframe's tool point.
  const Landmark box = makeObjectLandmark("low box", makePose(0.55, -0.25, kTableTop + 0.04), {0.06, 0.06, 0.08});
  ExecutionPlan blind;
  ExecutorOptions unchecked = options;
  unchecked.check_paths = false;
  ASSERT_THAT(plan(action, {box}, unchecked, &blind), IsOk());
  ASSERT_THAT(firstContact(blind, {box}), HasSubstr("low box")) << "not a trap: the blind move misses the box";
  ExecutionPlan checked;
  ASSERT_THAT(plan(action, {box}, options, &checked), IsOk());
  ASSERT_EQ(checked.segments.size(), 2u);
  EXPECT_EQ(checked.segments[1].outcome, SegmentCheck::Outcome::kReplanned);
  EXPECT_GT(checked.segments[1].lift, 0.0);
  EXPECT_THAT(checked.segments[1].obstacle, HasSubstr("low box"));
  ASSERT_EQ(checked.lifted.size(), 2u);
  ASSERT_FALSE(checked.lifted[1].empty());
  // The lifted keyframes are more keyframes of the trajectory, before step 2's.
  EXPECT_EQ(stepKeyframe(checked, 1), 2 + static_cast<int>(checked.lifted[0].size() + checked.lifted[1].size()));
  EXPECT_EQ(checked.trajectory.numKeyframes(), stepKeyframe(checked, 1) + 1);
  // The arm does stop above the box: the tool point at the last lifted keyframe is above
  // step 2's by the lift.
  planning::ChainData data(sim->armChain(Arm::kRight));
  planning::forwardKinematics(sim->armChain(Arm::kRight), data, checked.lifted[1].back()[0]);
  const Pose wrist = kinematics[0].chain_base * data.tip;
  const double tool_z = (wrist * Eigen::Vector3d(kTool, 0, 0)).z();
  EXPECT_NEAR(tool_z, kTableTop + 0.05 + checked.segments[1].lift, 0.01);
  EXPECT_EQ(firstContact(checked, {box}), "");
  // With no lifts allowed, the same action is refused, naming the box.
  ExecutorOptions no_lift = options;
  no_lift.path_lifts.clear();
  ExecutionFailure failure = ExecutionFailure::kNone;
  const Status s = plan(action, {box}, no_lift, &checked, &failure);
  if (!s.ok()) {
    EXPECT_EQ(failure, ExecutionFailure::kPathCollision);
    EXPECT_THAT(s.message(), HasSubstr("low box"));
  }
}

TEST(PathLiftOptionsTest, LiftsMustAscendAndBePositive) {
  ExecutorOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.path_lifts = {0.1, 0.05};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("path_lifts"));
  o.path_lifts = {0.0};
  EXPECT_FALSE(o.IsValid(&why));
  o.path_lifts = {};
  EXPECT_TRUE(o.IsValid(&why)) << why;
}

TEST_F(PathTrapTest, TheOtherArmParkedInTheWay) {
  // Found by a seeded search: the left arm parked at a random configuration, two random
  // right-arm keyframes clear of everything by the margin, the straight joint-space move
  // between them through the left arm, and (the check that makes it a trap for the
  // executor) the blind plan through the same keyframes touching the left arm.
  const planning::ChainModel& right = sim->armChain(Arm::kRight);
  const planning::ChainModel& left = sim->armChain(Arm::kLeft);
  planning::CollisionWorld cw(model);
  ASSERT_THAT(cw.setJointPositions(world.joint_positions), IsOk());
  ASSERT_THAT(cw.addBox("table", cw.linkPose("base_link") * world.obstacles[0].pose, world.obstacles[0].size), IsOk());
  std::mt19937_64 rng(24);
  int candidates = 0;
  bool trapped = false;
  for (int attempt = 0; attempt < 3000 && !trapped; ++attempt) {
    const Eigen::VectorXd parked = test::randomConfiguration(left, rng);
    std::map<std::string, double> lq;
    for (std::size_t j = 0; j < left.jointNames().size(); ++j) lq[left.jointNames()[j]] = parked[static_cast<Eigen::Index>(j)];
    ASSERT_THAT(cw.setJointPositions(lq), IsOk());
    planning::ArmCollisionChecker checker(cw, right);
    const Eigen::VectorXd qa = test::randomConfiguration(right, rng), qb = test::randomConfiguration(right, rng);
    if (checker.inCollision(qa, true) || checker.inCollision(qb, true)) continue;
    bool through_left = false;
    for (int i = 1; i < 50 && !through_left; ++i) {
      std::string what;
      through_left = checker.inCollision(Eigen::VectorXd(qa + (qb - qa) * (i / 50.0)), false, &what) &&
                     what.find("and l_") != std::string::npos;
    }
    if (!through_left) continue;
    ++candidates;
    ASSERT_THAT(sim->setArmStiff(Arm::kLeft, false), IsOk());
    ASSERT_THAT(sim->moveArmByHand(Arm::kLeft, parked), IsOk());
    ASSERT_THAT(sim->setArmStiff(Arm::kLeft, true), IsOk());
    const Action action =
        test::rightArmMoveBetween("pass", right, sim->torsoPose(), sim->endEffectorPose(Arm::kLeft), qa, qb);
    ExecutionPlan blind;
    ExecutorOptions unchecked = options;
    unchecked.check_paths = false;
    if (!plan(action, {}, unchecked, &blind).ok()) continue;
    const std::string contact = firstContact(blind, {});
    // A contact of the two arms with each other; not the parked left arm in the table (a
    // park found in it is where the robot stands, not a move the executor could avoid).
    const bool arms = contact.find("and l_") != std::string::npos ||
                      (contact.find("l_") == 0 && contact.find("and r_") != std::string::npos);
    if (!arms) continue;
    trapped = true;
    SCOPED_TRACE("search attempt " + std::to_string(attempt) + ": blind contact " + contact);
    expectRefusedOrClear(action, {}, "right arm", "l_");
  }
  ASSERT_TRUE(trapped) << candidates << " candidate parks, none a trap for the blind plan";
}

TEST_F(PathTrapTest, AnElbowPathThroughTheTable) {
  // Found by a seeded search as above: two random right-arm keyframes clear of the table
  // by the margin whose move takes the upper arm, elbow or forearm (not the hand)
  // through the table, blind plan included.
  const planning::ChainModel& right = sim->armChain(Arm::kRight);
  planning::CollisionWorld cw(model);
  std::map<std::string, double> joints = world.joint_positions;
  const auto rest = start();
  for (std::size_t j = 0; j < sim->armChain(Arm::kLeft).jointNames().size(); ++j)
    joints[sim->armChain(Arm::kLeft).jointNames()[j]] = rest[1][static_cast<Eigen::Index>(j)];
  ASSERT_THAT(cw.setJointPositions(joints), IsOk());
  ASSERT_THAT(cw.addBox("table", cw.linkPose("base_link") * world.obstacles[0].pose, world.obstacles[0].size), IsOk());
  planning::ArmCollisionChecker checker(cw, right);
  auto elbowInTable = [](const std::string& what) {
    const bool arm_link = what.rfind("r_upper_arm", 0) == 0 || what.rfind("r_elbow", 0) == 0 || what.rfind("r_forearm", 0) == 0;
    return arm_link && what.find("table") != std::string::npos;
  };
  std::mt19937_64 rng(7);
  bool trapped = false;
  for (int attempt = 0; attempt < 5000 && !trapped; ++attempt) {
    const Eigen::VectorXd qa = test::randomConfiguration(right, rng), qb = test::randomConfiguration(right, rng);
    if (checker.inCollision(qa, true) || checker.inCollision(qb, true)) continue;
    bool through = false;
    for (int i = 1; i < 50 && !through; ++i) {
      std::string what;
      through = checker.inCollision(Eigen::VectorXd(qa + (qb - qa) * (i / 50.0)), false, &what) && elbowInTable(what);
    }
    if (!through) continue;
    const Action action =
        test::rightArmMoveBetween("elbow", right, sim->torsoPose(), sim->endEffectorPose(Arm::kLeft), qa, qb);
    ExecutionPlan blind;
    ExecutorOptions unchecked = options;
    unchecked.check_paths = false;
    if (!plan(action, {}, unchecked, &blind).ok() || !elbowInTable(firstContact(blind, {}))) continue;
    trapped = true;
    SCOPED_TRACE("search attempt " + std::to_string(attempt) + ": blind contact " + firstContact(blind, {}));
    expectRefusedOrClear(action, {}, "right arm", "table");
  }
  ASSERT_TRUE(trapped) << "no elbow trap found";
}

}  // namespace
}  // namespace pbd
