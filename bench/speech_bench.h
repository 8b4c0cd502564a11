// bench/speech_bench.h -- `pbd bench speech`: spoken command accuracy, false accepts,
// confirmation and latency, over three kinds of speech reported apart
// (speech_voices.h): eSpeak NG, voices built from recordings of real speakers (flite,
// festival), and real recordings of people (pocketsphinx-testdata, alsa-utils; non-commands only).
//
// Every command phrase of core's command list is spoken by each voice at several rates,
// clean and with white noise at 20 dB SNR, placed in a stream with silence around it
// (with a small noise floor: synthetic silence is digital zero), and fed 10 ms at a
// time through a SpeechListener, as a microphone would deliver it. Non-command sentences
// (many of them near-misses of the commands) and the real recordings measure false
// accepts.
//
// Confirmation (core/confirmation.h): an accepted command that the dialog asks back
// (it moves the robot or deletes, or the recognizer's margin is low) is followed, for a
// command trial, by "yes" in the same voice, rate and noise, decided with the answer
// grammar; the trial is correct when that YES is heard. A non-command sentence accepted
// as a command that is asked back is cancelled (the person, who did not say it, stays
// silent): it is a false accept, but not one carried out.
//
// Latency is measured against a simulated real-time clock: chunk i of the stream
// "arrives" at (i + 1) * 10 ms, its processing starts when it has arrived and the
// previous chunk is done, and takes the wall time it really took. The latency of a
// command is the time its decision (the command, or the question) is done minus the
// time the last speech sample arrived: it includes the endpointer's hangover and any
// processing backlog, not just the final decode.
//
// The same schedule is also run on an own-core clock, where each chunk's processing lasts
// the listening thread's CPU time instead of its wall time: the latency the listener has
// when it has a core to itself. On a machine other processes load, the wall-clock latency
// holds the time the thread waited for a core; the own-core one does not.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/commands.h"
#include "pbd/core/status.h"
#include "pbd/speech/listener.h"
#include "pbd/speech/recognizer.h"

namespace pbd::bench {

// The three kinds of speech.
enum class SpeechSource { kEspeak, kBuiltVoices, kRecordings };
const char* toString(SpeechSource source);  // "espeak", "built_voices", "recordings"

struct SpeechTrial {
  SpeechSource source = SpeechSource::kEspeak;
  std::string text;                 // the sentence, or the recording's name
  std::optional<Command> expected;  // nullopt: not a command
  std::string voice;                // BenchVoice label; empty for a recording
  int rate_wpm = 0;
  double snr_db = -1;
  std::vector<speech::Utterance> utterances;
  std::optional<Command> accepted;  // the first command accepted, if any
  int accepted_count = 0;
  // The first accepted command was asked back (and, for a command trial, whether the
  // "yes" that followed was heard as YES).
  bool asked = false;
  bool confirmed = false;
  // Commands accepted and carried out: not asked back, or (command trials) confirmed.
  int carried_out = 0;
  // Commands: exactly the expected one accepted (and confirmed when asked back);
  // others: none accepted.
  bool correct = false;
  // Not in the tuning split: a voice outside the source's tuning voices, a sentence of a
  // held-out list, any real recording.
  bool held_out = false;
  // A sentence of the third list (thirdSentences(), by any voice): its own split.
  bool third_list = false;
  double latency_ms = -1;           // of the first accepted command (commands only)
  double decide_ms = -1;            // processing lag at that decision
  double latency_own_core_ms = -1;  // latency_ms on the own-core clock (see the top)
};

struct SpeechBenchOptions {
  // Which sources to run, in this order.
  std::vector<SpeechSource> sources = {SpeechSource::kEspeak, SpeechSource::kBuiltVoices, SpeechSource::kRecordings};

  // eSpeak NG. Its en-us+f3 variant was measured too (107/114 correct in calibration:
  // the en-us model confuses its LEFT and RIGHT); en-us+f5 is the female voice used.
  std::vector<std::string> voices = {"en-us", "en-us+f5", "en-gb", "en-us+m3"};
  std::vector<int> rates_wpm = {140, 175, 210};
  // Noise conditions of every source: SNR in dB; negative means clean (noise floor only).
  std::vector<double> snrs_db = {-1.0, 20.0};
  // Voices and rates for the non-command sentences; en-us+m3 is held out.
  std::vector<std::string> oog_voices = {"en-us", "en-gb", "en-us+m3"};
  // The voices whose trials (with the calibration sentences) the thresholds were tuned
  // on; every other trial is held out, reported apart (SpeechSplit).
  std::vector<std::string> tuning_voices = {"en-us", "en-gb"};
  std::vector<int> oog_rates_wpm = {175};

  // Voices built from real speakers (speech_voices.h labels), the same way.
  std::vector<std::string> built_voices = {"flite:slt",   "flite:rms", "flite:awb",
                                           "flite:kal16", "festival:cmu_us_slt_arctic_hts",
                                           "festival:kal_diphone"};
  std::vector<std::string> built_oog_voices = {"flite:slt", "festival:cmu_us_slt_arctic_hts"};
  std::vector<std::string> built_tuning_voices = {"flite:slt", "flite:rms"};
  // Their rates for the command trials (festival's voices speak at their own); one rate
  // keeps the whole run near the eSpeak part's length on this machine.
  std::vector<int> built_rates_wpm = {175};

  // Folders of real recordings (every .wav and .raw under each), held out entirely:
  // pocketsphinx-testdata's test speech, and alsa-utils' channel-test announcements
  // ("Front Center", "Rear Left", ...: one speaker, and one noise file).
  std::vector<std::string> recordings_dirs = {"/usr/share/pocketsphinx/test/data", "/usr/share/sounds/alsa"};

  // Run the tuning split only (tuning voices, calibration sentences; no recordings): for
  // calibrating without running, let alone seeing, the held-out trials. Default false.
  bool tuning_only = false;
  // Utterances a channel (source, voice, rate, noise) is warmed with before its trials:
  // its first planned trials, heard one after the other by a reset recognizer; every
  // trial of the channel starts from the state they leave (speech/README.md, "Warming a
  // channel"). Default 8.
  int warm_utterances = 8;
  // Seconds of the room (the trial's noise) before the speech of every stream: what the
  // listener hears before the person speaks. Its endpointer's noise floor and, with
  // ListenerOptions::hear_background, the recognizer front end's noise estimate learn
  // the room from it (speech/README.md, "The room before the first word"). Default 2.
  double lead_seconds = 2.0;
  // Listening threads, each with its own Recognizer: trial i of a source runs on thread
  // i mod jobs, each thread's trials in order, and the report lists them in the order
  // of one thread. Every trial starts from the same recognizer state, that of its
  // channel (source, voice, rate, noise) after the channel's first `warm_utterances`
  // trials were heard (Recognizer::setChannel()); the dither is each recognizer's own; each sentence is
  // synthesized in a process of its own. So a trial's decision depends neither on the
  // trials before it nor on `jobs` (SpeechBenchJobs; its ratios may move by ~0.1, a
  // decoder state not restored: speech/README.md, "Two listening threads"). Default 1.
  int jobs = 1;
  speech::RecognizerOptions recognizer;
  speech::ListenerOptions listener;
  // Called after each trial (progress, --verbose); never from two threads at once.
  std::function<void(const SpeechTrial&)> on_trial;
};

// The counts of a set of trials: all of one source, or one split of it.
struct SpeechSplit {
  int command_trials = 0;
  int correct = 0;
  double accuracy = 0;  // correct / command_trials (0 without command trials)
  int asked = 0;        // command trials whose command was asked back
  int oog_trials = 0;
  int false_accepts = 0;  // non-command trials with a command accepted (before confirmation)
  // Non-command trials with a command carried out (accepted and not asked back), and
  // among them those that move the robot or delete (asksBack()).
  int carried_out = 0;
  int risky_carried_out = 0;

  void add(const SpeechTrial& trial);  // counts one finished trial
  void finish();                       // sets accuracy
};

struct SpeechSourceReport {
  SpeechSource source = SpeechSource::kEspeak;
  SpeechSplit total;  // every trial of the source
  // Disjoint: tuning voices with the calibration sentences; the other voices' commands,
  // the second list (and the calibration sentences by other voices) and the recordings;
  // the third list.
  SpeechSplit tuning, held_out, third;
  double median_latency_ms = 0;
  double p90_latency_ms = 0;
  double max_latency_ms = 0;
  double median_decide_ms = 0;
  double median_latency_own_core_ms = 0;  // the latency on the own-core clock (see the top)
  double p90_latency_own_core_ms = 0;
};

struct SpeechBenchReport {
  std::vector<SpeechSourceReport> sources;  // in the order run
  double real_time_factor = 0;  // processing wall time (the listening thread) / audio time
  // CPU time / audio time of the listening thread (grammar and phone-loop decoders,
  // endpointer).
  double cpu_real_time_factor = 0;
  // Where the run's time went (wall seconds): synthesizing the speech, before each
  // source's trials (speech_bench.cpp, speakPlans()), and listening, summed over the
  // listening threads (both decoders, the endpointer, the confirmation round); how many
  // utterances were synthesized, and how many trials used one already synthesized (a
  // sentence's clean and noisy trials; a voice's "yes" at a rate).
  double speak_seconds = 0;
  double listen_seconds = 0;
  int syntheses = 0;
  int syntheses_reused = 0;
  std::vector<SpeechTrial> trials;
};

// The non-command sentences of the false-accept measurement: the ones the rejection
// thresholds were calibrated on, a held-out list (whose results were seen while rules
// were tried), and a third list written blind (speech3) as the unbiased check.
const std::vector<std::string>& outOfGrammarSentences();
const std::vector<std::string>& heldOutSentences();
const std::vector<std::string>& thirdSentences();
// `count` sentences of 3 to 6 common English words drawn at random (none a command):
// non-command speech with no relation to the commands. The same for a seed on every
// build. Seed 1 (30 sentences) is in the tuning split, seed 2 (30) held out.
std::vector<std::string> randomSentences(std::uint32_t seed, int count);
const std::vector<std::string>& randomTuningSentences();
const std::vector<std::string>& randomHeldOutSentences();

Status runSpeechBench(const SpeechBenchOptions& options, SpeechBenchReport* report);

}  // namespace pbd::bench
