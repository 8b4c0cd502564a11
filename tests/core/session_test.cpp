// The dialog engine against the paper's Tables I and II: every command in every
// state where its answer differs, table-driven; plus persistence, undo, execution.
#include "pbd/core/session.h"

#include <chrono>
#include <functional>
#include <future>
#include <memory>

#include "util/fakes.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using ::testing::HasSubstr;
using test::FakeExecutor;
using test::FakeLandmarkSource;
using test::FakeRobot;
using test::FakeVoice;
using Outcome = Response::Outcome;

class SessionTest : public ::testing::Test {
 public:  // the table rows reach into the fixture
  void SetUp() override { library = std::make_unique<ActionLibrary>(ActionLibrary::open(dir.file("actions.db"))); }

  Session& session() {
    if (!session_) session_ = std::make_unique<Session>(robot, source, executor, &voice, *library);
    return *session_;
  }
  // Closes the session and the library and opens both again on the same file.
  void reopen() {
    session_.reset();
    library.reset();
    library = std::make_unique<ActionLibrary>(ActionLibrary::open(dir.file("actions.db")));
  }
  std::size_t steps() { return session().snapshot().current_action->steps.size(); }

  test::TempDir dir;
  std::unique_ptr<ActionLibrary> library;
  FakeRobot robot;
  FakeLandmarkSource source;
  FakeExecutor executor;
  FakeVoice voice;
  std::unique_ptr<Session> session_;
};

// ---- The table ----------------------------------------------------------------

struct Row {
  const char* state;                          // for the failure message
  std::function<void(SessionTest&)> setup;    // brings the session into the state
  Command command;
  Outcome outcome;
  const char* sentence;                       // exact sentence (Table II wording)
  std::function<void(SessionTest&)> check;    // extra checks of the new state (may be empty)
};

void noAction(SessionTest&) {}
void emptyAction(SessionTest& t) { t.session().handle(Command::kCreateNewAction); }
// The right arm released and moved before each save (a pose saved twice is saved once),
// and moved on after the second.
void twoSteps(SessionTest& t) {
  emptyAction(t);
  t.robot.stiff[0] = false;
  for (double z : {0.95, 1.0, 1.05}) {
    if (z != 0.95) t.session().handle(Command::kSavePose);
    t.robot.ee_pose[0] = makePose(0.5, -0.3, z);
  }
}
void twoActionsAtLast(SessionTest& t) {
  emptyAction(t);
  t.session().handle(Command::kSavePose);  // a second CREATE on an empty new action creates none
  t.session().handle(Command::kCreateNewAction);
}
void twoActionsAtFirst(SessionTest& t) {
  twoActionsAtLast(t);
  t.session().handle(Command::kPreviousAction);
}
void executing(SessionTest& t) {
  twoSteps(t);
  ASSERT_EQ(t.session().handle(Command::kExecuteAction).outcome, Outcome::kDone);
}
void rightReleased(SessionTest& t) { t.robot.stiff[0] = false; }
// RECORD MOTION in an empty action with the right arm released.
void recording(SessionTest& t) {
  emptyAction(t);
  rightReleased(t);
  t.robot.ee_pose[0] = makePose(0.5, -0.3, 0.9);
  ASSERT_EQ(t.session().handle(Command::kRecordMotion).outcome, Outcome::kDone);
}
// The right arm moved 10 cm along y in 1 cm steps while recording, sampled at each.
void recordedStroke(SessionTest& t) {
  recording(t);
  for (int i = 1; i <= 10; ++i) {
    t.robot.ee_pose[0] = makePose(0.5, -0.3 + 0.01 * i, 0.9);
    t.session().sampleMotion();
  }
}
void leftReleased(SessionTest& t) { t.robot.stiff[1] = false; }
void rightClosed(SessionTest& t) { t.robot.gripper[0] = GripperState::kClosed; }
void objectsOnTable(SessionTest& t) {
  t.source.landmarks = {makeObjectLandmark("sponge", makePose(0.55, -0.3, 0.75), {0.1, 0.07, 0.03})};
}

std::vector<Row> table() {
  const auto C = [](Command c) { return c; };
  return {
      {"no microphone", noAction, C(Command::kTestMicrophone), Outcome::kRefused,
       "TEST MICROPHONE refused: there is no microphone: speech is off. Start pbd serve with --speech to talk to the robot.",
       nullptr},
      {"right arm stiff", noAction, Command::kReleaseRightArm, Outcome::kDone, "Right arm released.",
       [](SessionTest& t) { EXPECT_FALSE(t.robot.stiff[0]); }},
      {"right arm released", rightReleased, Command::kReleaseRightArm, Outcome::kNoChange,
       "Right arm is already released.", nullptr},
      {"left arm stiff", noAction, Command::kReleaseLeftArm, Outcome::kDone, "Left arm released.",
       [](SessionTest& t) { EXPECT_FALSE(t.robot.stiff[1]); }},
      {"left arm released", leftReleased, Command::kReleaseLeftArm, Outcome::kNoChange, "Left arm is already released.",
       nullptr},
      {"right arm released", rightReleased, Command::kHoldRightArm, Outcome::kDone, "Right arm holding.",
       [](SessionTest& t) { EXPECT_TRUE(t.robot.stiff[0]); }},
      {"right arm stiff", noAction, Command::kHoldRightArm, Outcome::kNoChange, "Right arm is already holding.", nullptr},
      {"left arm released", leftReleased, Command::kHoldLeftArm, Outcome::kDone, "Left arm holding.",
       [](SessionTest& t) { EXPECT_TRUE(t.robot.stiff[1]); }},
      {"left arm stiff", noAction, Command::kHoldLeftArm, Outcome::kNoChange, "Left arm is already holding.", nullptr},
      {"motors off", [](SessionTest& t) { t.robot.fail_stiffness = "the motors are off"; }, Command::kReleaseRightArm,
       Outcome::kRefused, "RELEASE RIGHT ARM refused: the motors are off.", nullptr},
      {"right hand open", noAction, Command::kOpenRightHand, Outcome::kNoChange, "Right hand is already open.", nullptr},
      {"right hand closed", rightClosed, Command::kOpenRightHand, Outcome::kDone, "Right hand opening.",
       [](SessionTest& t) { EXPECT_EQ(t.robot.gripper[0], GripperState::kOpen); }},
      {"right hand open, no action", noAction, Command::kCloseRightHand, Outcome::kDone, "Right hand closing.",
       [](SessionTest& t) {
         EXPECT_EQ(t.robot.gripper[0], GripperState::kClosed);
         EXPECT_FALSE(t.session().snapshot().current_action.has_value());
       }},
      {"right hand closed", rightClosed, Command::kCloseRightHand, Outcome::kNoChange, "Right hand is already closed.",
       nullptr},
      {"left hand open, action with 2 steps", twoSteps, Command::kCloseLeftHand, Outcome::kDone, "Left hand closing.",
       [](SessionTest& t) {
         // The gripper change is recorded as a step, as the paper's code did.
         ASSERT_EQ(t.steps(), 3u);
         EXPECT_EQ(t.session().snapshot().current_action->steps[2].arm(Arm::kLeft).gripper, GripperState::kClosed);
       }},
      {"left hand open", noAction, Command::kOpenLeftHand, Outcome::kNoChange, "Left hand is already open.", nullptr},
      {"no action", noAction, Command::kCreateNewAction, Outcome::kDone, "Created action 1.",
       [](SessionTest& t) { EXPECT_EQ(t.session().snapshot().current_index, 0u); }},
      {"two actions", twoActionsAtFirst, Command::kCreateNewAction, Outcome::kDone, "Created action 3.",
       [](SessionTest& t) {
         EXPECT_EQ(t.session().snapshot().current_index, 2u);
         EXPECT_EQ(t.steps(), 0u);
       }},
      {"objects on the table", objectsOnTable, Command::kRecordObjectPoses, Outcome::kDone, "Object poses recorded.",
       [](SessionTest& t) { EXPECT_EQ(t.session().snapshot().world_landmarks.size(), 1u); }},
      {"empty table", noAction, Command::kRecordObjectPoses, Outcome::kDone, "No objects detected.",
       [](SessionTest& t) { EXPECT_TRUE(t.session().snapshot().world_landmarks.empty()); }},
      {"perception fails", [](SessionTest& t) { t.source.fail = "no table plane in the cloud"; },
       Command::kRecordObjectPoses, Outcome::kRefused, "RECORD OBJECT POSES refused: no table plane in the cloud. Check the camera and record again.",
       nullptr},
      {"no action", noAction, Command::kSavePose, Outcome::kRefused,
       "SAVE POSE refused: there is no action to save the pose to. Create a new action first.", nullptr},
      {"empty action", emptyAction, Command::kSavePose, Outcome::kDone, "Saved pose 1.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 1u); }},
      {"action with 2 steps", twoSteps, Command::kSavePose, Outcome::kDone, "Saved pose 3.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 3u); }},
      {"no action", noAction, Command::kExecuteAction, Outcome::kRefused,
       "EXECUTE ACTION refused: there is no action to execute. Create a new action first.", nullptr},
      {"empty action", emptyAction, Command::kExecuteAction, Outcome::kRefused,
       "EXECUTE ACTION refused: action 1 has no poses to execute. Save a pose first.", nullptr},
      {"action with 2 steps", twoSteps, Command::kExecuteAction, Outcome::kDone, "Starting execution.",
       [](SessionTest& t) {
         EXPECT_TRUE(t.session().executing());
         EXPECT_EQ(t.executor.starts, 1);
       }},
      {"executor cannot execute",
       [](SessionTest& t) {
         twoSteps(t);
         t.executor.refuse = "step 2, right arm: no IK solution (out of reach)";
       },
       Command::kExecuteAction, Outcome::kRefused,
       "EXECUTE ACTION refused: step 2, right arm: no IK solution (out of reach).",
       [](SessionTest& t) { EXPECT_FALSE(t.session().executing()); }},
      {"no action", noAction, Command::kRepeatActionUntilDone, Outcome::kRefused,
       "REPEAT ACTION UNTIL DONE refused: there is no action to execute. Create a new action first.", nullptr},
      {"empty action", emptyAction, Command::kRepeatActionUntilDone, Outcome::kRefused,
       "REPEAT ACTION UNTIL DONE refused: action 1 has no poses to execute. Save a pose first.", nullptr},
      {"an executor that cannot repeat", twoSteps, Command::kRepeatActionUntilDone, Outcome::kRefused,
       "REPEAT ACTION UNTIL DONE refused: this executor cannot repeat an action.",
       [](SessionTest& t) {
         EXPECT_FALSE(t.session().executing());
         EXPECT_EQ(t.executor.starts, 0);
       }},
      {"no action", noAction, Command::kExecuteWithOtherArm, Outcome::kRefused,
       "EXECUTE WITH OTHER ARM refused: there is no action to execute. Create a new action first.", nullptr},
      {"an executor that cannot switch arms", twoSteps, Command::kExecuteWithOtherArm, Outcome::kRefused,
       "EXECUTE WITH OTHER ARM refused: this executor cannot switch arms.",
       [](SessionTest& t) { EXPECT_FALSE(t.session().executing()); }},
      {"action with 2 steps, an executor that switches arms",
       [](SessionTest& t) {
         twoSteps(t);
         t.executor.switches_arms = true;
       },
       Command::kExecuteWithOtherArm, Outcome::kDone, "Starting execution with the arms switched.",
       [](SessionTest& t) {
         EXPECT_TRUE(t.session().executing());
         EXPECT_EQ(t.executor.other_arm_starts, 1);
         // The session hands the action as demonstrated: the executor mirrors it.
         EXPECT_EQ(t.executor.last_action.steps.size(), 2u);
         EXPECT_NEAR(t.executor.last_action.steps[1].arm(Arm::kRight).pose.translation().y(), -0.3, 1e-12);
       }},
      {"recording", recording, Command::kExecuteWithOtherArm, Outcome::kRefused,
       "EXECUTE WITH OTHER ARM refused: a motion is being recorded. Say STOP RECORDING MOTION first.", nullptr},
      {"no action", noAction, Command::kRecordMotion, Outcome::kRefused,
       "RECORD MOTION refused: there is no action to record the motion to. Create a new action first.", nullptr},
      {"empty action", emptyAction, Command::kRecordMotion, Outcome::kDone, "Recording motion.",
       [](SessionTest& t) { EXPECT_TRUE(t.session().snapshot().recording_motion); }},
      {"recording", recording, Command::kRecordMotion, Outcome::kNoChange, "Already recording motion.", nullptr},
      {"recording", recording, Command::kSavePose, Outcome::kRefused,
       "SAVE POSE refused: a motion is being recorded. Say STOP RECORDING MOTION first.", nullptr},
      {"not recording", twoSteps, Command::kStopRecordingMotion, Outcome::kRefused,
       "STOP RECORDING MOTION refused: no motion is being recorded. Say RECORD MOTION first.", nullptr},
      {"recording, no arm moved", recording, Command::kStopRecordingMotion, Outcome::kNoChange,
       "No arm moved; no motion was saved.", [](SessionTest& t) {
         EXPECT_EQ(t.steps(), 0u);
         EXPECT_FALSE(t.session().snapshot().recording_motion);
       }},
      {"recording, right arm moved 10 cm", recordedStroke, Command::kStopRecordingMotion, Outcome::kDone,
       "Saved motion as pose 1.", [](SessionTest& t) {
         ASSERT_EQ(t.steps(), 1u);
         const Action a = *t.session().snapshot().current_action;
         const ArmState& right = a.steps[0].arm(Arm::kRight);
         // The start and the ten samples; the end is the step's pose (the last sample).
         EXPECT_EQ(right.motion.size(), 10u);
         const std::vector<Pose> path = motionPathInFrame(right);
         EXPECT_NEAR(pathLength(path), 0.10, 1e-9);
         EXPECT_NEAR((*absolutePose(a, right)).translation().y(), -0.2, 1e-12);
         EXPECT_TRUE(a.steps[0].arm(Arm::kLeft).motion.empty()) << "the left arm stayed put";
         EXPECT_FALSE(t.session().snapshot().recording_motion);
         // Stored: the library has the same path.
         EXPECT_EQ(t.library->load(a.id)->steps[0].arm(Arm::kRight).motion.size(), 10u);
       }},
      {"not executing", twoSteps, Command::kStopExecution, Outcome::kNoChange, "There is no execution to stop.", nullptr},
      {"executing", executing, Command::kStopExecution, Outcome::kDone, "Stopping execution.",
       [](SessionTest& t) { EXPECT_EQ(t.executor.stops, 1); }},
      {"no action", noAction, Command::kDeleteLastPose, Outcome::kRefused,
       "DELETE LAST POSE refused: there is no action to delete poses from. Create a new action first.",
       nullptr},
      {"empty action", emptyAction, Command::kDeleteLastPose, Outcome::kRefused,
       "DELETE LAST POSE refused: there are no poses to delete.", nullptr},
      {"action with 2 steps", twoSteps, Command::kDeleteLastPose, Outcome::kDone, "Last pose deleted.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 1u); }},
      {"no action", noAction, Command::kDeleteAllPoses, Outcome::kRefused,
       "DELETE ALL POSES refused: there is no action to delete poses from. Create a new action first.",
       nullptr},
      {"empty action", emptyAction, Command::kDeleteAllPoses, Outcome::kRefused,
       "DELETE ALL POSES refused: there are no poses to delete.", nullptr},
      {"action with 2 steps", twoSteps, Command::kDeleteAllPoses, Outcome::kDone, "All poses deleted.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 0u); }},
      {"no action", noAction, Command::kNextAction, Outcome::kRefused,
       "NEXT ACTION refused: there are no actions yet. Create a new action first.", nullptr},
      {"at the last of two", twoActionsAtLast, Command::kNextAction, Outcome::kRefused, "NEXT ACTION refused: action 2 is the last action.",
       nullptr},
      {"at the first of two", twoActionsAtFirst, Command::kNextAction, Outcome::kDone, "Switched to action 2.",
       [](SessionTest& t) { EXPECT_EQ(t.session().snapshot().current_index, 1u); }},
      {"no action", noAction, Command::kPreviousAction, Outcome::kRefused,
       "PREVIOUS ACTION refused: there are no actions yet. Create a new action first.", nullptr},
      {"at the first of two", twoActionsAtFirst, Command::kPreviousAction, Outcome::kRefused,
       "PREVIOUS ACTION refused: action 1 is the first action.", nullptr},
      {"at the last of two", twoActionsAtLast, Command::kPreviousAction, Outcome::kDone, "Switched to action 1.",
       [](SessionTest& t) { EXPECT_EQ(t.session().snapshot().current_index, 0u); }},
      {"no action", noAction, Command::kUndo, Outcome::kRefused,
       "UNDO refused: there is no action to undo. Create a new action first.", nullptr},
      {"empty new action", emptyAction, Command::kUndo, Outcome::kDone, "Undid: created action 1.",
       [](SessionTest& t) { EXPECT_TRUE(t.session().snapshot().actions.empty()); }},
      {"empty action at the start", [](SessionTest& t) { t.library->insert(Action{0, "Action 1", {}, {}}); },
       Command::kUndo, Outcome::kRefused, "UNDO refused: there is nothing to undo.", nullptr},
      {"action with 2 steps", twoSteps, Command::kUndo, Outcome::kDone, "Undid: saved pose 2.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 1u); }},
  };
}

// What a refused command must leave untouched.
struct Observable {
  std::size_t actions;
  std::optional<std::size_t> current;
  std::size_t steps;
  std::size_t world;
  bool executing;
  std::array<bool, 2> stiff;
  std::array<GripperState, 2> gripper;
  bool operator==(const Observable& o) const {
    return actions == o.actions && current == o.current && steps == o.steps && world == o.world &&
           executing == o.executing && stiff == o.stiff && gripper == o.gripper;
  }
};
Observable observe(SessionTest& t) {
  const SessionSnapshot s = t.session().snapshot();
  return {s.actions.size(), s.current_index, s.current_action ? s.current_action->steps.size() : 0,
          s.world_landmarks.size(), s.executing, t.robot.stiff, t.robot.gripper};
}

class SessionTableTest : public SessionTest, public ::testing::WithParamInterface<std::size_t> {};

TEST_P(SessionTableTest, AnswersAsTableII) {
  const Row row = table()[GetParam()];
  SCOPED_TRACE(std::string(commandInfo(row.command).phrase) + " in state: " + row.state);
  row.setup(*this);
  const Observable before = observe(*this);
  const std::size_t said = voice.said.size();
  const Response r = session().handle(row.command);
  EXPECT_EQ(toString(r.outcome), std::string(toString(row.outcome)));
  EXPECT_EQ(r.sentence, row.sentence);
  EXPECT_EQ(r.command, row.command);
  // The robot says the sentence and makes the gesture.
  ASSERT_EQ(voice.said.size(), said + 1);
  EXPECT_EQ(voice.said.back(), r.sentence);
  ASSERT_FALSE(robot.gestures.empty());
  EXPECT_EQ(robot.gestures.back(), r.gaze);
  if (r.outcome == Outcome::kRefused) {
    EXPECT_EQ(r.gaze, GazeGesture::kShake);
    EXPECT_TRUE(before == observe(*this)) << "a refused command changed the state";
  }
  if (row.check) row.check(*this);
}

INSTANTIATE_TEST_SUITE_P(TableII, SessionTableTest, ::testing::Range<std::size_t>(0, table().size()));

TEST_F(SessionTest, TableCoversEveryCommand) {
  for (const auto& info : allCommands()) {
    bool found = false;
    for (const auto& row : table()) found = found || row.command == info.command;
    EXPECT_TRUE(found) << info.phrase << " has no row in the table";
  }
}

// ---- While executing only STOP EXECUTION is accepted ---------------------------

TEST_F(SessionTest, WhileExecutingEverythingButStopIsRefused) {
  executing(*this);
  for (const auto& info : allCommands()) {
    if (info.command == Command::kStopExecution) continue;
    const Observable before = observe(*this);
    const Response r = session().handle(info.command);
    EXPECT_EQ(r.outcome, Outcome::kRefused) << info.phrase;
    EXPECT_EQ(r.sentence, std::string(info.phrase) + " refused: an action is executing. Stop the execution first.")
        << info.phrase;
    EXPECT_TRUE(before == observe(*this)) << info.phrase;
  }
  EditRequest e;
  e.kind = EditRequest::Kind::kDeleteStep;
  EXPECT_EQ(session().edit(e).outcome, Outcome::kRefused);
  EXPECT_EQ(steps(), 2u);
  // Renaming and deleting an action share their checks; each refusal names what was asked.
  const std::int64_t id = session().snapshot().actions[0].id;
  EXPECT_EQ(session().renameAction(id, "x").sentence,
            "RENAME ACTION refused: an action is executing. Stop the execution first.");
  EXPECT_EQ(session().deleteAction(id).sentence,
            "DELETE ACTION refused: an action is executing. Stop the execution first.");
}

TEST_F(SessionTest, ExecutionEndsWithASentence) {
  executing(*this);
  executor.finish(ExecutionReport::Outcome::kCompleted);
  EXPECT_FALSE(session().executing());
  EXPECT_EQ(voice.said.back(), "Execution ended.");
  EXPECT_EQ(session().handle(Command::kSavePose).outcome, Outcome::kDone);  // accepted again

  ASSERT_EQ(session().handle(Command::kExecuteAction).outcome, Outcome::kDone);
  session().handle(Command::kStopExecution);
  executor.finish(ExecutionReport::Outcome::kStopped);
  EXPECT_EQ(voice.said.back(), "Execution stopped.");

  ASSERT_EQ(session().handle(Command::kExecuteAction).outcome, Outcome::kDone);
  executor.finish(ExecutionReport::Outcome::kFailed, "step 2: the right gripper did not close.");
  EXPECT_EQ(voice.said.back(), "Execution failed. step 2: the right gripper did not close.");
  EXPECT_FALSE(session().executing());
}

TEST_F(SessionTest, ExecutorThatFinishesInsideStartDoesNotDeadlock) {
  executor.finish_immediately = true;
  twoSteps(*this);
  const Response r = session().handle(Command::kExecuteAction);
  EXPECT_EQ(r.sentence, "Starting execution.");
  EXPECT_FALSE(session().executing());
}

TEST_F(SessionTest, ExecutePerceivesWhenTheActionUsesLandmarks) {
  objectsOnTable(*this);
  emptyAction(*this);
  session().handle(Command::kRecordObjectPoses);
  session().handle(Command::kReleaseRightArm);
  robot.ee_pose[0] = makePose(0.55, -0.3, 0.85);  // 10 cm above the sponge
  session().handle(Command::kSavePose);
  ASSERT_EQ(session().snapshot().current_action->steps[0].arm(Arm::kRight).frame, "sponge");
  EXPECT_EQ(session().snapshot().current_action->steps[0].arm(Arm::kLeft).frame, "base");
  const int calls = source.calls;
  // The sponge moved; execution sees where it is now.
  source.landmarks[0].pose = makePose(0.6, -0.2, 0.75);
  ASSERT_EQ(session().handle(Command::kExecuteAction).outcome, Outcome::kDone);
  EXPECT_EQ(source.calls, calls + 1);
  ASSERT_EQ(executor.last_seen.size(), 1u);
  EXPECT_POSE_NEAR(makePose(0.6, -0.2, 0.75), executor.last_seen[0].pose);
  executor.finish(ExecutionReport::Outcome::kCompleted);

  source.fail = "no depth frame from the head camera";
  const Response r = session().handle(Command::kExecuteAction);
  EXPECT_EQ(r.outcome, Outcome::kRefused);
  EXPECT_EQ(r.sentence,
            "EXECUTE ACTION refused: no depth frame from the head camera. Check the camera and execute again.");
}

// ---- Demonstration, frames, persistence ---------------------------------------

TEST_F(SessionTest, SavePoseAssignsFramesAndStoresLandmarks) {
  objectsOnTable(*this);
  emptyAction(*this);
  session().handle(Command::kRecordObjectPoses);
  session().handle(Command::kReleaseRightArm);
  const Pose ee = makePose(0.57, -0.31, 0.80, 0, M_PI / 2, 0);
  robot.ee_pose[0] = ee;
  robot.gripper[0] = GripperState::kClosed;
  session().handle(Command::kSavePose);
  const Action a = *session().snapshot().current_action;
  ASSERT_EQ(a.landmarks.size(), 1u);
  const ArmState& right = a.steps[0].arm(Arm::kRight);
  EXPECT_EQ(right.frame, "sponge");
  EXPECT_EQ(right.gripper, GripperState::kClosed);
  EXPECT_EQ(right.joints, robot.joints[0]);
  EXPECT_POSE_NEAR(ee, *absolutePose(a, right), 1e-12, 1e-12);
  EXPECT_POSE_NEAR(makePose(0.02, -0.01, 0.05, 0, M_PI / 2, 0), right.pose, 1e-12, 1e-12);
}

// Perception names by kind in its own order; with two boxes that order changes between
// recordings. A re-record gives each object the name the action stored it under, so the
// step stays on the box it was demonstrated on and a save merges no other box into it.
TEST_F(SessionTest, ReRecordingKeepsEachLandmarksNameAcrossPerceptionOrder) {
  const Eigen::Vector3d box{0.11, 0.05, 0.08};
  source.landmarks = {makeObjectLandmark("box", makePose(0.55, 0.2, 0.75), box),
                      makeObjectLandmark("box 2", makePose(0.55, -0.3, 0.75), box)};
  emptyAction(*this);
  session().handle(Command::kRecordObjectPoses);
  session().handle(Command::kReleaseRightArm);
  robot.ee_pose[0] = makePose(0.55, -0.3, 0.85);  // above the right box, "box 2"
  session().handle(Command::kSavePose);
  ASSERT_EQ(session().snapshot().current_action->steps[0].arm(Arm::kRight).frame, "box 2");
  // The next recording: the boxes moved a little and perception lists them the other way.
  source.landmarks = {makeObjectLandmark("box", makePose(0.57, -0.28, 0.75), box),
                      makeObjectLandmark("box 2", makePose(0.56, 0.22, 0.75), box)};
  ASSERT_EQ(session().handle(Command::kRecordObjectPoses).outcome, Outcome::kDone);
  const SessionSnapshot s = session().snapshot();
  ASSERT_EQ(s.world_landmarks.size(), 2u);
  EXPECT_EQ(s.world_landmarks[0].name, "box 2");  // the right one keeps its name
  EXPECT_EQ(s.world_landmarks[1].name, "box");
  // An old library's name (segmentation order, "object3") is kept the same way.
  Action old;
  old.name = "old names";
  old.landmarks = {makeObjectLandmark("object3", makePose(0.55, 0.2, 0.75), box)};
  library->insert(old);
  reopen();
  session().handle(Command::kNextAction);
  ASSERT_EQ(session().snapshot().current_action->name, "old names");
  session().handle(Command::kRecordObjectPoses);
  std::vector<std::string> seen;
  for (const auto& l : session().snapshot().world_landmarks) seen.push_back(l.name);
  EXPECT_THAT(seen, ::testing::UnorderedElementsAre("object3", "box"));
}

TEST_F(SessionTest, EveryChangeIsInTheLibrary) {
  twoSteps(*this);
  session().handle(Command::kCreateNewAction);
  session().handle(Command::kSavePose);
  reopen();
  // A new session on the same file starts at the first action with its steps.
  SessionSnapshot s = session().snapshot();
  ASSERT_EQ(s.actions.size(), 2u);
  EXPECT_EQ(s.current_index, 0u);
  EXPECT_EQ(s.current_action->steps.size(), 2u);
  EXPECT_EQ(s.actions[1].num_steps, 1u);
  session().handle(Command::kDeleteLastPose);
  reopen();
  EXPECT_EQ(steps(), 1u);
}

TEST_F(SessionTest, UndoAndRedoReachTheLibrary) {
  twoSteps(*this);
  EditRequest e;
  e.kind = EditRequest::Kind::kDeleteStep;
  e.step = 0;
  ASSERT_EQ(session().edit(e).sentence, "Deleted step 1.");
  EXPECT_EQ(steps(), 1u);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: deleted step 1.");
  EXPECT_EQ(steps(), 2u);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: saved pose 2.");
  EXPECT_TRUE(session().snapshot().can_redo);
  EXPECT_EQ(session().redo().sentence, "Redid: saved pose 2.");
  EXPECT_EQ(steps(), 2u);
  reopen();
  EXPECT_EQ(steps(), 2u);
}

TEST_F(SessionTest, ArmSwitchingEditReachesTheLibraryAndIsUndone) {
  twoSteps(*this);
  EXPECT_EQ(session().snapshot().current_action->arm_switching, ArmSwitchingSetting::kAuto);
  EditRequest e;
  e.kind = EditRequest::Kind::kSetArmSwitching;
  e.arm_switching = ArmSwitchingSetting::kNever;
  ASSERT_EQ(session().edit(e).sentence, "Set the arm switching of the action to never.");
  reopen();
  EXPECT_EQ(session().snapshot().current_action->arm_switching, ArmSwitchingSetting::kNever);
  e.arm_switching = ArmSwitchingSetting::kAlways;
  ASSERT_EQ(session().edit(e).outcome, Outcome::kDone);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: set the arm switching of the action to always.");
  EXPECT_EQ(session().snapshot().current_action->arm_switching, ArmSwitchingSetting::kNever);
  EXPECT_EQ(steps(), 2u) << "undoing the setting leaves the steps";
  reopen();
  EXPECT_EQ(session().snapshot().current_action->arm_switching, ArmSwitchingSetting::kNever);
  // A value that is none of the settings is refused and changes nothing.
  e.arm_switching = static_cast<ArmSwitchingSetting>(7);
  const Response bad = session().edit(e);
  EXPECT_EQ(bad.outcome, Outcome::kRefused);
  EXPECT_THAT(bad.sentence, HasSubstr("arm switching 7 is not one of auto, never, always"));
  EXPECT_EQ(session().snapshot().current_action->arm_switching, ArmSwitchingSetting::kNever);
}

TEST_F(SessionTest, UndoHistoryIsPerAction) {
  twoSteps(*this);                             // action 1: two saved poses
  session().handle(Command::kCreateNewAction);  // action 2: one
  session().handle(Command::kSavePose);
  session().handle(Command::kPreviousAction);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: saved pose 2.");
  session().handle(Command::kNextAction);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: saved pose 1.");
}

TEST_F(SessionTest, BadEditIsRefusedAndChangesNothing) {
  twoSteps(*this);
  EditRequest e;
  e.kind = EditRequest::Kind::kChangeReferenceFrame;
  e.step = 1;
  e.arm = Arm::kLeft;
  e.frame = "bowl";
  const Response r = session().edit(e);
  EXPECT_EQ(r.outcome, Outcome::kRefused);
  EXPECT_THAT(r.sentence, HasSubstr("'bowl'"));
  e.kind = EditRequest::Kind::kDeleteStep;
  e.step = 7;
  EXPECT_THAT(session().edit(e).sentence, HasSubstr("step 8 does not exist"));
  EXPECT_EQ(steps(), 2u);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: saved pose 2.");  // refused edits left no history
}

TEST_F(SessionTest, MoveToCurrentArmConfiguration) {
  twoSteps(*this);
  robot.ee_pose[1] = makePose(0.4, 0.4, 1.0, 0.1, 0.2, 0.3);
  robot.joints[1] = {0.5, 0.4, 0.3, -0.2, 0.1, -0.1, 0.0};
  ASSERT_EQ(session().setPoseToCurrentArm(0, Arm::kLeft).outcome, Outcome::kDone);
  const Action a = *session().snapshot().current_action;
  EXPECT_POSE_NEAR(robot.ee_pose[1], *absolutePose(a, a.steps[0].arm(Arm::kLeft)), 1e-12, 1e-12);
  EXPECT_EQ(a.steps[0].arm(Arm::kLeft).joints, robot.joints[1]);
}

TEST_F(SessionTest, PhrasesAndUnknownText) {
  EXPECT_THAT(session().handle("  test   microphone ").sentence,
              HasSubstr("TEST MICROPHONE refused: there is no microphone: speech is off."));
  EXPECT_EQ(session().handle("create_new_action").sentence, "Created action 1.");
  const Response r = session().handle("make me a sandwich");
  EXPECT_EQ(r.outcome, Outcome::kRefused);
  EXPECT_EQ(r.sentence,
            "COMMAND refused: 'make me a sandwich' is not a command. Use one of the command buttons (their labels are the "
            "phrases to say).");
}

TEST_F(SessionTest, CreatedNamesSkipTakenOnes) {
  Action taken;
  taken.name = "Action 1";
  library->insert(taken);
  EXPECT_EQ(session().handle(Command::kCreateNewAction).sentence, "Created action 2.");
  EXPECT_EQ(session().snapshot().current_action->name, "Action 2");
  session().handle(Command::kSavePose);
  EXPECT_EQ(session().handle(Command::kCreateNewAction).sentence, "Created action 3.");
}

TEST_F(SessionTest, ListenersHearEveryResponse) {
  twoSteps(*this);
  std::vector<std::string> heard;
  session().addListener([&](const SessionEvent& e) { heard.push_back(e.response.sentence); });
  session().handle(Command::kExecuteAction);
  executor.finish(ExecutionReport::Outcome::kCompleted);
  EXPECT_THAT(heard, ::testing::ElementsAre("Starting execution.", "Execution ended."));
}

// ---- What a person meant, not what the buttons literally did ----------------------

TEST_F(SessionTest, TestMicrophoneSaysWorkingOnlyWithAMicrophone) {
  SessionOptions o;
  o.microphone = true;
  Session with(robot, source, executor, &voice, *library, o);
  EXPECT_EQ(with.handle(Command::kTestMicrophone).sentence, "Microphone working.");
  EXPECT_EQ(session().handle(Command::kTestMicrophone).outcome, Outcome::kRefused);
}

TEST_F(SessionTest, AnArmNeverReleasedKeepsItsPreviousStateNotTheNearestObject) {
  // A cup 5 cm from the idle left hand (within d_max); only the right arm is demonstrated.
  source.landmarks = {makeObjectLandmark("cup", makePose(0.5, 0.3, 0.85), {0.08, 0.08, 0.1})};
  emptyAction(*this);
  session().handle(Command::kRecordObjectPoses);
  session().handle(Command::kReleaseRightArm);
  robot.ee_pose[0] = makePose(0.55, -0.2, 1.0);
  ASSERT_EQ(session().handle(Command::kSavePose).outcome, Outcome::kDone);
  robot.ee_pose[0] = makePose(0.6, -0.1, 1.0);
  ASSERT_EQ(session().handle(Command::kSavePose).outcome, Outcome::kDone);
  // The left arm was released now and moved next to the cup: that one is demonstrated.
  session().handle(Command::kReleaseLeftArm);
  session().handle(Command::kHoldLeftArm);
  robot.ee_pose[1] = makePose(0.52, 0.3, 0.9);
  ASSERT_EQ(session().handle(Command::kSavePose).outcome, Outcome::kDone);
  const Action a = *session().snapshot().current_action;
  ASSERT_EQ(a.steps.size(), 3u);
  const ArmState& first = a.steps[0].arm(Arm::kLeft);
  EXPECT_EQ(first.frame, "base");
  EXPECT_POSE_NEAR(makePose(0.5, 0.3, 0.9), first.pose, 1e-12, 1e-12);
  EXPECT_EQ(a.steps[1].arm(Arm::kLeft).frame, "base");
  EXPECT_POSE_NEAR(first.pose, a.steps[1].arm(Arm::kLeft).pose, 1e-15, 1e-15);
  EXPECT_EQ(a.steps[2].arm(Arm::kLeft).frame, "cup");
  // The right arm, released throughout, is assigned as demonstrated (the cup is 50 cm away).
  EXPECT_EQ(a.steps[0].arm(Arm::kRight).frame, "base");
}

TEST_F(SessionTest, AStiffArmsHandChangeIsKeptWithItsPreviousPose) {
  twoSteps(*this);
  robot.ee_pose[1] = makePose(0.45, 0.35, 0.9);  // not released: a drift, not a demonstration
  ASSERT_EQ(session().handle(Command::kCloseLeftHand).outcome, Outcome::kDone);
  const Action a = *session().snapshot().current_action;
  ASSERT_EQ(a.steps.size(), 3u);
  EXPECT_EQ(a.steps[2].arm(Arm::kLeft).gripper, GripperState::kClosed);
  EXPECT_POSE_NEAR(a.steps[1].arm(Arm::kLeft).pose, a.steps[2].arm(Arm::kLeft).pose, 1e-15, 1e-15);
}

TEST_F(SessionTest, SavePoseTwiceWithoutMovingSavesOnce) {
  twoSteps(*this);
  ASSERT_EQ(session().handle(Command::kSavePose).sentence, "Saved pose 3.");
  const Response again = session().handle(Command::kSavePose);
  EXPECT_EQ(again.outcome, Outcome::kNoChange);
  EXPECT_EQ(again.sentence, "Pose 3 is this pose already.");
  EXPECT_EQ(steps(), 3u);
}

TEST_F(SessionTest, CreateTwiceCreatesOneActionAndUndoRemovesIt) {
  twoSteps(*this);
  ASSERT_EQ(session().handle(Command::kCreateNewAction).sentence, "Created action 2.");
  const Response again = session().handle(Command::kCreateNewAction);
  EXPECT_EQ(again.outcome, Outcome::kNoChange);
  EXPECT_EQ(session().snapshot().actions.size(), 2u);
  // UNDO right after the creation takes it back: action 1 is current again.
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: created action 2.");
  SessionSnapshot s = session().snapshot();
  ASSERT_EQ(s.actions.size(), 1u);
  EXPECT_EQ(s.current_index, 0u);
  EXPECT_EQ(s.current_action->steps.size(), 2u);
  EXPECT_EQ(library->list().size(), 1u);
  // Once a pose is saved, UNDO undoes the pose, not the creation.
  session().handle(Command::kCreateNewAction);
  robot.ee_pose[0] = makePose(0.5, -0.25, 1.0);
  session().handle(Command::kSavePose);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: saved pose 1.");
  EXPECT_EQ(session().snapshot().actions.size(), 2u);
}

TEST_F(SessionTest, RenameAndDeleteActions) {
  twoSteps(*this);
  session().handle(Command::kCreateNewAction);
  const std::int64_t first = session().snapshot().actions[0].id;
  const std::int64_t second = session().snapshot().actions[1].id;
  EXPECT_EQ(session().renameAction(first, "pick the box").sentence, "Renamed the action to pick the box.");
  EXPECT_EQ(library->load(first)->name, "pick the box");
  const Response taken = session().renameAction(second, "pick the box");
  EXPECT_EQ(taken.outcome, Outcome::kRefused);
  EXPECT_EQ(session().renameAction(99, "x").sentence, "RENAME ACTION refused: there is no action with id 99.");
  EXPECT_EQ(session().deleteAction(99).sentence, "DELETE ACTION refused: there is no action with id 99.");
  // Deleting another action keeps the current one current.
  EXPECT_EQ(session().deleteAction(first).sentence, "Deleted pick the box.");
  SessionSnapshot s = session().snapshot();
  ASSERT_EQ(s.actions.size(), 1u);
  EXPECT_EQ(s.current_action->id, second);
  EXPECT_FALSE(library->load(first).has_value());
  EXPECT_EQ(session().deleteAction(second).outcome, Outcome::kDone);
  EXPECT_FALSE(session().snapshot().current_action.has_value());
}

TEST_F(SessionTest, EditsByIdReachTheStepShownOrAreRefusedWhenItChanged) {
  twoSteps(*this);
  robot.ee_pose[0] = makePose(0.5, -0.3, 1.1);
  session().handle(Command::kSavePose);  // 3 steps
  const SessionSnapshot seen = session().snapshot();
  ASSERT_EQ(seen.step_ids.size(), 3u);
  const std::uint64_t third = seen.step_ids[2], second = seen.step_ids[1];
  ASSERT_NE(third, 0u);
  ASSERT_NE(third, second);
  // Another client deletes step 1: the steps seen as 2 and 3 are now 1 and 2.
  EditRequest del;
  del.kind = EditRequest::Kind::kDeleteStep;
  del.step = 0;
  ASSERT_EQ(session().edit(del).outcome, Outcome::kDone);
  // The stale client deletes the step it showed as 3, by id: the right one goes.
  const Response r = session().edit(del, {third, std::nullopt, seen.version});
  EXPECT_EQ(r.outcome, Outcome::kDone) << r.sentence;
  ASSERT_EQ(steps(), 1u);
  EXPECT_EQ(session().snapshot().step_ids, std::vector<std::uint64_t>{second});
  // A step that changed after the version seen is refused, and nothing changes.
  EditRequest frame;
  frame.kind = EditRequest::Kind::kSetGripper;
  frame.arm = Arm::kRight;
  frame.gripper = GripperState::kClosed;
  ASSERT_EQ(session().edit(frame, {second, std::nullopt, std::nullopt}).outcome, Outcome::kDone);
  const Response stale = session().edit(del, {second, std::nullopt, seen.version});
  EXPECT_EQ(stale.outcome, Outcome::kRefused);
  EXPECT_EQ(stale.sentence,
            "DELETE STEP refused: step 1 changed since this view was drawn. Look at the view again and repeat the edit.");
  const Response gone = session().edit(del, {third, std::nullopt, seen.version});
  EXPECT_THAT(gone.sentence, HasSubstr("no longer in Action 1"));
  EXPECT_EQ(steps(), 1u);
  // Undo keeps the ids of the steps it leaves in place; a step it brings back is new to
  // every view (a stale one cannot edit it by its old id).
  session().handle(Command::kUndo);
  session().handle(Command::kUndo);
  const SessionSnapshot now = session().snapshot();
  ASSERT_EQ(now.step_ids.size(), 2u);
  EXPECT_EQ(now.step_ids[0], second);
  EXPECT_NE(now.step_ids[1], third);
  EXPECT_GT(now.version, seen.version);
  EXPECT_EQ(session().edit(del, {third, std::nullopt, now.version}).outcome, Outcome::kRefused);
}

// One step of the right arm 10 cm above `object` (recorded with a plate beside it), relative to it.
void oneStepAbove(SessionTest& t, const std::string& object) {
  t.source.landmarks = {makeObjectLandmark(object, makePose(0.55, -0.3, 0.75), {0.1, 0.07, 0.03}),
                        makeObjectLandmark("plate", makePose(0.55, -0.15, 0.74), {0.25, 0.25, 0.02})};
  emptyAction(t);
  t.session().handle(Command::kRecordObjectPoses);
  t.session().handle(Command::kReleaseRightArm);
  t.robot.ee_pose[0] = makePose(0.55, -0.3, 0.85);
  t.session().handle(Command::kSavePose);
}

TEST_F(SessionTest, DeletingALandmarkSaysWhatMovedToTheBase) {
  oneStepAbove(*this, "sponge");
  ASSERT_EQ(session().snapshot().current_action->steps[0].arm(Arm::kRight).frame, "sponge");
  ASSERT_EQ(session().snapshot().landmark_ids.size(), 2u);
  const std::uint64_t sponge = session().snapshot().landmark_ids[0];
  EditRequest e;
  e.kind = EditRequest::Kind::kDeleteLandmark;
  const Response r = session().edit(e, {std::nullopt, sponge, session().snapshot().version});
  EXPECT_EQ(r.sentence, "Deleted landmark sponge. Step 1 (right arm) is now relative to base.");
  EXPECT_EQ(session().snapshot().current_action->steps[0].arm(Arm::kRight).frame, "base");
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: deleted landmark sponge.");
  EXPECT_EQ(session().snapshot().current_action->steps[0].arm(Arm::kRight).frame, "sponge");
}

TEST_F(SessionTest, RenamingALandmarkKeepsItsIdMovesItsStepsAndIsUndoable) {
  oneStepAbove(*this, "box");
  ASSERT_EQ(session().snapshot().current_action->steps[0].arm(Arm::kRight).frame, "box");
  const SessionSnapshot seen = session().snapshot();
  const std::uint64_t box = seen.landmark_ids[0];
  const Pose absolute = *absolutePose(*seen.current_action, seen.current_action->steps[0].arm(Arm::kRight));
  EditRequest e;
  e.kind = EditRequest::Kind::kRenameLandmark;
  e.name = "snack box";
  EXPECT_EQ(session().edit(e, {std::nullopt, box, seen.version}).sentence, "Renamed landmark box to snack box.");
  SessionSnapshot s = session().snapshot();
  EXPECT_EQ(s.current_action->landmarks[0].name, "snack box");
  EXPECT_EQ(s.landmark_ids[0], box) << "a renamed landmark keeps its id";
  const ArmState& st = s.current_action->steps[0].arm(Arm::kRight);
  EXPECT_EQ(st.frame, "snack box");
  EXPECT_TRUE(absolutePose(*s.current_action, st)->isApprox(absolute, 1e-12)) << "the step did not move";
  EXPECT_EQ(library->load(s.current_action->id)->landmarks[0].name, "snack box") << "stored";
  // The view drawn before the rename is stale for that landmark.
  e.name = "other";
  EXPECT_EQ(session().edit(e, {std::nullopt, box, seen.version}).sentence,
            "RENAME LANDMARK refused: landmark snack box changed since this view was drawn. Look at the view again "
            "and repeat the edit.");
  // Empty and taken names are refused and change nothing.
  const std::uint64_t now = session().snapshot().version;
  e.name = "  ";
  EXPECT_EQ(session().edit(e, {std::nullopt, box, now}).sentence, "RENAME LANDMARK refused: the new name is empty.");
  e.name = "plate";
  EXPECT_EQ(session().edit(e, {std::nullopt, box, now}).sentence,
            "RENAME LANDMARK refused: the name plate is taken by another landmark.");
  EXPECT_EQ(session().snapshot().version, now);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: renamed landmark box to snack box.");
  s = session().snapshot();
  EXPECT_EQ(s.current_action->steps[0].arm(Arm::kRight).frame, "box");
  EXPECT_EQ(s.landmark_ids[0], box);
}

// An executor whose start() plans until the test lets it go, as KeyframeExecutor plans
// (perception, registration, IK) inside EXECUTE ACTION, under the session's lock.
class PlanningExecutor : public Executor {
 public:
  Status start(const Action&, const std::vector<Landmark>&, FinishedCallback on_finished) override {
    planning.set_value();
    done.get_future().wait();
    callback = std::move(on_finished);
    return Status::Ok();
  }
  void stop() override {}
  std::promise<void> planning;  // set when start() begins
  std::promise<void> done;      // set by the test: planning ends
  FinishedCallback callback;
};

TEST_F(SessionTest, SnapshotDoesNotWaitForTheExecutionBeingPlanned) {
  PlanningExecutor planner;
  Session s(robot, source, planner, nullptr, *library);
  s.handle(Command::kCreateNewAction);
  robot.stiff[0] = false;
  s.handle(Command::kSavePose);
  robot.ee_pose[0] = makePose(0.5, -0.3, 1.1);
  ASSERT_EQ(s.handle(Command::kSavePose).outcome, Outcome::kDone);
  std::future<Response> execute = std::async(std::launch::async, [&] { return s.handle(Command::kExecuteAction); });
  planner.planning.get_future().wait();  // the session's lock is held from here on

  // What every answer so far acknowledged, at once: two steps, not executing yet.
  std::future<SessionSnapshot> read = std::async(std::launch::async, [&] { return s.snapshot(); });
  const bool answered = read.wait_for(std::chrono::seconds(5)) == std::future_status::ready;
  planner.done.set_value();
  ASSERT_TRUE(answered) << "snapshot() waited for the planning";
  const SessionSnapshot during = read.get();
  ASSERT_TRUE(during.current_action.has_value());
  EXPECT_EQ(during.current_action->steps.size(), 2u);
  EXPECT_FALSE(during.executing);

  EXPECT_EQ(execute.get().outcome, Outcome::kDone);
  const SessionSnapshot after = s.snapshot();
  EXPECT_TRUE(after.executing);
  EXPECT_GT(after.version, during.version);
  planner.callback(ExecutionReport{ExecutionReport::Outcome::kCompleted, ""});
  EXPECT_FALSE(s.snapshot().executing);
}

// executing() answers at once while EXECUTE ACTION plans (the HTTP edit routes refuse with
// it without waiting), and says what the session will answer: executing.
TEST_F(SessionTest, ExecutingDoesNotWaitForTheExecutionBeingPlanned) {
  PlanningExecutor planner;
  Session s(robot, source, planner, nullptr, *library);
  s.handle(Command::kCreateNewAction);
  robot.stiff[0] = false;
  s.handle(Command::kSavePose);
  EXPECT_FALSE(s.executing());
  std::future<Response> execute = std::async(std::launch::async, [&] { return s.handle(Command::kExecuteAction); });
  planner.planning.get_future().wait();  // the session's lock is held from here on
  std::future<bool> asked = std::async(std::launch::async, [&] { return s.executing(); });
  const bool answered = asked.wait_for(std::chrono::seconds(5)) == std::future_status::ready;
  planner.done.set_value();
  ASSERT_TRUE(answered) << "executing() waited for the planning";
  EXPECT_TRUE(asked.get());
  EXPECT_EQ(execute.get().outcome, Outcome::kDone);
  EXPECT_EQ(s.handle(Command::kSavePose).outcome, Outcome::kRefused);  // what executing() foretold
  planner.callback(ExecutionReport{ExecutionReport::Outcome::kCompleted, ""});
  EXPECT_FALSE(s.executing());
}

TEST(SessionCommands, PhrasesParseBack) {
  for (const auto& info : allCommands()) {
    EXPECT_EQ(parseCommand(info.phrase), info.command) << info.phrase;
    EXPECT_EQ(parseCommand(info.id), info.command) << info.id;
  }
  EXPECT_FALSE(parseCommand("RELEASE ARM").has_value());
  EXPECT_FALSE(parseCommand("").has_value());
}

TEST(SessionOptionsTest, InvalidOptionsAreNamed) {
  SessionOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error));
  o.frames.d_max = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("d_max"));
}

}  // namespace
}  // namespace pbd
