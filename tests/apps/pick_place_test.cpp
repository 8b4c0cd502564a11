// End to end (issue 7 "Checks"): the shipped pick-and-place example demonstrated once
// by its script in the simulated world (real perception on rendered Kinect frames),
// then executed in moved and turned scenes.
#include <fstream>
#include <sstream>

#include "pbd/core/action_library.h"
#include "pbd/core/session.h"
#include "sim_pipeline.h"
#include "util/fakes.h"
#include "util/test_util.h"

namespace pbd::apps {
namespace {

using ::testing::HasSubstr;

const std::string kExample = std::string(PBD_SOURCE_DIR) + "/datasets/examples/pick_place";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Demonstrates the example once (shared by the tests: a demonstration takes a second).
class PickPlaceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ASSERT_THAT(sim::loadWorld(kExample + "/scene.json", &scene_), IsOk());
    std::unique_ptr<SimRig> rig;
    ASSERT_THAT(SimRig::create(scene_, SimRigOptions{}, &rig), IsOk());
    dir_ = new test::TempDir();
    ActionLibrary library = ActionLibrary::open(dir_->file("actions.db"));
    test::FakeVoice voice;
    Session session(rig->robot(), rig->landmarks(), rig->executor(), &voice, library);
    const Status s = runDemoScript(readFile(kExample + "/demo.txt"), "demo.txt", session, *rig, {},
                                   [](const DemoScriptLine& l) { std::cerr << l.line << ": " << l.instruction << " -> " << l.answer << "\n"; });
    ASSERT_THAT(s, IsOk());
    action_ = *session.snapshot().current_action;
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
  ASSERT_EQ(action_.landmarks.size(), 2u);  // the snack box and the cup were seen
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
    std::cerr << "seed " << seed << ": " << dist * 1000 << " mm, " << dyaw * 180 / M_PI << " deg, wall " << e.wall_seconds << " s\n";
  }
}

}  // namespace
}  // namespace pbd::apps
