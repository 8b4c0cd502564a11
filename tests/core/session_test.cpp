// The dialog engine against the paper's Tables I and II: every command in every
// state where its answer differs, table-driven; plus persistence, undo, execution.
#include "pbd/core/session.h"

#include <functional>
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
void twoSteps(SessionTest& t) {
  emptyAction(t);
  t.session().handle(Command::kSavePose);
  t.session().handle(Command::kSavePose);
}
void twoActionsAtLast(SessionTest& t) {
  emptyAction(t);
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
void leftReleased(SessionTest& t) { t.robot.stiff[1] = false; }
void rightClosed(SessionTest& t) { t.robot.gripper[0] = GripperState::kClosed; }
void objectsOnTable(SessionTest& t) {
  t.source.landmarks = {makeObjectLandmark("sponge", makePose(0.55, -0.3, 0.75), {0.1, 0.07, 0.03})};
}

std::vector<Row> table() {
  const auto C = [](Command c) { return c; };
  return {
      {"no action", noAction, C(Command::kTestMicrophone), Outcome::kDone, "Microphone working.", nullptr},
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
       Outcome::kRefused, "Cannot release right arm: the motors are off", nullptr},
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
       Command::kRecordObjectPoses, Outcome::kRefused, "Cannot record object poses: no table plane in the cloud",
       nullptr},
      {"no action", noAction, Command::kSavePose, Outcome::kRefused,
       "There is no action to save the pose to. Say create new action first.", nullptr},
      {"empty action", emptyAction, Command::kSavePose, Outcome::kDone, "Saved pose 1.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 1u); }},
      {"action with 2 steps", twoSteps, Command::kSavePose, Outcome::kDone, "Saved pose 3.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 3u); }},
      {"no action", noAction, Command::kExecuteAction, Outcome::kRefused,
       "There is no action to execute. Say create new action first.", nullptr},
      {"empty action", emptyAction, Command::kExecuteAction, Outcome::kRefused,
       "Cannot execute action. Action 1 has no poses to execute.", nullptr},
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
       "Cannot execute action. step 2, right arm: no IK solution (out of reach)",
       [](SessionTest& t) { EXPECT_FALSE(t.session().executing()); }},
      {"not executing", twoSteps, Command::kStopExecution, Outcome::kNoChange, "There is no execution to stop.", nullptr},
      {"executing", executing, Command::kStopExecution, Outcome::kDone, "Stopping execution.",
       [](SessionTest& t) { EXPECT_EQ(t.executor.stops, 1); }},
      {"no action", noAction, Command::kDeleteLastPose, Outcome::kRefused, "There is no action to delete poses from.",
       nullptr},
      {"empty action", emptyAction, Command::kDeleteLastPose, Outcome::kRefused, "No poses to delete.", nullptr},
      {"action with 2 steps", twoSteps, Command::kDeleteLastPose, Outcome::kDone, "Last pose deleted.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 1u); }},
      {"no action", noAction, Command::kDeleteAllPoses, Outcome::kRefused, "There is no action to delete poses from.",
       nullptr},
      {"empty action", emptyAction, Command::kDeleteAllPoses, Outcome::kRefused, "No poses to delete.", nullptr},
      {"action with 2 steps", twoSteps, Command::kDeleteAllPoses, Outcome::kDone, "All poses deleted.",
       [](SessionTest& t) { EXPECT_EQ(t.steps(), 0u); }},
      {"no action", noAction, Command::kNextAction, Outcome::kRefused,
       "There are no actions yet. Say create new action first.", nullptr},
      {"at the last of two", twoActionsAtLast, Command::kNextAction, Outcome::kRefused, "Action 2 is the last action.",
       nullptr},
      {"at the first of two", twoActionsAtFirst, Command::kNextAction, Outcome::kDone, "Switched to action 2.",
       [](SessionTest& t) { EXPECT_EQ(t.session().snapshot().current_index, 1u); }},
      {"no action", noAction, Command::kPreviousAction, Outcome::kRefused,
       "There are no actions yet. Say create new action first.", nullptr},
      {"at the first of two", twoActionsAtFirst, Command::kPreviousAction, Outcome::kRefused,
       "Action 1 is the first action.", nullptr},
      {"at the last of two", twoActionsAtLast, Command::kPreviousAction, Outcome::kDone, "Switched to action 1.",
       [](SessionTest& t) { EXPECT_EQ(t.session().snapshot().current_index, 0u); }},
      {"no action", noAction, Command::kUndo, Outcome::kRefused, "There is no action to undo.", nullptr},
      {"empty action", emptyAction, Command::kUndo, Outcome::kRefused, "Nothing to undo.", nullptr},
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
    EXPECT_EQ(r.sentence, "I am executing an action. Say stop execution first.") << info.phrase;
    EXPECT_TRUE(before == observe(*this)) << info.phrase;
  }
  EditRequest e;
  e.kind = EditRequest::Kind::kDeleteStep;
  EXPECT_EQ(session().edit(e).outcome, Outcome::kRefused);
  EXPECT_EQ(steps(), 2u);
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
  EXPECT_EQ(r.sentence, "Cannot execute action. no depth frame from the head camera");
}

// ---- Demonstration, frames, persistence ---------------------------------------

TEST_F(SessionTest, SavePoseAssignsFramesAndStoresLandmarks) {
  objectsOnTable(*this);
  emptyAction(*this);
  session().handle(Command::kRecordObjectPoses);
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

TEST_F(SessionTest, UndoHistoryIsPerAction) {
  twoSteps(*this);                             // action 1: two saved poses
  session().handle(Command::kCreateNewAction);  // action 2: nothing to undo
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Nothing to undo.");
  session().handle(Command::kPreviousAction);
  EXPECT_EQ(session().handle(Command::kUndo).sentence, "Undid: saved pose 2.");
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
  EXPECT_EQ(session().handle("  test   microphone ").sentence, "Microphone working.");
  EXPECT_EQ(session().handle("create_new_action").sentence, "Created action 1.");
  const Response r = session().handle("make me a sandwich");
  EXPECT_EQ(r.outcome, Outcome::kRefused);
  EXPECT_EQ(r.sentence, "I do not know the command 'make me a sandwich'.");
}

TEST_F(SessionTest, CreatedNamesSkipTakenOnes) {
  Action taken;
  taken.name = "Action 1";
  library->insert(taken);
  EXPECT_EQ(session().handle(Command::kCreateNewAction).sentence, "Created action 2.");
  EXPECT_EQ(session().snapshot().current_action->name, "Action 2");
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
