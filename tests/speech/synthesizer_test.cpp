// eSpeak NG synthesis and the robot's voice written to a WAV file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "pbd/speech/listener.h"
#include "pbd/speech/synthesizer.h"
#include "util/test_util.h"

namespace pbd::speech {
namespace {

using ::testing::HasSubstr;

TEST(Synthesize, ProducesSpeechAtEspeaksRate) {
  AudioBuffer audio;
  ASSERT_THAT(synthesize("Created action 3.", SynthesizerOptions{}, &audio), IsOk());
  EXPECT_EQ(audio.sample_rate, 22050);
  EXPECT_GT(audio.durationSeconds(), 0.5);
  EXPECT_LT(audio.durationSeconds(), 3.0);
  EXPECT_GT(activeLevelDbfs(audio), -30.0);
}

TEST(Synthesize, RateAndVoiceAreSettings) {
  SynthesizerOptions slow, fast;
  slow.rate_wpm = 120;
  fast.rate_wpm = 300;
  AudioBuffer a, b;
  ASSERT_THAT(synthesize("starting execution", slow, &a), IsOk());
  ASSERT_THAT(synthesize("starting execution", fast, &b), IsOk());
  EXPECT_GT(a.durationSeconds(), 1.6 * b.durationSeconds());

  SynthesizerOptions female;
  female.voice = "en-us+f3";
  AudioBuffer c;
  ASSERT_THAT(synthesize("starting execution", female, &c), IsOk());
  EXPECT_NE(c.samples, a.samples);
}

TEST(Synthesize, RefusesUnknownVoicesAndBadSettings) {
  SynthesizerOptions options;
  options.voice = "xx-no-such-voice";
  AudioBuffer audio;
  EXPECT_THAT(synthesize("hello", options, &audio),
              IsErrorWith(AllOf(HasSubstr("xx-no-such-voice"), HasSubstr("--voices"))));
  options = SynthesizerOptions{};
  options.rate_wpm = 20;
  EXPECT_THAT(synthesize("hello", options, &audio), IsErrorWith(HasSubstr("rate_wpm")));
  // A bad voice does not break later synthesis.
  EXPECT_THAT(synthesize("hello", SynthesizerOptions{}, &audio), IsOk());
}

TEST(SpeakerVoice, WritesEverySentenceToTheWavFile) {
  test::TempDir dir;
  VoiceOutput output;
  output.wav_path = dir.file("answers.wav");
  SpeakerVoice voice(SynthesizerOptions{}, output);
  voice.say("Created action 1.");
  AudioBuffer one;
  ASSERT_THAT(readWav(output.wav_path, &one), IsOk());
  voice.say("Right arm released.");
  voice.flush();
  AudioBuffer two;
  ASSERT_THAT(readWav(output.wav_path, &two), IsOk());
  EXPECT_EQ(two.sample_rate, kRecognizerSampleRate);
  EXPECT_GT(two.durationSeconds(), one.durationSeconds() + 0.5);
  EXPECT_EQ(voice.lastError(), "");
}

TEST(SpeakerVoice, WhatItSaysCanBeRecognized) {
  // The voice's output is recognizer-ready audio: a command said by the robot's voice
  // comes back as that command.
  test::TempDir dir;
  VoiceOutput output;
  output.wav_path = dir.file("said.wav");
  {
    SpeakerVoice voice(SynthesizerOptions{}, output);
    voice.say("delete last pose");
  }
  std::unique_ptr<Recognizer> recognizer;
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &recognizer), IsOk());
  std::vector<Command> heard;
  SpeechListener listener(*recognizer, ListenerOptions{}, [&](const Utterance& u) {
    if (u.recognition.accepted()) heard.push_back(*u.recognition.command);
  });
  ASSERT_THAT(listener.listenWav(output.wav_path), IsOk());
  EXPECT_EQ(heard, std::vector<Command>{Command::kDeleteLastPose});
}

TEST(SpeakerVoice, ReportsAMissingSoundCardWithoutThrowing) {
  VoiceOutput output;
  output.device = "pbd_no_such_device";
  SpeakerVoice voice(SynthesizerOptions{}, output);
  voice.say("Starting execution.");
  voice.flush();
  EXPECT_THAT(voice.lastError(), HasSubstr("pbd_no_such_device"));
}

}  // namespace
}  // namespace pbd::speech
