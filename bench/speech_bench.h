// bench/speech_bench.h -- `pbd bench speech`: spoken command accuracy and latency.
//
// Every command phrase of core's command list is synthesized with eSpeak NG at several
// voices and rates, clean and with white noise at 20 dB SNR, placed in a stream with
// silence around it (with a small noise floor: eSpeak's silence is digital zero), and
// fed 10 ms at a time through a SpeechListener, as a microphone would deliver it.
// Non-command sentences (some sharing words with the commands) measure false accepts.
//
// Latency is measured against a simulated real-time clock: chunk i of the stream
// "arrives" at (i + 1) * 10 ms, its processing starts when it has arrived and the
// previous chunk is done, and takes the wall time it really took. The latency of a
// command is the time its decision is done minus the time the last speech sample
// arrived (the end of the synthesized speech): it includes the endpointer's hangover
// (the silence it waits for) and any processing backlog, not just the final decode.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/commands.h"
#include "pbd/core/status.h"
#include "pbd/speech/listener.h"
#include "pbd/speech/recognizer.h"

namespace pbd::bench {

struct SpeechTrial {
  std::string text;
  std::optional<Command> expected;  // nullopt: an out-of-grammar sentence
  std::string voice;
  int rate_wpm = 0;
  double snr_db = -1;
  std::vector<speech::Utterance> utterances;
  std::optional<Command> accepted;  // the first command accepted, if any
  int accepted_count = 0;
  bool correct = false;             // commands: exactly the expected one accepted; OOG: none accepted
  // Not in the tuning split: a command spoken by a voice outside `tuning_voices`, or a
  // non-command sentence of a held-out list or spoken by such a voice.
  bool held_out = false;
  // A sentence of the third list (thirdSentences(), by any voice): its own split.
  bool third_list = false;
  double latency_ms = -1;           // of the accepted command (commands only)
  double decide_ms = -1;            // processing lag at the decision
};

struct SpeechBenchOptions {
  // eSpeak NG's en-us+f3 variant was measured too (107/114 correct in calibration: the
  // en-us model confuses its LEFT and RIGHT); en-us+f5 is the female voice used.
  std::vector<std::string> voices = {"en-us", "en-us+f5", "en-gb", "en-us+m3"};
  std::vector<int> rates_wpm = {140, 175, 210};
  // Noise conditions: SNR in dB; a negative value means clean (noise floor only).
  std::vector<double> snrs_db = {-1.0, 20.0};
  // Voices and rates for the out-of-grammar sentences.
  // en-us+m3 is held out (not in tuning_voices).
  std::vector<std::string> oog_voices = {"en-us", "en-gb", "en-us+m3"};
  // The voices whose trials (with the calibration sentences) the rejection thresholds
  // were tuned on; every other trial is held out, reported apart (SpeechSplit).
  std::vector<std::string> tuning_voices = {"en-us", "en-gb"};
  std::vector<int> oog_rates_wpm = {175};
  // Run the tuning split only (tuning voices, calibration sentences): for calibrating
  // without running, let alone seeing, the held-out trials. Default false.
  bool tuning_only = false;
  speech::RecognizerOptions recognizer;
  speech::ListenerOptions listener;
  // Called after each trial (progress, --verbose).
  std::function<void(const SpeechTrial&)> on_trial;
};


// The counts of a set of trials: all of them, or one split (the one the thresholds were
// tuned on, the held-out rest, the third list).
struct SpeechSplit {
  int command_trials = 0;
  int correct = 0;
  double accuracy = 0;  // correct / command_trials (0 without command trials)
  int oog_trials = 0;
  int false_accepts = 0;

  void add(const SpeechTrial& trial);  // counts one finished trial
  void finish();                       // sets accuracy
};

struct SpeechBenchReport {
  SpeechSplit total;  // every trial
  // Disjoint: tuning voices with the calibration sentences; the other voices' commands,
  // and the second list (and the calibration sentences by other voices); the third list.
  SpeechSplit tuning, held_out, third;
  double median_latency_ms = 0;
  double p90_latency_ms = 0;
  double max_latency_ms = 0;
  double median_decide_ms = 0;
  double real_time_factor = 0;  // processing wall time (the listening thread) / audio time
  // CPU time / audio time of the listening thread (grammar and phone-loop decoders,
  // endpointer).
  double cpu_real_time_factor = 0;
  std::vector<SpeechTrial> trials;
};

// The non-command sentences of the false-accept measurement: the ones the rejection
// thresholds were calibrated on, a held-out list (whose results were seen while rules
// were tried), and a third list written blind (speech3) as the unbiased check.
const std::vector<std::string>& outOfGrammarSentences();
const std::vector<std::string>& heldOutSentences();
const std::vector<std::string>& thirdSentences();

Status runSpeechBench(const SpeechBenchOptions& options, SpeechBenchReport* report);

}  // namespace pbd::bench
