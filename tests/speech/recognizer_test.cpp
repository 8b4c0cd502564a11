// Recognition of every command phrase (eSpeak NG voices and rates, clean and at 20 dB
// SNR), rejection of non-command sentences, model errors. The full sweep over all
// voices x rates is `pbd bench speech`; this is a representative subset.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "pbd/core/commands.h"
#include "pbd/speech/grammar.h"
#include "pbd/speech/listener.h"
#include "pbd/speech/recognizer.h"
#include "speech/speech_test_util.h"
#include "speech_voices.h"
#include "util/test_util.h"

namespace pbd::speech {
namespace {

using ::testing::HasSubstr;

using fixture::lower;

class RecognizerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const Status status = Recognizer::create(RecognizerOptions{}, &recognizer_);
    ASSERT_TRUE(status.ok()) << status.message();
  }
  static void TearDownTestSuite() { recognizer_.reset(); }
  static std::unique_ptr<Recognizer> recognizer_;
};
std::unique_ptr<Recognizer> RecognizerTest::recognizer_;

// What the recognizer decides for `audio` heard as a stream, the way `pbd listen` and
// a microphone hear it: through the listener's endpointer. The decision of the one
// utterance (a default, kNoSpeech, Recognition when nothing or more than one was heard).
Recognition hear(Recognizer& recognizer, const AudioBuffer& audio) {
  std::vector<Recognition> decided;
  SpeechListener listener(recognizer, ListenerOptions{},
                          [&](const Utterance& u) { decided.push_back(u.recognition); });
  listener.feed(audio.samples.data(), audio.samples.size());
  listener.finish();
  EXPECT_EQ(decided.size(), 1u) << "utterances heard";
  return decided.size() == 1 ? decided[0] : Recognition{};
}

// Every phrase, with the voice and rate rotating over the commands.
void expectEveryCommand(Recognizer& recognizer, double snr_db, std::size_t rotation) {
  // The voices the en-us model hears best; en-gb (more confusions) is in the benchmark.
  const std::vector<std::string> voices = {"en-us", "en-us+m3", "en-us+f5"};
  const std::vector<int> rates = {150, 175, 200};
  for (std::size_t i = 0; i < allCommands().size(); ++i) {
    const CommandInfo& info = allCommands()[i];
    const std::string& voice = voices[(i + rotation) % voices.size()];
    const int rate = rates[(i / voices.size() + rotation) % rates.size()];
    const AudioBuffer audio =
        fixture::spokenAudio(lower(info.phrase), voice, rate, snr_db, 0.5, 0.8, static_cast<std::uint32_t>(i));
    const Recognition r = hear(recognizer, audio);
    EXPECT_EQ(r.outcome, Recognition::Outcome::kCommand)
        << "\"" << info.phrase << "\" (" << voice << ", " << rate << " wpm, SNR " << snr_db << "): "
        << toString(r.outcome) << ", heard \"" << r.hypothesis << "\", llr " << r.utterance_llr << ", worst word "
        << r.worst_word << " " << r.worst_word_llr << ", silence " << r.silence_llr;
    if (r.command) {
      EXPECT_EQ(commandInfo(*r.command).phrase, info.phrase) << voice << ", " << rate << " wpm, SNR " << snr_db;
    }
  }
}

// Clean eSpeak NG speech with the word threshold it was calibrated with before
// (RecognizerOptions::min_word_llr): the default is calibrated on voices built from real
// speakers, and clean eSpeak words fit the model worse (en-us+m3's "left" in HOLD LEFT ARM
// scored -3.98 against the default -3.4). This checks that the grammar and the decoder
// cover every phrase; the defaults on built voices are checked below and by the benchmark.
TEST(RecognizerEspeak, RecognizesEveryCommandPhrase) {
  RecognizerOptions espeak;
  espeak.min_word_llr = -5.2;
  std::unique_ptr<Recognizer> recognizer;
  ASSERT_THAT(Recognizer::create(espeak, &recognizer), IsOk());
  expectEveryCommand(*recognizer, -1, 0);
}

TEST_F(RecognizerTest, RecognizesEveryCommandPhraseAt20dBSnr) { expectEveryCommand(*recognizer_, 20.0, 1); }

TEST_F(RecognizerTest, IgnoresSentencesThatAreNotCommands) {
  // A subset of the benchmark's sentences, several sharing words with commands.
  // ("execute the plan" and "strike a pose" are left out: at 20 dB SNR they are
  // accepted, as the benchmark reports; see speech/README.md.)
  const std::vector<std::string> sentences = {"the weather is nice today", "save the file", "open the door",
                                              "thank you very much",       "hold on a second", "record a video",
                                              "see you next time",         "release the brake"};
  for (std::size_t i = 0; i < sentences.size(); ++i) {
    for (double snr : {-1.0, 20.0}) {
      const Recognition r = hear(*recognizer_, fixture::spokenAudio(sentences[i], i % 2 ? "en-us+m3" : "en-us", 175, snr,
                                                                    0.5, 0.8, static_cast<std::uint32_t>(i)));
      EXPECT_FALSE(r.accepted()) << "\"" << sentences[i] << "\" (SNR " << snr << ") accepted as \"" << r.hypothesis
                                 << "\", llr " << r.utterance_llr << ", worst word " << r.worst_word_llr
                                 << ", silence " << r.silence_llr;
      EXPECT_FALSE(r.command.has_value());
    }
  }
}

// The rejection with the defaults on a voice built from a real speaker (flite rms,
// bench/speech_voices.h) at 20 dB SNR: random words ("few off come", of the benchmark's
// tuning list; in the tuning run the earlier word threshold -5.2 accepted them as OPEN
// LEFT HAND, after other trials had set the cepstral mean) are no command; a command in
// the same voice and noise is.
TEST_F(RecognizerTest, RejectsRandomWordsFromABuiltVoiceAndAcceptsItsCommand) {
  auto spoken = [](const std::string& text, std::uint32_t seed) {
    AudioBuffer voice;
    const Status status = bench::speakWith(bench::BenchVoice::parse("flite:rms"), text, 175, &voice);
    EXPECT_TRUE(status.ok()) << status.message();
    return fixture::padded(voice, 20.0, 0.5, 0.8, seed);
  };
  const Recognition words = hear(*recognizer_, spoken("few off come", 21));
  EXPECT_FALSE(words.accepted()) << "accepted as \"" << words.hypothesis << "\", llr " << words.utterance_llr
                                 << ", worst word " << words.worst_word << " " << words.worst_word_llr;
  const Recognition command = hear(*recognizer_, spoken("open left hand", 22));
  EXPECT_EQ(command.command, Command::kOpenLeftHand)
      << toString(command.outcome) << " \"" << command.hypothesis << "\", llr " << command.utterance_llr
      << ", worst word " << command.worst_word << " " << command.worst_word_llr;
}

TEST_F(RecognizerTest, NoiseAloneIsNotACommand) {
  AudioBuffer noise;
  noise.samples.assign(16000, 0);
  addNoiseFloor(&noise, -50.0, 3);
  const Recognition r = recognizer_->recognize(noise);
  EXPECT_FALSE(r.accepted()) << "heard \"" << r.hypothesis << "\"";
  // Too short to be speech at all.
  AudioBuffer click;
  click.samples.assign(800, 0);
  EXPECT_EQ(recognizer_->recognize(click).outcome, Recognition::Outcome::kNoSpeech);
}

TEST_F(RecognizerTest, ResamplesInputAtAnotherRate) {
  const AudioBuffer at16k = fixture::spokenAudio("stop execution");
  const Recognition r = recognizer_->recognize(resample(at16k, 44100));
  ASSERT_TRUE(r.command.has_value()) << toString(r.outcome) << " \"" << r.hypothesis << "\"";
  EXPECT_EQ(*r.command, Command::kStopExecution);
}

// The answer grammar (core/confirmation.h): YES and NO are heard only while an answer
// is expected; commands still are.
TEST_F(RecognizerTest, HearsYesAndNoOnlyWhileAnAnswerIsExpected) {
  for (double snr : {-1.0, 20.0}) {
    recognizer_->expectAnswer(true);
    ASSERT_TRUE(recognizer_->answerExpected());
    for (const char* voice : {"en-us", "en-us+m3"}) {
      const Recognition yes = hear(*recognizer_, fixture::spokenAudio("yes", voice, 175, snr, 0.5, 0.8, 11));
      EXPECT_EQ(yes.outcome, Recognition::Outcome::kAnswer) << voice << " SNR " << snr << ": " << toString(yes.outcome)
                                                            << " \"" << yes.hypothesis << "\" llr " << yes.utterance_llr;
      EXPECT_EQ(yes.answer, Answer::kYes);
      EXPECT_FALSE(yes.command.has_value());
      const Recognition no = hear(*recognizer_, fixture::spokenAudio("no", voice, 175, snr, 0.5, 0.8, 12));
      EXPECT_EQ(no.answer, Answer::kNo) << voice << " SNR " << snr << ": " << toString(no.outcome) << " \""
                                        << no.hypothesis << "\" llr " << no.utterance_llr;
    }
    const Recognition command = hear(*recognizer_, fixture::spokenAudio("save pose", "en-us", 175, snr, 0.5, 0.8, 13));
    EXPECT_EQ(command.command, Command::kSavePose);
    EXPECT_GT(command.margin, 0.0);
    recognizer_->expectAnswer(false);
    const Recognition stray = hear(*recognizer_, fixture::spokenAudio("yes", "en-us", 175, snr, 0.5, 0.8, 14));
    EXPECT_NE(stray.outcome, Recognition::Outcome::kAnswer) << "\"" << stray.hypothesis << "\"";
    EXPECT_FALSE(stray.answer.has_value());
  }
}

// reset() forgets the channel: an utterance decided after other speech and a reset()
// gets exactly the ratios it gets on a recognizer just created; without the reset the
// cepstral mean left by the other speech changes them. And a second recognizer in the
// process (its own decoders, created later) decides the same audio identically: nothing
// is shared between recognizers (the dither is each recognizer's own).
TEST(RecognizerReset, DecidesAsANewRecognizerWhateverCameBefore) {
  const AudioBuffer command = fixture::spokenAudio("release left arm", "en-us", 175, 20.0, 0.5, 0.8, 21);
  const AudioBuffer other = fixture::spokenAudio("the weather is nice today", "en-gb", 140, -1.0, 0.5, 0.8, 22);
  std::unique_ptr<Recognizer> fresh, used, second;
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &fresh), IsOk());
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &used), IsOk());
  const Recognition first = hear(*fresh, command);
  ASSERT_EQ(first.command, Command::kReleaseLeftArm) << toString(first.outcome) << " "" << first.hypothesis << """;

  hear(*used, other);
  hear(*used, other);
  const Recognition carried = hear(*used, command);
  used->reset();
  const Recognition after_reset = hear(*used, command);
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &second), IsOk());
  const Recognition on_second = hear(*second, command);

  for (const Recognition* r : {&after_reset, &on_second}) {
    EXPECT_EQ(r->hypothesis, first.hypothesis);
    EXPECT_EQ(r->frames, first.frames);
    EXPECT_DOUBLE_EQ(r->utterance_llr, first.utterance_llr);
    EXPECT_DOUBLE_EQ(r->worst_word_llr, first.worst_word_llr);
    EXPECT_DOUBLE_EQ(r->silence_llr, first.silence_llr);
  }
  // The state reset() clears is real: without it the same audio scores otherwise.
  EXPECT_NE(carried.utterance_llr, first.utterance_llr);
}

// A saved channel (Recognizer::channel()) restored before an utterance gives it the same
// hypothesis and nearly the same ratios whatever the recognizer heard in between, and on
// another recognizer: nearly, because some decoder state besides the cepstral mean lasts
// into the next utterance (not pinned down; Pocketsphinx's frame-to-frame top-N Gaussian
// lists are a candidate). Measured here: 0.002 and 0.048 on the utterance ratio.
TEST(RecognizerReset, SetChannelDecidesTheSameWhateverCameBefore) {
  const AudioBuffer warm = fixture::spokenAudio("test microphone", "en-us", 175, -1.0, 0.5, 0.8, 31);
  const AudioBuffer command = fixture::spokenAudio("release right arm", "en-us", 175, -1.0, 0.5, 0.8, 32);
  const AudioBuffer other = fixture::spokenAudio("hold your horses", "en-us", 175, -1.0, 0.5, 0.8, 33);
  std::unique_ptr<Recognizer> a, b;
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &a), IsOk());
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &b), IsOk());
  hear(*a, warm);
  const auto channel = a->channel();
  a->setChannel(*channel);
  const Recognition first = hear(*a, command);
  a->setChannel(*channel);
  hear(*a, other);
  a->setChannel(*channel);
  const Recognition after_other = hear(*a, command);
  b->setChannel(*channel);
  const Recognition on_b = hear(*b, command);
  // Without the channel restored, the cepstral mean left by "hold your horses" moves it
  // further (checked below as the contrast).
  hear(*a, other);
  const Recognition carried = hear(*a, command);
  for (const Recognition* r : {&after_other, &on_b}) {
    EXPECT_EQ(r->hypothesis, first.hypothesis);
    EXPECT_EQ(r->outcome, first.outcome);
    EXPECT_NEAR(r->utterance_llr, first.utterance_llr, 0.15);
    EXPECT_NEAR(r->worst_word_llr, first.worst_word_llr, 0.15);
    EXPECT_NEAR(r->silence_llr, first.silence_llr, 0.15);
  }
  EXPECT_NE(carried.utterance_llr, first.utterance_llr);
}

// What the listener hands the recognizer between utterances (Recognizer::hearBackground(),
// ListenerOptions::hear_background) reaches the front end's noise estimate: a noisy
// command after two seconds of the room scores otherwise than with the room unheard,
// the same way every time from the same channel.
Recognition hearWith(Recognizer& recognizer, const AudioBuffer& audio, bool hear_background) {
  ListenerOptions options;
  options.hear_background = hear_background;
  std::vector<Recognition> decided;
  SpeechListener listener(recognizer, options, [&](const Utterance& u) { decided.push_back(u.recognition); });
  listener.feed(audio.samples.data(), audio.samples.size());
  listener.finish();
  EXPECT_EQ(decided.size(), 1u) << "utterances heard";
  return decided.size() == 1 ? decided[0] : Recognition{};
}

TEST(RecognizerBackground, TheRoomBeforeTheCommandReachesTheNoiseEstimate) {
  const AudioBuffer warm = fixture::spokenAudio("test microphone", "en-us", 175, 20.0, 0.5, 0.8, 40);
  const AudioBuffer command = fixture::spokenAudio("close left hand", "en-us", 175, 20.0, 2.0, 0.8, 41);
  std::unique_ptr<Recognizer> recognizer;
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &recognizer), IsOk());
  hearWith(*recognizer, warm, true);
  const auto channel = recognizer->channel();
  std::vector<Recognition> unheard, heard;
  for (int i = 0; i < 2; ++i) {
    recognizer->setChannel(*channel);
    unheard.push_back(hearWith(*recognizer, command, false));
    recognizer->setChannel(*channel);
    heard.push_back(hearWith(*recognizer, command, true));
  }
  ASSERT_NE(heard[0].frames, 0) << toString(heard[0].outcome);
  EXPECT_EQ(heard[0].frames, unheard[0].frames);  // the same utterance was cut
  EXPECT_NE(heard[0].utterance_llr, unheard[0].utterance_llr);
  for (const auto* runs : {&unheard, &heard}) {
    const Recognition& a = (*runs)[0];
    const Recognition& b = (*runs)[1];
    EXPECT_EQ(b.hypothesis, a.hypothesis);
    EXPECT_DOUBLE_EQ(b.utterance_llr, a.utterance_llr);
    EXPECT_DOUBLE_EQ(b.worst_word_llr, a.worst_word_llr);
    EXPECT_DOUBLE_EQ(b.silence_llr, a.silence_llr);
  }
}

// A channel warmed with several utterances (what `pbd bench speech` starts each trial
// from, --warm-utterances) is the front end's state alone: warmed the same way on a
// reset recognizer that heard other speech before, it decides a later command exactly
// as the one warmed on a new recognizer, so the bench may warm each channel on any
// listening thread.
TEST(RecognizerReset, AChannelWarmedOnAnyRecognizerIsTheSame) {
  std::vector<AudioBuffer> warmup;
  for (const char* text : {"test microphone", "release left arm", "create new action"})
    warmup.push_back(fixture::spokenAudio(text, "en-us", 175, 20.0, 0.5, 0.8, 50 + static_cast<int>(warmup.size())));
  const AudioBuffer other = fixture::spokenAudio("the weather is nice today", "en-gb", 140, -1.0, 0.5, 0.8, 55);
  const AudioBuffer command = fixture::spokenAudio("hold right arm", "en-us", 175, 20.0, 0.5, 0.8, 56);
  std::unique_ptr<Recognizer> fresh, used;
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &fresh), IsOk());
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &used), IsOk());
  for (const AudioBuffer& w : warmup) hear(*fresh, w);
  const auto on_fresh = fresh->channel();
  hear(*used, other);
  hear(*used, other);
  used->reset();
  for (const AudioBuffer& w : warmup) hear(*used, w);
  const auto on_used = used->channel();
  // One warm utterance leaves another state (the contrast: the warm-up counts).
  used->reset();
  hear(*used, warmup[0]);
  const auto after_one = used->channel();

  // Each judged by a new recognizer: some decoder state besides the channel lasts into
  // the next utterance (RecognizerReset.SetChannelDecidesTheSameWhateverCameBefore).
  std::unique_ptr<Recognizer> judge_a, judge_b;
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &judge_a), IsOk());
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &judge_b), IsOk());
  judge_a->setChannel(*on_fresh);
  const Recognition a = hear(*judge_a, command);
  judge_b->setChannel(*on_used);
  const Recognition b = hear(*judge_b, command);
  used->setChannel(*after_one);
  const Recognition one = hear(*used, command);
  EXPECT_EQ(b.hypothesis, a.hypothesis);
  EXPECT_DOUBLE_EQ(b.utterance_llr, a.utterance_llr);
  EXPECT_DOUBLE_EQ(b.worst_word_llr, a.worst_word_llr);
  EXPECT_DOUBLE_EQ(b.silence_llr, a.silence_llr);
  EXPECT_NE(one.utterance_llr, a.utterance_llr);
}

// The margin is the smallest slack above the thresholds: raising a threshold by the
// margin of an accepted command makes it uncertain first, then (beyond) rejected.
TEST(RecognizerMargin, IsTheSlackAboveTheThresholds) {
  const AudioBuffer audio = fixture::spokenAudio("record object poses");
  std::unique_ptr<Recognizer> plain;
  ASSERT_THAT(Recognizer::create(RecognizerOptions{}, &plain), IsOk());
  const Recognition r = plain->recognize(audio);
  ASSERT_TRUE(r.accepted()) << toString(r.outcome);
  EXPECT_FALSE(r.uncertain);
  const RecognizerOptions d;
  EXPECT_NEAR(r.margin,
              std::min({r.utterance_llr - d.min_utterance_llr, r.worst_word_llr - d.min_word_llr,
                        r.silence_llr - d.min_silence_llr}),
              1e-9);
  RecognizerOptions unsure;
  unsure.min_certain_margin = r.margin + 0.01;
  std::unique_ptr<Recognizer> strict;
  ASSERT_THAT(Recognizer::create(unsure, &strict), IsOk());
  const Recognition u = strict->recognize(audio);
  ASSERT_TRUE(u.accepted());
  EXPECT_TRUE(u.uncertain) << "margin " << u.margin;
}

TEST(RecognizerCreate, MissingModelSaysWhichPackageInstallsIt) {
  std::unique_ptr<Recognizer> recognizer;
  RecognizerOptions options;
  options.acoustic_model = "/nonexistent/pocketsphinx/en-us";
  EXPECT_THAT(Recognizer::create(options, &recognizer),
              IsErrorWith(AllOf(HasSubstr("/nonexistent/pocketsphinx/en-us"), HasSubstr("pocketsphinx-en-us"))));
  EXPECT_EQ(recognizer, nullptr);

  options = RecognizerOptions{};
  options.dictionary = std::string(kDefaultModelDir) + "/no-such.dict";
  EXPECT_THAT(Recognizer::create(options, &recognizer),
              IsErrorWith(AllOf(HasSubstr("no-such.dict"), HasSubstr("apt-get install pocketsphinx-en-us"))));

  test::TempDir dir;
  options = RecognizerOptions{};
  options.acoustic_model = dir.path().string();
  EXPECT_THAT(Recognizer::create(options, &recognizer), IsErrorWith(HasSubstr("not a Pocketsphinx acoustic model")));
}

TEST(RecognizerCreate, RefusesInvalidOptions) {
  pbd::test::expectOptionChecked(RecognizerOptions{}, [](RecognizerOptions& o) { o.min_word_llr = 0.5; },
                                 "min_word_llr");
  pbd::test::expectOptionChecked(RecognizerOptions{}, [](RecognizerOptions& o) { o.min_silence_llr = 1; },
                                 "min_silence_llr");
  pbd::test::expectOptionChecked(RecognizerOptions{}, [](RecognizerOptions& o) { o.min_certain_margin = -1; },
                                 "min_certain_margin");
  pbd::test::expectOptionChecked(RecognizerOptions{}, [](RecognizerOptions& o) { o.min_answer_llr = 0.1; },
                                 "min_answer_llr");
  RecognizerOptions options;
  options.min_word_llr = 0.5;
  std::unique_ptr<Recognizer> recognizer;
  EXPECT_THAT(Recognizer::create(options, &recognizer), IsErrorWith(HasSubstr("min_word_llr")));
}


}  // namespace
}  // namespace pbd::speech
