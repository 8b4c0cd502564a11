// `pbd listen`, `pbd say` and `pbd bench speech`.
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "pbd/core/commands.h"
#include "pbd/speech/audio.h"
#include "pbd/speech/audio_device.h"
#include "pbd/speech/listener.h"
#include "pbd/speech/recognizer.h"
#include "pbd/speech/synthesizer.h"
#ifdef PBD_HAVE_SPEECH_BENCH
#include "speech_bench.h"
#endif

namespace pbd::cli {
namespace {

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string num(double v, int precision = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

struct ListenArgs {
  std::string input;
  bool raw = false;
  bool json = false;
  std::string device = "default";
  speech::RecognizerOptions recognizer;
  speech::ListenerOptions listener;
};

int runListen(const ListenArgs& args) {
  std::unique_ptr<speech::Recognizer> recognizer;
  Status status = speech::Recognizer::create(args.recognizer, &recognizer);
  if (!status.ok()) {
    std::cerr << "pbd listen: " << status.message() << "\n";
    return kExitFailure;
  }
  std::vector<speech::Utterance> utterances;
  speech::SpeechListener listener(*recognizer, args.listener, [&](const speech::Utterance& u) {
    utterances.push_back(u);
    if (args.json) return;
    const auto& r = u.recognition;
    if (r.accepted()) {
      std::cout << commandInfo(*r.command).phrase << std::endl;
    } else {
      std::cerr << "ignored " << num(u.start_seconds, 2) << "-" << num(u.end_seconds, 2)
                << " s: " << speech::toString(r.outcome);
      if (!r.hypothesis.empty()) std::cerr << " (closest command: \"" << r.hypothesis << "\")";
      std::cerr << "\n";
    }
  });
  speech::WavInfo info;
  if (args.input.empty()) {
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    if (!args.json) std::cerr << "listening on ALSA device '" << args.device << "' (Ctrl-C stops)\n";
    status = listener.listenMicrophone(args.device, g_stop);
  } else if (args.raw) {
    status = listener.listenRaw(args.input);
  } else {
    // Validate (and report the format) before listening.
    speech::AudioBuffer probe;
    status = speech::readWav(args.input, &probe, &info);
    if (status.ok()) status = listener.listenWav(args.input);
  }
  if (!status.ok()) {
    std::cerr << "pbd listen: " << status.message() << "\n";
    return kExitFailure;
  }
  if (args.json) {
    std::ostringstream j;
    j << "{\n  \"input\": " << jsonString(args.input.empty() ? "alsa:" + args.device : args.input);
    if (!args.input.empty() && !args.raw)
      j << ",\n  \"format\": {\"sample_rate\": " << info.sample_rate << ", \"channels\": " << info.channels
        << ", \"bits_per_sample\": " << info.bits_per_sample << ", \"float\": " << (info.is_float ? "true" : "false")
        << ", \"resampled\": " << (info.sample_rate != speech::kRecognizerSampleRate ? "true" : "false") << "}";
    j << ",\n  \"commands\": [";
    bool first = true;
    for (const auto& u : utterances)
      if (u.recognition.accepted()) {
        j << (first ? "" : ", ") << jsonString(std::string(commandInfo(*u.recognition.command).id));
        first = false;
      }
    j << "],\n  \"utterances\": [";
    for (std::size_t i = 0; i < utterances.size(); ++i) {
      const auto& u = utterances[i];
      const auto& r = u.recognition;
      j << (i ? "," : "") << "\n    {\"start_s\": " << num(u.start_seconds, 2) << ", \"end_s\": " << num(u.end_seconds, 2)
        << ", \"outcome\": " << jsonString(speech::toString(r.outcome)) << ", \"command\": "
        << (r.command ? jsonString(std::string(commandInfo(*r.command).id)) : "null")
        << ", \"hypothesis\": " << jsonString(r.hypothesis) << ", \"utterance_llr\": " << num(r.utterance_llr)
        << ", \"worst_word_llr\": " << num(r.worst_word_llr) << ", \"worst_word\": " << jsonString(r.worst_word)
        << ", \"silence_llr\": " << num(r.silence_llr) << ", \"frames\": " << r.frames << "}";
    }
    j << (utterances.empty() ? "" : "\n  ") << "]\n}\n";
    std::cout << j.str();
  }
  return kExitOk;
}

struct SayArgs {
  std::string text;
  std::string output;
  std::string device = "default";
  speech::SynthesizerOptions synth;
};

int runSay(const SayArgs& args) {
  speech::AudioBuffer audio;
  Status status = speech::synthesize(args.text, args.synth, &audio);
  if (status.ok()) {
    if (args.output.empty()) {
      status = speech::playAudio(audio, args.device);
    } else {
      status = speech::writeWav(args.output, speech::resample(audio, speech::kRecognizerSampleRate));
    }
  }
  if (!status.ok()) {
    std::cerr << "pbd say: " << status.message() << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

void addRecognizerOptions(CLI::App* cmd, speech::RecognizerOptions* r) {
  cmd->add_option("--model", r->acoustic_model, "Pocketsphinx acoustic model directory")->capture_default_str();
  cmd->add_option("--dict", r->dictionary, "Pronunciation dictionary")->capture_default_str();
  cmd->add_option("--phone-lm", r->phone_lm, "Phone language model of the reference decoder")->capture_default_str();
  cmd->add_option("--min-utterance-llr", r->min_utterance_llr, "Reject below this per-frame LLR")->capture_default_str();
  cmd->add_option("--min-single-word-llr", r->min_single_word_llr, "The same for a one-word command")
      ->capture_default_str();
  cmd->add_option("--min-word-llr", r->min_word_llr, "Reject when a word is below this LLR")->capture_default_str();
  cmd->add_option("--min-silence-llr", r->min_silence_llr, "Reject when a silence is below this LLR")
      ->capture_default_str();
}

#ifdef PBD_HAVE_SPEECH_BENCH
struct BenchArgs {
  bool json = false;
  bool quick = false;
  bool verbose = false;
  bool oog_only = false;
  bench::SpeechBenchOptions options;
};

std::string trialJson(const bench::SpeechTrial& t) {
  std::ostringstream j;
  j << "{\"text\": " << jsonString(t.text) << ", \"expected\": "
    << (t.expected ? jsonString(std::string(commandInfo(*t.expected).id)) : "null")
    << ", \"held_out\": " << (t.held_out ? "true" : "false") << ", \"third_list\": " << (t.third_list ? "true" : "false")
    << ", \"voice\": " << jsonString(t.voice) << ", \"rate_wpm\": " << t.rate_wpm
    << ", \"snr_db\": " << (t.snr_db < 0 ? std::string("null") : num(t.snr_db, 0)) << ", \"accepted\": "
    << (t.accepted ? jsonString(std::string(commandInfo(*t.accepted).id)) : "null") << ", \"utterances\": [";
  for (std::size_t i = 0; i < t.utterances.size(); ++i) {
    const auto& r = t.utterances[i].recognition;
    j << (i ? ", " : "") << "{\"outcome\": " << jsonString(speech::toString(r.outcome))
      << ", \"hypothesis\": " << jsonString(r.hypothesis) << ", \"utterance_llr\": " << num(r.utterance_llr)
      << ", \"worst_word_llr\": " << num(r.worst_word_llr) << ", \"silence_llr\": " << num(r.silence_llr) << "}";
  }
  j << "]}";
  return j.str();
}

// One split of the trials (SpeechSplit) as JSON.
std::string splitJson(const bench::SpeechSplit& s) {
  std::ostringstream j;
  j << "{\"command_trials\": " << s.command_trials << ", \"correct\": " << s.correct << ", \"accuracy\": "
    << num(s.accuracy, 4) << ", \"out_of_grammar_trials\": " << s.oog_trials << ", \"false_accepts\": "
    << s.false_accepts << "}";
  return j.str();
}

int runBench(BenchArgs args) {
  if (args.quick) {
    args.options.voices = {"en-us"};
    args.options.rates_wpm = {175};
    args.options.oog_voices = {"en-us"};
  }
  if (args.oog_only) args.options.voices.clear();
  if (args.verbose)
    args.options.on_trial = [](const bench::SpeechTrial& t) {
      std::cerr << (t.correct ? "ok   " : "FAIL ") << trialJson(t) << "\n";
    };
  bench::SpeechBenchReport rep;
  Status status = bench::runSpeechBench(args.options, &rep);
  if (!status.ok()) {
    std::cerr << "pbd bench speech: " << status.message() << "\n";
    return kExitFailure;
  }
  const bench::SpeechSplit& all = rep.total;
  // Non-command trials outside the tuning split: the held-out and the third split's.
  const int held_out_trials = all.oog_trials - rep.tuning.oog_trials;
  const int held_out_false_accepts = all.false_accepts - rep.tuning.false_accepts;
  const bool meets = all.accuracy >= 0.98 && all.false_accepts == 0 && rep.median_latency_ms <= 300;
  std::vector<const bench::SpeechTrial*> failures;
  for (const auto& t : rep.trials)
    if (!t.correct) failures.push_back(&t);
  if (args.json) {
    std::ostringstream j;
    j << "{\n  \"accuracy\": " << num(all.accuracy, 4) << ",\n  \"false_accepts\": " << all.false_accepts
      << ",\n  \"median_latency_ms\": " << num(rep.median_latency_ms, 1) << ",\n  \"p90_latency_ms\": "
      << num(rep.p90_latency_ms, 1) << ",\n  \"max_latency_ms\": " << num(rep.max_latency_ms, 1)
      << ",\n  \"median_decide_ms\": " << num(rep.median_decide_ms, 1) << ",\n  \"real_time_factor\": "
      << num(rep.real_time_factor, 3) << ",\n  \"cpu_real_time_factor\": " << num(rep.cpu_real_time_factor, 3)
      << ",\n  \"command_trials\": " << all.command_trials << ",\n  \"correct\": " << all.correct
      << ",\n  \"out_of_grammar_trials\": " << all.oog_trials << ",\n  \"held_out_trials\": " << held_out_trials
      << ",\n  \"held_out_false_accepts\": " << held_out_false_accepts << ",\n  \"tuning\": " << splitJson(rep.tuning)
      << ",\n  \"held_out\": " << splitJson(rep.held_out) << ",\n  \"third\": " << splitJson(rep.third)
      << ",\n  \"tuning_voices\": [";
    for (std::size_t i = 0; i < args.options.tuning_voices.size(); ++i)
      j << (i ? ", " : "") << jsonString(args.options.tuning_voices[i]);
    j << "],\n  \"oog_voices\": [";
    for (std::size_t i = 0; i < args.options.oog_voices.size(); ++i)
      j << (i ? ", " : "") << jsonString(args.options.oog_voices[i]);
    j << "],\n  \"voices\": [";
    for (std::size_t i = 0; i < args.options.voices.size(); ++i)
      j << (i ? ", " : "") << jsonString(args.options.voices[i]);
    j << "],\n  \"rates_wpm\": [";
    for (std::size_t i = 0; i < args.options.rates_wpm.size(); ++i) j << (i ? ", " : "") << args.options.rates_wpm[i];
    j << "],\n  \"snr_db\": [";
    for (std::size_t i = 0; i < args.options.snrs_db.size(); ++i)
      j << (i ? ", " : "") << (args.options.snrs_db[i] < 0 ? std::string("null") : num(args.options.snrs_db[i], 0));
    j << "],\n  \"thresholds\": {\"min_utterance_llr\": " << num(args.options.recognizer.min_utterance_llr, 2)
      << ", \"min_single_word_llr\": " << num(args.options.recognizer.min_single_word_llr, 2)
      << ", \"min_word_llr\": " << num(args.options.recognizer.min_word_llr, 2)
      << ", \"min_silence_llr\": " << num(args.options.recognizer.min_silence_llr, 2) << "},\n  \"hangover_s\": " << num(args.options.listener.hangover_seconds, 2);
    j << ",\n  \"targets\": {\"accuracy\": 0.98, \"false_accepts\": 0, \"median_latency_ms\": 300},\n  \"meets_targets\": "
      << (meets ? "true" : "false") << ",\n  \"failures\": [";
    for (std::size_t i = 0; i < failures.size(); ++i) j << (i ? "," : "") << "\n    " << trialJson(*failures[i]);
    j << (failures.empty() ? "" : "\n  ") << "]\n}\n";
    std::cout << j.str();
  } else {
    std::cout << "speech benchmark (eSpeak NG voices x rates x {clean, 20 dB SNR}, fed in 10 ms chunks)\n"
              << "  command accuracy     " << all.correct << " / " << all.command_trials << " = "
              << num(100 * all.accuracy, 2) << " %   (target >= 98 %)\n"
              << "  false accepts        " << all.false_accepts << " / " << all.oog_trials
              << " non-command sentences   (target 0); of them held out: " << held_out_false_accepts << " / "
              << held_out_trials << "\n"
              << "  tuned on (--tuning-voices, calibration sentences): accuracy " << rep.tuning.correct << " / "
              << rep.tuning.command_trials << ", false accepts " << rep.tuning.false_accepts << " / "
              << rep.tuning.oog_trials << "\n"
              << "  held out (other voices, second sentence list):     accuracy " << rep.held_out.correct << " / "
              << rep.held_out.command_trials << ", false accepts " << rep.held_out.false_accepts << " / "
              << rep.held_out.oog_trials << "\n"
              << "  third sentence list (written blind, all voices):   false accepts " << rep.third.false_accepts
              << " / " << rep.third.oog_trials << "\n"
              << "  latency, end of speech to command: median " << num(rep.median_latency_ms, 1) << " ms, p90 "
              << num(rep.p90_latency_ms, 1) << " ms, max " << num(rep.max_latency_ms, 1)
              << " ms   (target median <= 300 ms)\n"
              << "  of which processing after the endpoint: median " << num(rep.median_decide_ms, 1) << " ms\n"
              << "  real-time factor     " << num(rep.real_time_factor, 3) << " wall, " << num(rep.cpu_real_time_factor, 3)
              << " CPU of the listening thread\n"
              << "  targets " << (meets ? "met" : "NOT met") << "\n";
    for (const auto* t : failures) std::cout << "  failed: " << trialJson(*t) << "\n";
  }
  return kExitOk;
}
#endif

}  // namespace

void registerSpeechCommands(CLI::App& app) {
  auto listen_args = std::make_shared<ListenArgs>();
  auto* listen = app.add_subcommand(
      "listen", "Recognize spoken commands in a WAV file (or a raw 16 kHz stream, or the microphone) and print them");
  listen->add_option("input", listen_args->input,
                     "WAV file (any PCM rate >= 8 kHz, resampled), raw stream with --raw ('-' = stdin); none: microphone");
  listen->add_flag("--raw", listen_args->raw, "Input is raw 16 kHz mono 16-bit little-endian samples");
  listen->add_flag("--json", listen_args->json, "Print every utterance and decision as JSON");
  listen->add_option("--device", listen_args->device, "ALSA capture device when no input is given")->capture_default_str();
  listen->add_option("--hangover", listen_args->listener.hangover_seconds, "Silence (s) that ends an utterance")
      ->capture_default_str();
  addRecognizerOptions(listen, &listen_args->recognizer);
  listen->callback([listen_args] {
    const int rc = runListen(*listen_args);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });

  auto say_args = std::make_shared<SayArgs>();
  auto* say = app.add_subcommand("say", "Speak TEXT with eSpeak NG on the sound card, or write it to a WAV file");
  say->add_option("text", say_args->text, "What to say")->required();
  say->add_option("-o,--output", say_args->output, "Write a 16 kHz mono WAV file instead of playing");
  say->add_option("--device", say_args->device, "ALSA playback device")->capture_default_str();
  say->add_option("--voice", say_args->synth.voice, "eSpeak NG voice (en-us, en-gb, en-us+f3, ...)")
      ->capture_default_str();
  say->add_option("--rate", say_args->synth.rate_wpm, "Words per minute (80..450)")->capture_default_str();
  say->add_option("--pitch", say_args->synth.pitch, "Pitch (0..100)")->capture_default_str();
  say->callback([say_args] {
    const int rc = runSay(*say_args);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
}

void registerSpeechBench(CLI::App& bench) {
#ifdef PBD_HAVE_SPEECH_BENCH
  auto args = std::make_shared<BenchArgs>();
  auto* cmd = bench.add_subcommand("speech", "Spoken command accuracy, false accepts and latency (eSpeak NG speech)");
  cmd->add_flag("--json", args->json, "Print JSON (accuracy, false_accepts, median_latency_ms, ...)");
  cmd->add_flag("--quick", args->quick, "One voice and rate only");
  cmd->add_flag("--verbose", args->verbose, "Print every trial to stderr");
  cmd->add_option("--voices", args->options.voices, "eSpeak NG voices of the command trials")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--rates", args->options.rates_wpm, "Speaking rates (words per minute) of the command trials")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--oog-voices", args->options.oog_voices, "eSpeak NG voices of the non-command sentences")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_flag("--oog-only", args->oog_only, "Only the non-command sentences");
  cmd->add_flag("--tuning-only", args->options.tuning_only,
                "Only the tuning split (tuning voices, calibration sentences): for calibrating blind to the held-out one");
  cmd->add_option("--tuning-voices", args->options.tuning_voices,
                  "Voices whose trials (with the calibration sentences) the thresholds were tuned on; the rest is "
                  "reported as held out")
      ->delimiter(',')
      ->capture_default_str();
  addRecognizerOptions(cmd, &args->options.recognizer);
  cmd->add_option("--hangover", args->options.listener.hangover_seconds, "Silence (s) that ends an utterance")
      ->capture_default_str();
  cmd->callback([args] {
    const int rc = runBench(*args);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
#else
  (void)bench;
#endif
}

}  // namespace pbd::cli
