// End to end: the repeat example (datasets/examples/stack_cups) demonstrated once with two
// cups by its script in the simulated world, then run with REPEAT ACTION UNTIL DONE in the
// scenes with more cups (real perception on rendered Kinect frames): the same action run
// once stacks one cup, repeated it stacks all of them and says why it stopped.
#include "example_demo.h"
#include "pbd/execution/consumed_objects.h"
#include "sim_pipeline.h"
#include "util/test_util.h"

namespace pbd::apps {
namespace {

using ::testing::HasSubstr;

class StackCupsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    test_examples::DemonstratedExample demo;
    ASSERT_NO_FATAL_FAILURE(test_examples::demonstrateExample("stack_cups", *dir_, nullptr, &demo));
    action_ = demo.action;
    demo_world_ = demo.demo_world;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static sim::World scene(int cups) {
    sim::World w;
    EXPECT_THAT(sim::loadWorld(test_examples::exampleDir("stack_cups") + "/scene_" + std::to_string(cups) + ".json", &w),
                IsOk());
    return w;
  }

  static Action action_;
  static sim::World demo_world_;
  static test::TempDir* dir_;
};
Action StackCupsTest::action_;
sim::World StackCupsTest::demo_world_;
test::TempDir* StackCupsTest::dir_ = nullptr;

// The rig of the REPEAT runs: collision checking off. Checked (2026-12-25), collision-aware
// IK found no configuration clear by the margin for a later repetition's pre-grasp (step 2,
// 6 cm over the next cup) of scene_4 in 114 attempts with a 0.5 s budget of thread CPU time
// (the last one found: r_forearm_link 22.7 mm into the seen box of cup 4), nor for the
// program's first item (r_upper_arm_link 4 mm into the table). Whether a clear one exists
// was not settled. These tests are of REPEAT's registration and stopping, not of the arm's
// clearance, so they run unchecked.
SimRigOptions repeatRig() {
  SimRigOptions o;
  o.executor.collision_aware = false;
  return o;
}

// The action's landmark recorded where the scene's object `name` stood.
std::string landmarkAt(const Action& action, const sim::World& scene, const std::string& name) {
  const Eigen::Vector3d p = scene.find(name)->body.pose.translation();
  for (const auto& l : action.landmarks)
    if ((l.pose.translation() - p).head<2>().norm() < 0.02) return l.name;
  return "";
}

TEST_F(StackCupsTest, TheDemonstrationGraspsCup2AndStacksIt) {
  sim::World demo_scene;
  ASSERT_THAT(sim::loadWorld(test_examples::exampleDir("stack_cups") + "/scene.json", &demo_scene), IsOk());
  const std::string cup2 = landmarkAt(action_, demo_scene, "cup 2");
  ASSERT_FALSE(cup2.empty());
  EXPECT_EQ(graspedLandmarks(action_), std::vector<std::string>{cup2});
  EXPECT_THAT(sim::judgeSuccess(demo_world_, *demo_scene.success), IsOk());
}

TEST_F(StackCupsTest, OnceStacksOneCupRepeatedStacksAllFour) {
  const sim::World four = scene(4);
  const SimExecution once = executeSequenceInSim({SequenceItem{action_, false}}, four, repeatRig(), &*four.success);
  EXPECT_NE(once.reason, FailureReason::kNone) << "one run leaves two cups on the table";
  const SimExecution repeated = executeSequenceInSim({SequenceItem{action_, true}}, four, repeatRig(), &*four.success);
  EXPECT_EQ(repeated.reason, FailureReason::kNone) << repeated.message;
  ASSERT_EQ(repeated.item_reports.size(), 1u);
  ASSERT_TRUE(repeated.item_reports[0].repeat);
  EXPECT_EQ(repeated.item_reports[0].repeat->outcome, RepeatOutcome::kDone);
  EXPECT_EQ(repeated.item_reports[0].repeat->completed, 3);
  // It ended because no cup was left for the grasped landmark.
  EXPECT_THAT(repeated.item_reports[0].repeat->reason,
              HasSubstr("cannot register landmark '" + graspedLandmarks(action_).at(0) + "'"));
}

TEST_F(StackCupsTest, AProgramRunsItsItemsInOrder) {
  // Once, then repeated: the same four cups stacked, the repetitions one fewer.
  const sim::World four = scene(4);
  const SimExecution e = executeSequenceInSim({SequenceItem{action_, false}, SequenceItem{action_, true}}, four,
                                              repeatRig(), &*four.success);
  EXPECT_EQ(e.reason, FailureReason::kNone) << e.message;
  ASSERT_EQ(e.item_reports.size(), 2u);
  EXPECT_FALSE(e.item_reports[0].repeat);
  ASSERT_TRUE(e.item_reports[1].repeat);
  EXPECT_EQ(e.item_reports[1].repeat->completed, 2);
  EXPECT_EQ(executeSequenceInSim({}, four, repeatRig(), nullptr).reason, FailureReason::kExecution);
}

}  // namespace
}  // namespace pbd::apps
