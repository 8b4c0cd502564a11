#include "speech_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

#include "pbd/core/statistics.h"
#include "pbd/speech/audio.h"
#include "pbd/speech/synthesizer.h"

namespace pbd::bench {
namespace {

using speech::AudioBuffer;

constexpr std::size_t kChunk = speech::kRecognizerSampleRate / 100;  // 10 ms, as a sound card period
constexpr double kLeadSeconds = 0.5;
constexpr double kTailSeconds = 0.8;
constexpr double kNoiseFloorDbfs = -66.0;  // ~16 LSB RMS: a quiet microphone's floor

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::uint32_t seedOf(const std::string& text, const std::string& voice, int rate, double snr) {
  // FNV-1a: a deterministic noise realization per trial.
  std::uint32_t h = 2166136261u;
  auto mix = [&](const std::string& s) {
    for (unsigned char c : s) h = (h ^ c) * 16777619u;
  };
  mix(text);
  mix(voice);
  mix(std::to_string(rate));
  mix(std::to_string(static_cast<int>(snr)));
  return h;
}

}  // namespace

const std::vector<std::string>& outOfGrammarSentences() {
  // Everyday sentences a person might say near the robot, half of them sharing words
  // with the commands ("open", "save", "delete", "right", "stop", "next", ...).
  static const std::vector<std::string> kSentences = {
      "what time is it",
      "the weather is nice today",
      "hello robot how are you",
      "please pick up the red cup",
      "I think we are done here",
      "can you hear me",
      "thank you very much",
      "let me show you how",
      "that looks good to me",
      "where did I put my keys",
      "open the door",
      "close the window please",
      "save the file",
      "delete my email",
      "that is the right answer",
      "hold on a second",
      "record a video",
      "see you next time",
      "stop doing that",
      "turn left at the corner",
      "what happened last night",
      "all of them are here",
      "execute the plan",
      "test the robot again",
      "go to the previous page",
      "create a new folder",
      "release the brake",
      "move the arm a little",
      "strike a pose",
      "my hand is cold",
  };
  return kSentences;
}

const std::vector<std::string>& heldOutSentences() {
  // Written after the thresholds were chosen on the list above and never used to
  // tune anything: the false accepts on these are an unbiased check.
  static const std::vector<std::string> kSentences = {
      "could you pass me the salt",
      "I left my phone in the car",
      "we need more boxes over there",
      "the meeting starts at noon",
      "put it back where it was",
      "is this the right table",
      "open a new window",
      "let us try that one more time",
      "hold it right there",
      "that was the last one",
      "he closed the door behind him",
      "the robot moved its arm",
      "stop the music",
      "next please",
      "save me a seat",
      // Added later (speech/README.md, "Rejection rules tried"): near-misses of the
      // commands, written before two more rejection rules were tried, and not used to
      // tune anything (neither rule was adopted).
      "the test is tomorrow",
      "release the hounds",
      "hold my hand",
      "open your left eye",
      "close the right drawer",
      "create a new account",
      "record the next song",
      "save the date",
      "execute the order",
      "stop the car",
      "delete the last message",
      "the next station please",
      "the previous owner",
      "undo the knot",
      "a microphone check",
      "raise your right arm",
      "lift the left hand",
      "pose for the camera",
      "all of the objects",
      "new direction",
  };
  return kSentences;
}

const std::vector<std::string>& thirdSentences() {
  // Written on 2026-12-18 (speech3) before any recognizer change was measured on them
  // and before they were run at all: everyday sentences and near-misses of the
  // commands, in the style of the two lists above. The second list's results were
  // seen while rules were tried, so this one is the blind check.
  static const std::vector<std::string> kSentences = {
      "pass the butter please",
      "my back hurts a little",
      "the kids are asleep",
      "we ran out of milk",
      "turn the music down",
      "did you feed the cat",
      "it is getting late",
      "I will call you tomorrow",
      "how much does it cost",
      "the train was late again",
      "put the kettle on",
      "where is the bathroom",
      "nice to meet you",
      "I do not know yet",
      "the door is locked",
      "can I borrow your pen",
      "it smells like rain",
      "the coffee is cold",
      "leave it on the table",
      "grab the other one",
      "test the speakers",
      "a microwave oven",
      "release the pressure",
      "release the kraken",
      "hold the door",
      "hold your horses",
      "open the right drawer",
      "close your hand",
      "left hand drive",
      "the right hand side",
      "create a new account for me",
      "record the show tonight",
      "object to that",
      "save the best for last",
      "a safe pose",
      "execute the command",
      "stop the execution of the prisoner",
      "delete the last photo",
      "delete all of them",
      "the next one please",
      "the previous day",
      "undo the last change",
      "unplug the toaster",
      "an open hand",
      "the last action hero",
  };
  return kSentences;
}

void SpeechSplit::add(const SpeechTrial& trial) {
  if (trial.expected) {
    ++command_trials;
    if (trial.correct) ++correct;
  } else {
    ++oog_trials;
    if (!trial.correct) ++false_accepts;
  }
}

void SpeechSplit::finish() {
  accuracy = command_trials ? static_cast<double>(correct) / command_trials : 0;
}

Status runSpeechBench(const SpeechBenchOptions& options, SpeechBenchReport* report) {
  std::unique_ptr<speech::Recognizer> recognizer;
  Status status = speech::Recognizer::create(options.recognizer, &recognizer);
  if (!status.ok()) return status;
  *report = SpeechBenchReport{};
  double audio_seconds = 0, busy_seconds = 0, cpu_seconds = 0;
  auto isTuningVoice = [&](const std::string& voice) {
    return std::find(options.tuning_voices.begin(), options.tuning_voices.end(), voice) != options.tuning_voices.end();
  };

  auto runTrial = [&](const std::string& text, std::optional<Command> expected, const std::string& voice, int rate,
                      double snr) -> Status {
    speech::SynthesizerOptions synth;
    synth.voice = voice;
    synth.rate_wpm = rate;
    AudioBuffer spoken;
    Status s = speech::synthesize(text, synth, &spoken);
    if (!s.ok()) return s;
    spoken = speech::resample(spoken, speech::kRecognizerSampleRate);

    AudioBuffer stream;
    const std::size_t lead = static_cast<std::size_t>(kLeadSeconds * speech::kRecognizerSampleRate);
    stream.samples.assign(lead, 0);
    stream.samples.insert(stream.samples.end(), spoken.samples.begin(), spoken.samples.end());
    stream.samples.resize(stream.samples.size() + static_cast<std::size_t>(kTailSeconds * speech::kRecognizerSampleRate), 0);
    const double speech_end = (lead + speech::speechEndSample(spoken)) / static_cast<double>(speech::kRecognizerSampleRate);
    const std::uint32_t seed = seedOf(text, voice, rate, snr);
    if (snr >= 0) speech::addNoiseAtSnr(&stream, snr, seed);
    speech::addNoiseFloor(&stream, kNoiseFloorDbfs, seed + 1);

    SpeechTrial trial;
    trial.text = text;
    trial.expected = expected;
    trial.voice = voice;
    trial.rate_wpm = rate;
    trial.snr_db = snr;
    std::vector<std::size_t> decided_in_chunk;
    std::size_t chunk = 0;
    speech::SpeechListener listener(*recognizer, options.listener, [&](const speech::Utterance& u) {
      trial.utterances.push_back(u);
      decided_in_chunk.push_back(chunk);
    });
    // Simulated real-time clock (see the header).
    std::vector<double> done_at;
    double clock = 0;
    const double cpu0 = threadCpuSeconds();
    for (std::size_t i = 0; i < stream.samples.size(); i += kChunk, ++chunk) {
      const std::size_t n = std::min(kChunk, stream.samples.size() - i);
      const double arrives = static_cast<double>(i + n) / speech::kRecognizerSampleRate;
      const auto t0 = std::chrono::steady_clock::now();
      listener.feed(stream.samples.data() + i, n);
      const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      busy_seconds += took;
      clock = std::max(clock, arrives) + took;
      done_at.push_back(clock);
    }
    {
      const auto t0 = std::chrono::steady_clock::now();
      listener.finish();
      const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      busy_seconds += took;
      done_at.push_back(clock + took);
    }
    audio_seconds += stream.durationSeconds();
    cpu_seconds += threadCpuSeconds() - cpu0;

    for (std::size_t k = 0; k < trial.utterances.size(); ++k) {
      const auto& u = trial.utterances[k];
      if (!u.recognition.accepted()) continue;
      ++trial.accepted_count;
      if (!trial.accepted) {
        trial.accepted = u.recognition.command;
        const std::size_t c = std::min(decided_in_chunk[k], done_at.size() - 1);
        trial.latency_ms = 1000.0 * (done_at[c] - speech_end);
        const double arrived = std::min(static_cast<double>((c + 1) * kChunk), static_cast<double>(stream.samples.size())) /
                               speech::kRecognizerSampleRate;
        trial.decide_ms = 1000.0 * (done_at[c] - arrived);
      }
    }
    const bool tuning_voice = isTuningVoice(voice);
    auto inList = [&](const std::vector<std::string>& list) {
      return std::find(list.begin(), list.end(), text) != list.end();
    };
    if (expected) {
      trial.correct = trial.accepted_count == 1 && trial.accepted == expected;
      trial.held_out = !tuning_voice;
    } else {
      trial.correct = trial.accepted_count == 0;
      trial.third_list = inList(thirdSentences());
      trial.held_out = !tuning_voice || trial.third_list || inList(heldOutSentences());
    }
    report->total.add(trial);
    (trial.third_list ? report->third : trial.held_out ? report->held_out : report->tuning).add(trial);
    if (options.on_trial) options.on_trial(trial);
    report->trials.push_back(std::move(trial));
    return Status::Ok();
  };

  for (const std::string& voice : options.voices) {
    if (options.tuning_only && !isTuningVoice(voice)) continue;
    for (int rate : options.rates_wpm)
      for (double snr : options.snrs_db)
        for (const CommandInfo& info : allCommands()) {
          // Say the phrase as written in the command list, in lower case.
          std::string text(info.phrase);
          std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
          status = runTrial(text, info.command, voice, rate, snr);
          if (!status.ok()) return status;
        }
  }
  for (const std::string& voice : options.oog_voices) {
    if (options.tuning_only && !isTuningVoice(voice)) continue;
    for (int rate : options.oog_rates_wpm)
      for (double snr : options.snrs_db)
        for (const auto* list : {&outOfGrammarSentences(), &heldOutSentences(), &thirdSentences()}) {
          if (options.tuning_only && list != &outOfGrammarSentences()) continue;
          for (const std::string& sentence : *list) {
            status = runTrial(sentence, std::nullopt, voice, rate, snr);
            if (!status.ok()) return status;
          }
        }
  }

  std::vector<double> latencies, decides;
  for (const SpeechTrial& t : report->trials)
    if (t.expected && t.accepted) {
      latencies.push_back(t.latency_ms);
      decides.push_back(t.decide_ms);
    }
  for (SpeechSplit* split : {&report->total, &report->tuning, &report->held_out, &report->third}) split->finish();
  report->median_latency_ms = percentile(latencies, 0.5);
  report->p90_latency_ms = percentile(latencies, 0.9);
  report->max_latency_ms = latencies.empty() ? 0 : *std::max_element(latencies.begin(), latencies.end());
  report->median_decide_ms = percentile(decides, 0.5);
  report->real_time_factor = audio_seconds > 0 ? busy_seconds / audio_seconds : 0;
  report->cpu_real_time_factor = audio_seconds > 0 ? cpu_seconds / audio_seconds : 0;
  return Status::Ok();
}

}  // namespace pbd::bench
