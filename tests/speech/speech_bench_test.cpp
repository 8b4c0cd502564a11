// `pbd bench speech` on several listening threads (bench/speech_bench.h, jobs): every
// planned trial runs once, the report lists them in one thread's order, and the
// decisions are exactly those of one thread; synthesized speech is reused within a run.
#include <gmock/gmock.h>
#include <gtest/gtest.h>


#include "pbd/core/commands.h"
#include "speech_bench.h"
#include "util/test_util.h"

namespace pbd::bench {
namespace {

// eSpeak en-us saying every command once, clean: no non-command sentences, no other source.
SpeechBenchOptions everyCommandOnce(int jobs) {
  SpeechBenchOptions options;
  options.sources = {SpeechSource::kEspeak};
  options.voices = {"en-us"};
  options.rates_wpm = {175};
  options.snrs_db = {-1.0};
  options.oog_voices = {};
  options.jobs = jobs;
  return options;
}

// Two threads give every trial the decision of one thread and nearly its ratios: each
// trial starts from its channel's saved recognizer state, the dither is each recognizer's
// own, and each sentence is synthesized in a process of its own. (Before, two threads recognized 19
// of 23 commands where one recognized 21: eSpeak NG's output depends on the sentences
// synthesized before, and the threads synthesized in turns of no fixed order;
// sphinxbase's dither generator is one for the process, drawn from by the four decoders
// of both threads at once; and each thread's cepstral mean came from other trials.)
TEST(SpeechBenchJobs, TwoThreadsRunEveryTrialOnceInTheOrderOfOne) {
  SpeechBenchReport one, two;
  ASSERT_THAT(runSpeechBench(everyCommandOnce(1), &one), IsOk());
  SpeechBenchOptions options = everyCommandOnce(2);
  int reported = 0;
  options.on_trial = [&](const SpeechTrial&) { ++reported; };
  ASSERT_THAT(runSpeechBench(options, &two), IsOk());

  const std::size_t commands = allCommands().size();
  ASSERT_EQ(one.trials.size(), commands);
  ASSERT_EQ(two.trials.size(), commands);
  EXPECT_EQ(reported, static_cast<int>(commands));
  for (std::size_t i = 0; i < commands; ++i) {
    const SpeechTrial& a = one.trials[i];
    const SpeechTrial& b = two.trials[i];
    EXPECT_EQ(b.expected, allCommands()[i].command) << i;
    EXPECT_EQ(b.text, a.text) << i;
    EXPECT_EQ(b.accepted, a.accepted) << a.text;
    EXPECT_EQ(b.asked, a.asked) << a.text;
    EXPECT_EQ(b.confirmed, a.confirmed) << a.text;
    EXPECT_EQ(b.correct, a.correct) << a.text;
    ASSERT_EQ(b.utterances.size(), a.utterances.size()) << a.text;
    for (std::size_t k = 0; k < a.utterances.size(); ++k) {
      const auto& ra = a.utterances[k].recognition;
      const auto& rb = b.utterances[k].recognition;
      EXPECT_EQ(rb.hypothesis, ra.hypothesis) << a.text;
      EXPECT_EQ(rb.outcome, ra.outcome) << a.text;
      // Nearly equal: see RecognizerReset.SetChannelDecidesTheSameWhateverCameBefore.
      EXPECT_NEAR(rb.utterance_llr, ra.utterance_llr, 0.15) << a.text;
      EXPECT_NEAR(rb.worst_word_llr, ra.worst_word_llr, 0.15) << a.text;
      EXPECT_NEAR(rb.silence_llr, ra.silence_llr, 0.15) << a.text;
    }
  }
  ASSERT_EQ(two.sources.size(), 1u);
  EXPECT_EQ(two.sources[0].total.correct, one.sources[0].total.correct);
  EXPECT_GE(two.sources[0].total.correct, static_cast<int>(commands) - 3);
  EXPECT_GT(two.cpu_real_time_factor, 0);
  // Every phrase is synthesized once, and "yes" once.
  EXPECT_EQ(two.syntheses, static_cast<int>(commands) + 1);
}

// The clean and the noisy trial of a sentence are one synthesis, and the "yes" of a voice
// at a rate is synthesized once, whatever the number of questions.
TEST(SpeechBenchCache, SpeaksEachSentenceOncePerVoiceAndRate) {
  SpeechBenchOptions options = everyCommandOnce(1);
  options.snrs_db = {-1.0, 20.0};
  SpeechBenchReport report;
  ASSERT_THAT(runSpeechBench(options, &report), IsOk());
  const int commands = static_cast<int>(allCommands().size());
  ASSERT_EQ(report.trials.size(), 2u * commands);
  int asked = 0;
  for (const SpeechTrial& t : report.trials) asked += t.asked ? 1 : 0;
  EXPECT_GT(asked, 0);
  // Each command once and "yes" once; the noisy trials, and the "yes" of every command
  // trial but the first, reuse them.
  EXPECT_EQ(report.syntheses, commands + 1);
  EXPECT_EQ(report.syntheses_reused, commands + 2 * commands - 1);
  EXPECT_GT(report.listen_seconds, 0);
}

TEST(SpeechBenchJobs, NoThreadIsRefused) {
  SpeechBenchReport report;
  EXPECT_THAT(runSpeechBench(everyCommandOnce(0), &report), IsErrorWith(::testing::HasSubstr("jobs must be >= 1")));
}

TEST(SpeechBenchWarmup, AChannelIsWarmedWithOneUtteranceAtLeast) {
  SpeechBenchOptions options = everyCommandOnce(1);
  options.warm_utterances = 0;
  SpeechBenchReport report;
  EXPECT_THAT(runSpeechBench(options, &report), IsErrorWith(::testing::HasSubstr("warm_utterances must be >= 1")));
}

}  // namespace
}  // namespace pbd::bench
