// A session driven by voice: a WAV of spoken commands (eSpeak NG, several voices, at
// 20 dB SNR, with a non-command sentence among them; and a voice built from a real
// speaker's recordings, flite's slt) is played into the
// VoiceSessionDriver (speech/session_voice.h), the hook `pbd serve --speech` wires; the session answers
// through a SpeakerVoice writing a WAV file. Fakes for the robot, perception and the
// executor; a real action library in a temporary directory.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>

#include "pbd/core/action_library.h"
#include "pbd/core/session.h"
#include "pbd/speech/session_voice.h"
#include "pbd/speech/synthesizer.h"
#include "speech/speech_test_util.h"
#include "speech_voices.h"
#include "util/fakes.h"
#include "util/test_util.h"

namespace pbd::speech {
namespace {

using ::testing::ElementsAre;

// Speaks through a SpeakerVoice and remembers the sentences for the checks.
class RecordingVoice : public Voice {
 public:
  explicit RecordingVoice(const std::string& wav_path) : speaker_(SynthesizerOptions{}, VoiceOutput{wav_path, "default", 0.3}) {}
  void say(const std::string& sentence) override {
    said.push_back(sentence);
    speaker_.say(sentence);
  }
  std::vector<std::string> said;
  SpeakerVoice speaker_;
};

TEST(SessionByVoice, SpokenCommandsInAWavFileDriveTheSession) {
  pbd::test::TempDir dir;
  // What the person says, in order, with the voice and rate of each utterance.
  struct Line {
    const char* text;
    const char* voice;
    int rate;
  };
  const std::vector<Line> script = {
      {"test microphone", "en-us", 175},
      {"create new action", "en-us+f5", 160},
      {"release right arm", "en-us", 190},
      {"save pose", "en-us+m3", 175},
      {"what a nice day it is", "en-us", 175},  // not a command: ignored
      {"save pose", "en-us+f5", 175},
      {"hold right arm", "en-us", 160},
      {"execute action", "en-us", 175},  // asked back ...
      {"yes", "en-us", 175},             // ... and confirmed
      {"stop execution", "en-us+m3", 190},
  };
  std::vector<AudioBuffer> parts;
  for (std::size_t i = 0; i < script.size(); ++i)
    parts.push_back(fixture::spokenAudio(script[i].text, script[i].voice, script[i].rate, 20.0, i == 0 ? 0.5 : 0.0, 0.8,
                                         static_cast<std::uint32_t>(100 + i)));
  const std::string commands_wav = dir.file("commands.wav");
  ASSERT_THAT(writeWav(commands_wav, fixture::concat(parts)), IsOk());

  ActionLibrary library = ActionLibrary::open(dir.file("actions.db"));
  pbd::test::FakeRobot robot;
  pbd::test::FakeLandmarkSource landmarks;
  pbd::test::FakeExecutor executor;  // keeps "moving" until stopped
  RecordingVoice voice(dir.file("answers.wav"));
  SessionOptions speech_on;
  speech_on.microphone = true;  // the session a recognizer feeds
  Session session(robot, landmarks, executor, &voice, library, speech_on);

  std::unique_ptr<Recognizer> recognizer;
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &recognizer), IsOk());
  std::vector<Response> responses;
  int ignored = 0;
  // The hook `pbd serve --speech` uses: audio in, Session::handle for every accepted command.
  VoiceSessionDriver driver(session, *recognizer, ListenerOptions{}, [&](const VoiceEvent& e) {
    if (!e.response) {
      ++ignored;
      return;
    }
    responses.push_back(*e.response);
    // The fake executor reports a stop as soon as it is asked for one.
    if (e.response->command == Command::kStopExecution) executor.finish(ExecutionReport::Outcome::kStopped);
  });
  ASSERT_THAT(driver.listenWav(commands_wav), IsOk());
  EXPECT_EQ(driver.commands(), 9);
  EXPECT_EQ(driver.rejected(), ignored);
  // A file that is no WAV: an error naming it, and the session is untouched.
  test::writeFile(dir.file("not_audio.wav"), "hello");
  const int before = driver.utterances();
  EXPECT_THAT(driver.listenWav(dir.file("not_audio.wav")), IsErrorWith(::testing::HasSubstr("not_audio.wav")));
  EXPECT_EQ(driver.utterances(), before);

  std::vector<Command> heard;
  for (const Response& r : responses) heard.push_back(r.command);
  EXPECT_THAT(heard, ElementsAre(Command::kTestMicrophone, Command::kCreateNewAction, Command::kReleaseRightArm,
                                 Command::kSavePose, Command::kSavePose, Command::kHoldRightArm,
                                 Command::kExecuteAction, Command::kExecuteAction, Command::kStopExecution));
  EXPECT_EQ(ignored, 1);
  ASSERT_EQ(responses.size(), 9u);
  EXPECT_EQ(responses[0].sentence, "Microphone working.");
  EXPECT_EQ(responses[1].sentence, "Created action 1.");
  EXPECT_EQ(responses[2].sentence, "Right arm released.");
  EXPECT_EQ(responses[3].sentence, "Saved pose 1.");
  // The arm did not move between the two: the second SAVE POSE saves nothing.
  EXPECT_EQ(responses[4].sentence, "Pose 1 is this pose already.");
  EXPECT_EQ(responses[5].sentence, "Right arm holding.");
  EXPECT_EQ(responses[6].sentence, "Did you say execute action?");
  EXPECT_EQ(responses[6].outcome, Response::Outcome::kAsked);
  EXPECT_EQ(responses[7].sentence, "Starting execution.");
  EXPECT_EQ(responses[8].sentence, "Stopping execution.");
  for (const Response& r : responses) EXPECT_TRUE(r.accepted()) << r.sentence;

  // The state the voice commands left behind, in the session and in the library.
  const SessionSnapshot snapshot = session.snapshot();
  ASSERT_TRUE(snapshot.current_action.has_value());
  EXPECT_EQ(snapshot.current_action->steps.size(), 1u);
  EXPECT_EQ(library.list().size(), 1u);
  EXPECT_TRUE(robot.stiff[0]);
  EXPECT_EQ(executor.starts, 1);
  EXPECT_EQ(executor.stops, 1);
  EXPECT_FALSE(session.executing());

  // The robot answered aloud: every sentence went to the answers WAV.
  EXPECT_GE(voice.said.size(), 9u);
  AudioBuffer answers;
  ASSERT_THAT(readWav(dir.file("answers.wav"), &answers), IsOk());
  EXPECT_GT(answers.durationSeconds(), 9 * 0.6);
  EXPECT_EQ(voice.speaker_.lastError(), "");
}

// One line of what the person says in a confirmation dialog, and the silence after it.
struct Line {
  const char* text;
  double pause_after;  // s
};

// A session (fakes for the robot, perception and the executor; a real action library
// in a temporary directory) with the spoken dialog over it (answer timeout 4 s), which
// hears one WAV and keeps what the session said.
struct SpokenDialogRig {
  SpokenDialogRig() : library(ActionLibrary::open(dir.file("actions.db"))) {
    // SAVE POSE keeps no second copy of the last pose: the hand moves after each save, as
    // a person demonstrating would.
    session.addListener([this](const SessionEvent& e) {
      if (e.response.command == Command::kSavePose && e.response.outcome == Response::Outcome::kDone)
        robot.ee_pose[0].translation().z() += 0.05;
    });
  }
  // Plays `parts` (16 kHz, in order) as one WAV file through the recognizer into the dialog.
  void listen(const std::vector<AudioBuffer>& parts) {
    const std::string wav = dir.file("dialog.wav");
    ASSERT_THAT(writeWav(wav, fixture::concat(parts)), IsOk());
    ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &recognizer), IsOk());
    SessionDialog dialog(session);
    VoiceDialogOptions options;
    options.answer_timeout_seconds = 4.0;
    VoiceSessionDriver driver(dialog, *recognizer, options, [this](const VoiceEvent& e) {
      if (e.expired) ++expired;
      if (e.response) {
        said.push_back(e.response->sentence);
        // The fake executor reports a stop as soon as it is asked for one.
        if (e.response->command == Command::kStopExecution) executor.finish(ExecutionReport::Outcome::kStopped);
      } else if (!e.expired) {
        rejected.push_back(e.utterance.recognition.hypothesis);
      }
    });
    ASSERT_THAT(driver.listenWav(wav), IsOk());
  }

  pbd::test::TempDir dir;
  ActionLibrary library;
  pbd::test::FakeRobot robot;
  pbd::test::FakeLandmarkSource landmarks;
  pbd::test::FakeExecutor executor;  // keeps "moving" until stopped
  pbd::test::FakeVoice voice;
  Session session{robot, landmarks, executor, &voice, library};
  std::unique_ptr<Recognizer> recognizer;
  std::vector<std::string> said;      // the session's sentences, in order
  std::vector<std::string> rejected;  // hypotheses of the utterances not handed to the session
  int expired = 0;                    // questions that timed out
};

// Confirmation by voice (core/confirmation.h): DELETE LAST POSE asked back and
// confirmed with YES, DELETE ALL POSES cancelled with NO, EXECUTE ACTION cancelled by
// silence longer than the answer timeout; a stray NO with no question pending is not
// even in the grammar then: ignored.
TEST(SessionByVoice, SpokenDeletesAndExecutionWaitForYes) {
  const std::vector<Line> script = {
      {"create new action", 0.8}, {"release right arm", 0.8}, {"save pose", 0.8}, {"save pose", 0.8},
      {"save pose", 0.8},         {"delete last pose", 0.8},  {"yes", 0.8},       {"delete all poses", 0.8},
      {"no", 0.8},                {"hold right arm", 0.8},    {"execute action", 5.5}, {"no", 0.8},
  };
  std::vector<AudioBuffer> parts;
  for (std::size_t i = 0; i < script.size(); ++i)
    parts.push_back(fixture::spokenAudio(script[i].text, "en-us", 175, 20.0, i == 0 ? 0.5 : 0.0, script[i].pause_after,
                                         static_cast<std::uint32_t>(200 + i)));
  SpokenDialogRig rig;
  rig.listen(parts);
  const auto& said = rig.said;
  const auto& session = rig.session;
  const auto& executor = rig.executor;
  const auto& recognizer = rig.recognizer;
  const int expired = rig.expired;
  const int ignored = static_cast<int>(rig.rejected.size());

  EXPECT_THAT(said, ElementsAre("Created action 1.", "Right arm released.", "Saved pose 1.", "Saved pose 2.",
                                "Saved pose 3.", "Did you say delete last pose?", "Last pose deleted.",
                                "Did you say delete all poses?", "Delete all poses cancelled.", "Right arm holding.",
                                "Did you say execute action?", "No answer: execute action cancelled."));
  EXPECT_EQ(expired, 1);
  EXPECT_EQ(ignored, 1);  // the last "no"
  ASSERT_TRUE(session.snapshot().current_action.has_value());
  EXPECT_EQ(session.snapshot().current_action->steps.size(), 2u);  // three saved, one deleted
  EXPECT_EQ(executor.starts, 0);
  EXPECT_FALSE(session.snapshot().question);
  EXPECT_FALSE(recognizer->answerExpected());
}

// Confirmation end to end with a voice built from a real speaker's recordings (flite's
// slt, CMU ARCTIC; bench/speech_voices.h), the closest to a person the machine has for
// commands: EXECUTE ACTION asked back and started by a spoken YES, DELETE LAST POSE
// cancelled by a spoken NO, DELETE ALL POSES followed by speech that is no answer (not
// heard as one) and then silence past the timeout: cancelled, nothing deleted.
TEST(SessionByVoice, ABuiltVoiceAnswersYesNoAndSomethingElse) {
  const std::vector<Line> script = {
      {"create new action", 0.8}, {"release right arm", 0.8},   {"save pose", 0.8},        {"save pose", 0.8},
      {"hold right arm", 0.8},    {"execute action", 0.8},      {"yes", 0.8},              {"stop execution", 0.8},
      {"delete last pose", 0.8},  {"no", 0.8},                  {"delete all poses", 0.8}, {"good morning to you", 5.5},
  };
  std::vector<AudioBuffer> parts;
  for (std::size_t i = 0; i < script.size(); ++i) {
    AudioBuffer spoken;
    const Status status = bench::speakWith(bench::BenchVoice::parse("flite:slt"), script[i].text, 175, &spoken);
    ASSERT_TRUE(status.ok()) << status.message();
    parts.push_back(fixture::padded(spoken, -1, i == 0 ? 0.5 : 0.0, script[i].pause_after,
                                    static_cast<std::uint32_t>(300 + i)));
  }
  SpokenDialogRig rig;
  rig.listen(parts);
  const auto& said = rig.said;
  const auto& session = rig.session;
  const auto& executor = rig.executor;
  const auto& recognizer = rig.recognizer;
  const auto& rejected = rig.rejected;
  const int expired = rig.expired;

  EXPECT_THAT(said, ElementsAre("Created action 1.", "Right arm released.", "Saved pose 1.", "Saved pose 2.",
                                "Right arm holding.", "Did you say execute action?", "Starting execution.",
                                "Stopping execution.", "Did you say delete last pose?", "Delete last pose cancelled.",
                                "Did you say delete all poses?", "No answer: delete all poses cancelled."));
  EXPECT_EQ(rejected.size(), 1u) << "the sentence that is no answer";
  EXPECT_EQ(expired, 1);
  EXPECT_EQ(executor.starts, 1);
  EXPECT_EQ(executor.stops, 1);
  ASSERT_TRUE(session.snapshot().current_action.has_value());
  EXPECT_EQ(session.snapshot().current_action->steps.size(), 2u);  // both saved poses kept
  EXPECT_FALSE(session.snapshot().question);
  EXPECT_FALSE(recognizer->answerExpected());
}

}  // namespace
}  // namespace pbd::speech
