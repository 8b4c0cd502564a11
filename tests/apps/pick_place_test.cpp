// End to end: the shipped pick-and-place example demonstrated once
// by its script in the simulated world (real perception on rendered Kinect frames),
// then executed in moved and turned scenes.
#include <fstream>
#include <sstream>

#include "pbd/core/action_library.h"
#include "pbd/core/session.h"
#include "sim_pipeline.h"
#include "example_demo.h"
#include "util/fakes.h"
#include "util/test_util.h"

namespace pbd::apps {
namespace {

using ::testing::HasSubstr;

// Demonstrates the example once (shared by the tests: a demonstration takes a second).
class PickPlaceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    test::FakeVoice voice;
    test_examples::DemonstratedExample demo;
    ASSERT_NO_FATAL_FAILURE(test_examples::demonstrateExample("pick_place", *dir_, &voice, &demo));
    scene_ = demo.scene;
    action_ = demo.action;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static sim::World scene_;
  static Action action_;
  static test::TempDir* dir_;
};
sim::World PickPlaceTest::scene_;
Action PickPlaceTest::action_;
test::TempDir* PickPlaceTest::dir_ = nullptr;

TEST_F(PickPlaceTest, DemonstrationRecordsGraspRelativeToTheBoxAndPlaceAbsolute) {
  ASSERT_EQ(action_.steps.size(), 6u);
  ASSERT_EQ(action_.landmarks.size(), 2u);  // the snack box and the bowl were seen
  EXPECT_NE(action_.steps[0].arm(Arm::kRight).frame, "base");
  EXPECT_EQ(action_.steps[1].arm(Arm::kRight).gripper, GripperState::kClosed);
  EXPECT_EQ(action_.steps[3].arm(Arm::kRight).frame, "base");
  EXPECT_EQ(action_.steps[4].arm(Arm::kRight).gripper, GripperState::kOpen);
}

TEST_F(PickPlaceTest, SucceedsInFiveMovedAndTurnedScenes) {
  const sim::SuccessCriterion& goal = *scene_.success;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    sim::World varied;
    ASSERT_THAT(sim::varyWorld(scene_, seed, &varied), IsOk());
    SimRigOptions o;
    o.camera_seed = 100 + seed;
    const SimExecution e = executeInSim(action_, varied, o, &goal);
    EXPECT_EQ(e.reason, FailureReason::kNone) << "seed " << seed << ": " << toString(e.reason) << ": " << e.message;
    const sim::WorldObject* box = e.final_world.find("snack box");
    ASSERT_NE(box, nullptr);
    const double dist = (box->body.pose.translation() - goal.target.translation()).norm();
    const double dyaw = sim::yawDifference(box->body, box->body.pose, goal.target);
    EXPECT_LE(dist, 0.01) << "seed " << seed;
    EXPECT_LE(dyaw, 5.0 * M_PI / 180.0) << "seed " << seed;
    // The scene did change: the box started away from where it ends.
    EXPECT_GT((varied.find("snack box")->body.pose.translation() - goal.target.translation()).norm(), 0.3);
  }
}

TEST_F(PickPlaceTest, MissingLandmarkIsRefusedAsRegistrationAndNothingMoves) {
  sim::World no_box = scene_;
  // The snack box is gone; the bowl stays (its box differs by more than the
  // registration's 7.5 cm threshold, so it is not taken for the snack box).
  no_box.objects.erase(no_box.objects.begin());
  ASSERT_EQ(no_box.find("snack box"), nullptr);
  const SimExecution e = executeInSim(action_, no_box, SimRigOptions{}, &*scene_.success);
  EXPECT_EQ(e.reason, FailureReason::kRegistration) << e.message;
  EXPECT_EQ(e.execution_failure, ExecutionFailure::kNotRegistered) << toString(e.execution_failure);
  EXPECT_THAT(e.message, HasSubstr(action_.steps[0].arm(Arm::kRight).frame));  // names the landmark
  EXPECT_FALSE(e.robot_moved);
  EXPECT_EQ(e.sim_seconds, 0.0);
  EXPECT_TRUE(e.events.empty());
}

TEST_F(PickPlaceTest, UnreachableTargetIsRefusedAsIkAndNothingMoves) {
  sim::World far = scene_;
  // At the far edge of the table, ~1.15 m from the right shoulder (reach ~0.8 m).
  far.find("snack box")->body.pose.translation().x() = 1.10;
  const SimExecution e = executeInSim(action_, far, SimRigOptions{}, &*scene_.success);
  EXPECT_EQ(e.reason, FailureReason::kIk) << e.message;
  EXPECT_EQ(e.execution_failure, ExecutionFailure::kIkOutOfReach) << toString(e.execution_failure);
  EXPECT_THAT(e.message, HasSubstr("step 1, right arm: no IK solution"));
  EXPECT_FALSE(e.robot_moved);
  EXPECT_EQ(e.sim_seconds, 0.0);
  const sim::WorldObject* box = e.final_world.find("snack box");
  ASSERT_NE(box, nullptr);
  EXPECT_TRUE(box->body.pose.isApprox(far.find("snack box")->body.pose, 0.0));
}

TEST_F(PickPlaceTest, TrialsCountSuccessesAndNameFailureReasons) {
  TrialSummary summary;
  std::vector<int> heard;
  ASSERT_THAT(runTrials(action_, scene_, 3, 40, SimRigOptions{}, [&](const TrialOutcome& t) { heard.push_back(t.index); },
                        &summary),
              IsOk());
  EXPECT_EQ(summary.trials, 3);
  EXPECT_EQ(heard, (std::vector<int>{0, 1, 2}));
  int counted = 0;
  for (const auto& t : summary.outcomes) counted += t.execution.reason == FailureReason::kNone;
  EXPECT_EQ(summary.successes, counted);
  // A scene whose target cannot be met: every trial fails as "placed off target".
  sim::World moved_target = scene_;
  moved_target.success->target.translation().y() += 0.05;
  ASSERT_THAT(runTrials(action_, moved_target, 2, 40, SimRigOptions{}, nullptr, &summary), IsOk());
  EXPECT_EQ(summary.successes, 0);
  for (const auto& t : summary.outcomes) {
    EXPECT_EQ(t.execution.reason, FailureReason::kPlacedOffTarget);
    EXPECT_THAT(t.execution.message, HasSubstr("from its target"));
  }
  sim::World no_goal = scene_;
  no_goal.success.reset();
  EXPECT_THAT(runTrials(action_, no_goal, 2, 1, SimRigOptions{}, nullptr, &summary),
              IsErrorWith(HasSubstr("no success criterion")));
}

#if PBD_WITH_MUJOCO
// The same action, demonstrated in the kinematic world, executed with contact
// physics (sim/mujoco_world.h): the box is held by the fingers' friction only and put
// down by letting go, so it ends where the contacts leave it.
TEST_F(PickPlaceTest, TrialsWithMujocoPhysicsGraspByFrictionAndPutTheBoxDown) {
  SimRigOptions o;
  o.physics = Physics::kMujoco;
  TrialSummary summary;
  ASSERT_THAT(runTrials(action_, scene_, 3, 1, o, nullptr, &summary), IsOk());
  ASSERT_EQ(summary.trials, 3);
  for (const auto& t : summary.outcomes) {
    bool grasped = false, released_on_table = false;
    for (const auto& e : t.execution.events) {
      if (e.kind == sim::WorldEvent::Kind::kGrasped && e.object == "snack box") grasped = true;
      if (e.kind == sim::WorldEvent::Kind::kReleased && e.object == "snack box" && e.detail == "table")
        released_on_table = true;
      EXPECT_NE(e.kind, sim::WorldEvent::Kind::kDropped) << "seed " << t.seed;
    }
    EXPECT_TRUE(grasped) << "seed " << t.seed;
    EXPECT_TRUE(released_on_table) << "seed " << t.seed;
    // Standing on the table (its top at 0.70 m, the box 8 cm high), upright.
    const sim::WorldObject* box = t.execution.final_world.find("snack box");
    ASSERT_NE(box, nullptr);
    EXPECT_NEAR(box->body.pose.translation().z(), 0.74, 0.003) << "seed " << t.seed;
    EXPECT_GT(box->body.pose.linear()(2, 2), std::cos(3.0 * M_PI / 180.0)) << "seed " << t.seed;
  }
  EXPECT_EQ(summary.successes, 3);
}

// pbd execute and pbd trial check their motion unless told not to (docs/safety.md).
TEST(SimRigOptionsTest, CollisionCheckingIsOnByDefaultWhenBuilt) {
  EXPECT_EQ(SimRigOptions{}.executor.collision_aware, PBD_WITH_COLLISION != 0);
}

TEST(SimRigOptionsTest, MujocoPhysicsNeedsOneToolOffset) {
  SimRigOptions o;
  o.physics = Physics::kMujoco;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.mujoco.tool_offset = 0.17;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("tool_offset"));
  o = SimRigOptions{};
  o.physics = Physics::kMujoco;
  o.mujoco.grip_force = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("mujoco: grip_force"));
}
#endif

TEST(PhysicsTest, ParsesItsWordsAndNamesABadOne) {
  Physics p = Physics::kMujoco;
  ASSERT_THAT(parsePhysics("kinematic", &p), IsOk());
  EXPECT_EQ(p, Physics::kKinematic);
  ASSERT_THAT(parsePhysics("mujoco", &p), IsOk());
  EXPECT_EQ(p, Physics::kMujoco);
  EXPECT_THAT(parsePhysics("bullet", &p), IsErrorWith(HasSubstr("physics 'bullet': expected 'kinematic' or 'mujoco'")));
  EXPECT_EQ(toString(Physics::kMujoco), std::string("mujoco"));
}

}  // namespace
}  // namespace pbd::apps
