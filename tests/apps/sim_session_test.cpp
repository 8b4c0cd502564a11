// The simulated head Kinect + real segmentation behind the session (RECORD OBJECT
// POSES), and demonstration scripts' error messages.
#include <cmath>

#include "pbd/core/action_library.h"
#include "pbd/core/session.h"
#include "sim_pipeline.h"
#include "util/fakes.h"
#include "util/test_util.h"

namespace pbd::apps {
namespace {

using ::testing::HasSubstr;

class SimSessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_THAT(sim::loadWorld(sim::defaultScenePath(), &scene), IsOk());
    ASSERT_THAT(SimRig::create(scene, SimRigOptions{}, &rig), IsOk());
    library = std::make_unique<ActionLibrary>(ActionLibrary::open(dir.file("actions.db")));
    session = std::make_unique<Session>(rig->robot(), rig->landmarks(), rig->executor(), &voice, *library);
  }

  sim::World scene;
  std::unique_ptr<SimRig> rig;
  test::TempDir dir;
  std::unique_ptr<ActionLibrary> library;
  test::FakeVoice voice;
  std::unique_ptr<Session> session;
};

TEST_F(SimSessionTest, RecordObjectPosesFindsEveryObjectWherItIs) {
  const Response r = session->handle(Command::kRecordObjectPoses);
  EXPECT_EQ(r.sentence, "Object poses recorded.");
  const std::vector<Landmark> seen = session->snapshot().world_landmarks;
  ASSERT_EQ(seen.size(), scene.objects.size());
  // Each object has one landmark within 1.5 cm (in x, y) of its centre whose box
  // matches the object's size to 2 cm; each landmark has model points.
  for (const auto& o : scene.objects) {
    int matches = 0;
    for (const Landmark& l : seen) {
      const Eigen::Vector2d d = (l.pose.translation() - o.body.pose.translation()).head<2>();
      if (d.norm() > 0.015) continue;
      ++matches;
      EXPECT_EQ(l.type, LandmarkType::kObject);
      EXPECT_FALSE(l.points.empty());
      // The landmark's x is the longer side of the footprint (segmentation.h).
      const double longer = std::max(o.body.size.x(), o.body.size.y());
      const double shorter = std::min(o.body.size.x(), o.body.size.y());
      EXPECT_NEAR(l.dimensions.x(), longer, 0.02) << o.name();
      EXPECT_NEAR(l.dimensions.y(), shorter, 0.02) << o.name();
      EXPECT_NEAR(l.dimensions.z(), o.body.size.z(), 0.02) << o.name();
    }
    EXPECT_EQ(matches, 1) << o.name();
  }
  EXPECT_EQ(rig->landmarks().framesPerceived(), 1);
}

TEST_F(SimSessionTest, AnEmptyTableIsNoObjects) {
  sim::World empty = scene;
  empty.objects.clear();
  rig->world().setWorld(empty);
  EXPECT_EQ(session->handle(Command::kRecordObjectPoses).sentence, "No objects detected.");
}

TEST_F(SimSessionTest, ScriptErrorsNameTheLineAndTheReason) {
  auto run = [&](const std::string& text) { return runDemoScript(text, "demo.txt", *session, *rig); };
  EXPECT_THAT(run("create new action\n\n# comment\nfly away\n"),
              IsErrorWith(HasSubstr("demo.txt:4: 'fly away' is neither a dialog command nor a move")));
  EXPECT_THAT(run("move right gripper 0.6 0 0.9 0 90 0\n"),
              IsErrorWith(HasSubstr("demo.txt:1: the right arm is holding; release it")));
  EXPECT_THAT(run("release right arm\nmove right gripper 0.6 x 0.9 0 90 0\n"),
              IsErrorWith(HasSubstr("demo.txt:2: Y: 'x' is not a number")));
  EXPECT_THAT(run("move middle gripper 0.6 0 0.9 0 90 0\n"),
              IsErrorWith(HasSubstr("demo.txt:1: 'middle' is not an arm")));
  EXPECT_THAT(run("move right gripper 0.6 0 0.9 0 90 0 teapot\n"),
              IsErrorWith(HasSubstr("demo.txt:1: frame 'teapot' is neither")));
  EXPECT_THAT(run("move right gripper 2.5 0 0.9 0 90 0\n"),
              IsErrorWith(HasSubstr("demo.txt:1: no IK solution for the right gripper")));
  EXPECT_THAT(run("move right joints 0 0 0 0 0 0\n"), IsErrorWith(HasSubstr("needs 7 joint values")));
  EXPECT_THAT(run("move right joints 9 0 0 0 0 0 0\n"), IsErrorWith(HasSubstr("outside the right arm's joint limits")));
  // A command the session refuses stops the script: SAVE POSE with the current action
  // having been... (DELETE LAST POSE with no poses).
  EXPECT_THAT(run("hold right arm\ncreate new action\ndelete last pose\n"),
              IsErrorWith(HasSubstr("demo.txt:3: 'delete last pose' was refused: ")));
}

TEST_F(SimSessionTest, ScriptMovesTheHandAndRecordsSteps) {
  const std::string script =
      "create new action\n"
      "record object poses\n"
      "release right arm\n"
      "move right gripper 0 0 0.15 0 90 0 snack box   # above the box\n"
      "save pose\n"
      "move right joints -0.4 0.3 -0.6 -1.3 0.2 -0.9 0.1\n"
      "save pose\n";
  std::vector<DemoScriptLine> lines;
  ASSERT_THAT(runDemoScript(script, "s.txt", *session, *rig, {}, [&](const DemoScriptLine& l) { lines.push_back(l); }),
              IsOk());
  ASSERT_EQ(lines.size(), 7u);
  EXPECT_EQ(lines[4].answer, "Saved pose 1.");
  const Action a = *session->snapshot().current_action;
  ASSERT_EQ(a.steps.size(), 2u);
  // The tool point went where the script said: 15 cm above the box's centre.
  const Pose box = scene.find("snack box")->body.pose;
  const Pose wrist = *absolutePose(a, a.steps[0].arm(Arm::kRight));
  const Eigen::Vector3d tool = wrist * Eigen::Vector3d(0.18, 0, 0);
  EXPECT_LT((tool - (box.translation() + Eigen::Vector3d(0, 0, 0.15))).norm(), 1e-4);
  const auto q = rig->robot().armJointPositions(Arm::kRight);
  EXPECT_NEAR(q[0], -0.4, 1e-12);

  // EXECUTE ACTION in a script runs the action to its end before the next line.
  lines.clear();
  ASSERT_THAT(runDemoScript("hold right arm\nexecute action\nopen right hand\n", "s.txt", *session, *rig, {},
                            [&](const DemoScriptLine& l) { lines.push_back(l); }),
              IsOk());
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1].answer, "Starting execution.");
  EXPECT_FALSE(session->executing());
  EXPECT_EQ(voice.said.back(), "Right hand is already open.");
  const Pose reached = rig->robot().endEffectorPose(Arm::kRight);
  // The last step (the joints given above) relative to the re-perceived box: where it
  // was demonstrated (the box did not move), up to the segmentation's noise. This box
  // stands at 90 deg, where the landmark's yaw (x along the longer side, yaw in (-90,
  // 90] deg) flips with the noise; before the executor resolved a box's half turn to
  // the demonstration's yaw (execution/landmark_symmetry.h) the step could come out
  // turned half a turn about the box.
  const Pose demonstrated = *absolutePose(a, a.steps[1].arm(Arm::kRight));
  const PoseDistance d = poseDistance(demonstrated, reached);
  EXPECT_TRUE(d.translation < 0.02 && d.rotation < 0.05)
      << "reached " << formatPose(reached) << ", demonstrated " << formatPose(demonstrated);
}

}  // namespace
}  // namespace pbd::apps
