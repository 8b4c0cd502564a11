// A session driven by voice: a WAV of spoken commands (eSpeak NG, several voices, at
// 20 dB SNR, with a non-command sentence among them) is played into the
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
      {"execute action", "en-us", 175},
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
  EXPECT_EQ(driver.commands(), 8);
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
                                 Command::kExecuteAction, Command::kStopExecution));
  EXPECT_EQ(ignored, 1);
  ASSERT_EQ(responses.size(), 8u);
  EXPECT_EQ(responses[0].sentence, "Microphone working.");
  EXPECT_EQ(responses[1].sentence, "Created action 1.");
  EXPECT_EQ(responses[2].sentence, "Right arm released.");
  EXPECT_EQ(responses[3].sentence, "Saved pose 1.");
  // The arm did not move between the two: the second SAVE POSE saves nothing.
  EXPECT_EQ(responses[4].sentence, "Pose 1 is this pose already.");
  EXPECT_EQ(responses[5].sentence, "Right arm holding.");
  EXPECT_EQ(responses[6].sentence, "Starting execution.");
  EXPECT_EQ(responses[7].sentence, "Stopping execution.");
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
  EXPECT_GE(voice.said.size(), 8u);
  AudioBuffer answers;
  ASSERT_THAT(readWav(dir.file("answers.wav"), &answers), IsOk());
  EXPECT_GT(answers.durationSeconds(), 8 * 0.6);
  EXPECT_EQ(voice.speaker_.lastError(), "");
}

}  // namespace
}  // namespace pbd::speech
