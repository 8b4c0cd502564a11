// Confirmation of spoken commands (core/confirmation.h): the state machine, and the
// session's pending question (Session::handleSpoken / answer / expireQuestion) against
// fakes of the robot, perception, the executor and the voice.
#include "pbd/core/confirmation.h"

#include <memory>

#include "pbd/core/session.h"
#include "util/fakes.h"
#include "util/test_util.h"

namespace pbd {
namespace {

using Kind = Confirmation::Decision::Kind;
using Outcome = Response::Outcome;

TEST(Confirmation, AsksBackWhatMovesOrDeletesAndWhatIsUncertain) {
  for (const CommandInfo& info : allCommands()) {
    const bool risky = info.command == Command::kExecuteAction || info.command == Command::kRepeatActionUntilDone ||
                       info.command == Command::kExecuteWithOtherArm || info.command == Command::kDeleteLastPose ||
                       info.command == Command::kDeleteAllPoses;
    EXPECT_EQ(asksBack(info.command), risky) << info.phrase;
    Confirmation c;
    EXPECT_EQ(c.spoken(info.command, false).kind, risky ? Kind::kAsk : Kind::kCarryOut) << info.phrase;
    Confirmation uncertain;
    // STOP EXECUTION never waits, however unsure the recognizer was.
    EXPECT_EQ(uncertain.spoken(info.command, true).kind,
              info.command == Command::kStopExecution ? Kind::kCarryOut : Kind::kAsk)
        << info.phrase;
  }
  EXPECT_EQ(questionFor(Command::kExecuteAction), "Did you say execute action?");
}

TEST(Confirmation, YesCarriesOutNoAndSilenceCancelAnotherCommandReplaces) {
  Confirmation c;
  EXPECT_EQ(c.answer(Answer::kYes).kind, Kind::kNoQuestion);
  EXPECT_EQ(c.expire().kind, Kind::kNoQuestion);

  ASSERT_EQ(c.spoken(Command::kDeleteAllPoses, false).kind, Kind::kAsk);
  EXPECT_EQ(c.pending(), Command::kDeleteAllPoses);
  const auto yes = c.answer(Answer::kYes);
  EXPECT_EQ(yes.kind, Kind::kCarryOut);
  EXPECT_EQ(yes.command, Command::kDeleteAllPoses);
  EXPECT_FALSE(c.pending());

  c.spoken(Command::kExecuteAction, false);
  const auto no = c.answer(Answer::kNo);
  EXPECT_EQ(no.kind, Kind::kCancel);
  EXPECT_EQ(no.command, Command::kExecuteAction);
  EXPECT_EQ(c.answer(Answer::kYes).kind, Kind::kNoQuestion);  // answered once only

  c.spoken(Command::kExecuteAction, false);
  EXPECT_EQ(c.expire().kind, Kind::kCancel);
  EXPECT_FALSE(c.pending());

  c.spoken(Command::kDeleteLastPose, false);
  EXPECT_EQ(c.spoken(Command::kSavePose, false).kind, Kind::kCarryOut);
  EXPECT_FALSE(c.pending()) << "the question was dropped";
}

TEST(Confirmation, ParsesAnswers) {
  EXPECT_EQ(parseAnswer(" YES "), Answer::kYes);
  EXPECT_EQ(parseAnswer("no"), Answer::kNo);
  EXPECT_FALSE(parseAnswer("nope"));
  EXPECT_FALSE(parseAnswer(""));
  EXPECT_STREQ(toString(Answer::kNo), "no");
}

class SessionConfirmationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    library = std::make_unique<ActionLibrary>(ActionLibrary::open(dir.file("actions.db")));
    session = std::make_unique<Session>(robot, source, executor, &voice, *library);
    session->handle(Command::kCreateNewAction);
    session->handle(Command::kReleaseRightArm);
    moveArm();
    session->handle(Command::kSavePose);
    moveArm();
    session->handle(Command::kSavePose);
  }
  std::size_t steps() const { return session->snapshot().current_action->steps.size(); }
  // SAVE POSE keeps no second copy of the last pose: each save here is of a new one.
  void moveArm() {
    robot.ee_pose[0].translation().z() += 0.05;
    robot.joints[0][0] += 0.1;
  }

  test::TempDir dir;
  std::unique_ptr<ActionLibrary> library;
  test::FakeRobot robot;
  test::FakeLandmarkSource source;
  test::FakeExecutor executor;
  test::FakeVoice voice;
  std::unique_ptr<Session> session;
};

TEST_F(SessionConfirmationTest, ASpokenDeleteWaitsForYes) {
  std::vector<SessionEvent> events;
  session->addListener([&](const SessionEvent& e) { events.push_back(e); });
  const Response asked = session->handleSpoken(Command::kDeleteLastPose, false);
  EXPECT_EQ(asked.outcome, Outcome::kAsked);
  EXPECT_EQ(asked.sentence, "Did you say delete last pose?");
  EXPECT_EQ(voice.said.back(), "Did you say delete last pose?");
  EXPECT_EQ(steps(), 2u) << "nothing deleted before the answer";
  EXPECT_EQ(session->snapshot().question, Command::kDeleteLastPose);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].response.outcome, Outcome::kAsked);

  const Response done = session->answer(Answer::kYes);
  EXPECT_EQ(done.outcome, Outcome::kDone);
  EXPECT_EQ(done.command, Command::kDeleteLastPose);
  EXPECT_EQ(steps(), 1u);
  EXPECT_FALSE(session->snapshot().question);
  // The deletion was stored like any other: it survives in the library.
  EXPECT_EQ(library->load(session->snapshot().current_action->id)->steps.size(), 1u);
}

TEST_F(SessionConfirmationTest, NoAndSilenceCancelAndChangeNothing) {
  session->handleSpoken(Command::kDeleteAllPoses, false);
  const Response no = session->answer(Answer::kNo);
  EXPECT_EQ(no.outcome, Outcome::kNoChange);
  EXPECT_EQ(no.sentence, "Delete all poses cancelled.");
  EXPECT_EQ(steps(), 2u);

  session->handleSpoken(Command::kExecuteAction, false);
  const Response expired = session->expireQuestion();
  EXPECT_EQ(expired.outcome, Outcome::kNoChange);
  EXPECT_EQ(expired.sentence, "No answer: execute action cancelled.");
  EXPECT_EQ(executor.starts, 0);
  EXPECT_FALSE(session->executing());

  // Nothing pending: an answer is refused and says why; expiring is silent.
  const std::size_t said = voice.said.size();
  const Response stray = session->answer(Answer::kYes);
  EXPECT_EQ(stray.outcome, Outcome::kRefused);
  EXPECT_EQ(stray.sentence, "YES refused: there is no question to answer.");
  EXPECT_EQ(session->expireQuestion().sentence, "");
  EXPECT_EQ(voice.said.size(), said + 1);
}

TEST_F(SessionConfirmationTest, GuiCommandsAreNeverAskedBackAndDropTheQuestion) {
  // handle() is what the GUI and the HTTP API call.
  EXPECT_EQ(session->handle(Command::kDeleteLastPose).outcome, Outcome::kDone);
  EXPECT_EQ(steps(), 1u);
  session->handleSpoken(Command::kDeleteAllPoses, false);
  ASSERT_TRUE(session->snapshot().question);
  session->handle(Command::kTestMicrophone);
  EXPECT_FALSE(session->snapshot().question);
  EXPECT_EQ(session->answer(Answer::kYes).outcome, Outcome::kRefused);
  EXPECT_EQ(steps(), 1u) << "a late YES does not delete";
}

TEST_F(SessionConfirmationTest, UncertainCommandsAreAskedSafeOnesAreNot) {
  moveArm();
  EXPECT_EQ(session->handleSpoken(Command::kSavePose, false).outcome, Outcome::kDone);
  EXPECT_EQ(steps(), 3u);
  moveArm();
  const Response asked = session->handleSpoken(Command::kSavePose, true);
  EXPECT_EQ(asked.outcome, Outcome::kAsked);
  EXPECT_EQ(steps(), 3u);
  EXPECT_EQ(session->answer(Answer::kYes).sentence, "Saved pose 4.");
  EXPECT_EQ(steps(), 4u);
}

TEST_F(SessionConfirmationTest, WhileExecutingStopIsImmediateAndTheRestRefused) {
  session->handle(Command::kHoldRightArm);
  ASSERT_EQ(session->handle(Command::kExecuteAction).outcome, Outcome::kDone);
  ASSERT_TRUE(session->executing());
  EXPECT_EQ(session->handleSpoken(Command::kDeleteAllPoses, false).outcome, Outcome::kRefused);
  EXPECT_FALSE(session->snapshot().question);
  EXPECT_EQ(session->handleSpoken(Command::kStopExecution, true).outcome, Outcome::kDone);
  EXPECT_EQ(executor.stops, 1);
}

}  // namespace
}  // namespace pbd
