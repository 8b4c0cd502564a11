// The listener: a stream of several utterances, cut by the endpointer, decided one by
// one; WAV (any rate), raw and microphone input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

#include "pbd/speech/listener.h"
#include "speech/speech_test_util.h"
#include "util/test_util.h"

namespace pbd::speech {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

class ListenerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const Status status = Recognizer::create(RecognizerOptions{}, &recognizer_);
    ASSERT_TRUE(status.ok()) << status.message();
  }
  static void TearDownTestSuite() { recognizer_.reset(); }

  // Commands heard in order; rejected utterances counted separately.
  struct Heard {
    std::vector<Command> commands;
    std::vector<Utterance> utterances;
  };
  SpeechListener::Callback collect(Heard* heard) {
    return [heard](const Utterance& u) {
      heard->utterances.push_back(u);
      if (u.recognition.accepted()) heard->commands.push_back(*u.recognition.command);
    };
  }
  static std::unique_ptr<Recognizer> recognizer_;
};
std::unique_ptr<Recognizer> ListenerTest::recognizer_;

TEST_F(ListenerTest, CutsAStreamIntoUtterancesAndDecidesEach) {
  const AudioBuffer stream = fixture::concat({
      fixture::spokenAudio("create new action", "en-us", 175, 20.0, 0.5, 0.6, 1),
      fixture::spokenAudio("the weather is nice today", "en-us", 175, 20.0, 0.0, 0.6, 2),
      fixture::spokenAudio("save pose", "en-gb", 160, 20.0, 0.0, 0.6, 3),
      fixture::spokenAudio("save pose", "en-us+f3", 190, 20.0, 0.0, 0.6, 4),
  });
  Heard heard;
  SpeechListener listener(*recognizer_, ListenerOptions{}, collect(&heard));
  // Fed in 20 ms pieces, as a sound card delivers them (pieces need not be frames).
  for (std::size_t i = 0; i < stream.samples.size(); i += 320)
    listener.feed(stream.samples.data() + i, std::min<std::size_t>(320, stream.samples.size() - i));
  listener.finish();
  EXPECT_THAT(heard.commands, ElementsAre(Command::kCreateNewAction, Command::kSavePose, Command::kSavePose));
  ASSERT_EQ(heard.utterances.size(), 4u);
  EXPECT_FALSE(heard.utterances[1].recognition.accepted());
  double previous_end = 0;
  for (const Utterance& u : heard.utterances) {
    EXPECT_GE(u.start_seconds, previous_end);
    EXPECT_LT(u.start_seconds, u.speech_end_seconds);
    EXPECT_LE(u.speech_end_seconds, u.end_seconds);
    // The endpointer waits the short hangover after a whole command, the long one
    // after anything else, and no longer.
    const ListenerOptions defaults;
    EXPECT_NEAR(u.end_seconds - u.speech_end_seconds,
                u.recognition.accepted() ? defaults.hangover_seconds : defaults.incomplete_hangover_seconds, 0.015);
    previous_end = u.end_seconds;
  }
  EXPECT_NEAR(listener.streamSeconds(), stream.durationSeconds(), 1e-9);
}

TEST_F(ListenerTest, FinishDecidesAnUtteranceCutOffByTheEndOfTheStream) {
  const AudioBuffer audio = fixture::spokenAudio("next action", "en-us", 175, -1, 0.4, 0.0);
  Heard heard;
  SpeechListener listener(*recognizer_, ListenerOptions{}, collect(&heard));
  listener.feed(audio.samples.data(), audio.samples.size());
  EXPECT_TRUE(heard.utterances.empty());
  listener.finish();
  EXPECT_THAT(heard.commands, ElementsAre(Command::kNextAction));
}

TEST_F(ListenerTest, ListensToAWavFileAtAnotherRate) {
  test::TempDir dir;
  // 44.1 kHz: resampled on reading. Two voices (en-gb, used here before, lost its clean
  // "close right hand" to the word threshold calibrated on built voices: -4.68 in
  // `pbd bench speech`, speech/README.md).
  const AudioBuffer stream =
      fixture::concat({fixture::spokenAudio("open left hand"), fixture::spokenAudio("close right hand", "en-us+m3")});
  ASSERT_THAT(writeWav(dir.file("cmds.wav"), resample(stream, 44100)), IsOk());
  Heard heard;
  SpeechListener listener(*recognizer_, ListenerOptions{}, collect(&heard));
  ASSERT_THAT(listener.listenWav(dir.file("cmds.wav")), IsOk());
  EXPECT_THAT(heard.commands, ElementsAre(Command::kOpenLeftHand, Command::kCloseRightHand));

  // A bad file is refused with the reader's message and nothing is heard.
  test::writeFile(dir.file("bad.wav"), "RIFF....WAVEjunk");
  Heard none;
  SpeechListener other(*recognizer_, ListenerOptions{}, collect(&none));
  EXPECT_THAT(other.listenWav(dir.file("bad.wav")), IsErrorWith(HasSubstr("bad.wav")));
  EXPECT_TRUE(none.utterances.empty());
}

TEST_F(ListenerTest, ListensToARawStream) {
  test::TempDir dir;
  const AudioBuffer audio = fixture::spokenAudio("hold right arm");
  FILE* f = std::fopen(dir.file("a.raw").c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fwrite(audio.samples.data(), sizeof(std::int16_t), audio.samples.size(), f);
  std::fclose(f);
  Heard heard;
  SpeechListener listener(*recognizer_, ListenerOptions{}, collect(&heard));
  ASSERT_THAT(listener.listenRaw(dir.file("a.raw")), IsOk());
  EXPECT_THAT(heard.commands, ElementsAre(Command::kHoldRightArm));
  EXPECT_THAT(listener.listenRaw(dir.file("missing.raw")), IsErrorWith(HasSubstr("missing.raw")));
}

TEST_F(ListenerTest, AMissingMicrophoneIsAClearError) {
  Heard heard;
  SpeechListener listener(*recognizer_, ListenerOptions{}, collect(&heard));
  std::atomic<bool> stop{false};
  EXPECT_THAT(listener.listenMicrophone("pbd_no_such_device", stop),
              IsErrorWith(AllOf(HasSubstr("pbd_no_such_device"), HasSubstr("capture"))));
}

TEST(ListenerOptions, AreValidatedByDefaultAndRefusedWhenNonsense) {
  std::string error;
  EXPECT_TRUE(ListenerOptions{}.IsValid(&error)) << error;
  ListenerOptions bad;
  bad.offset_db = 20;  // above onset_db
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_THAT(error, HasSubstr("offset_db"));
}

}  // namespace
}  // namespace pbd::speech
