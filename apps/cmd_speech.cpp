// `pbd listen`, `pbd say` and `pbd bench speech`.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdlib>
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
#include "pbd/speech/session_voice.h"
#include "pbd/speech/synthesizer.h"
#ifdef PBD_HAVE_SPEECH_BENCH
#include <nlohmann/json.hpp>

#include "pbd/core/stopwatch.h"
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
  speech::VoiceDialogOptions dialog;
};

// What `pbd listen` prints for one turn of the dialog (ConfirmationDialog: what a
// session would do, without one).
struct ListenTurn {
  speech::VoiceEvent event;
  std::string decision;  // "carried_out", "asked", "cancelled", "no_question", "" (rejected)
};

std::string decisionOf(const speech::VoiceEvent& e) {
  if (!e.response) return "";
  switch (e.response->outcome) {
    case Response::Outcome::kDone: return "carried_out";
    case Response::Outcome::kAsked: return "asked";
    case Response::Outcome::kNoChange: return "cancelled";
    case Response::Outcome::kRefused: return "no_question";
  }
  return "";
}

void printTurn(const ListenTurn& t) {
  const auto& u = t.event.utterance;
  const auto& r = u.recognition;
  const std::string when = num(u.start_seconds, 2) + "-" + num(u.end_seconds, 2) + " s: ";
  const std::string phrase = t.event.response ? std::string(commandInfo(t.event.response->command).phrase) : "";
  if (t.decision == "carried_out") {
    std::cout << phrase << std::endl;
  } else if (t.decision == "asked") {
    std::cerr << "asked back " << when << t.event.response->sentence << " (YES or NO)\n";
  } else if (t.decision == "cancelled") {
    std::cerr << "cancelled " << phrase << (t.event.expired ? ": no answer" : ": NO") << "\n";
  } else if (t.decision == "no_question") {
    std::cerr << "ignored " << when << "an answer with no question\n";
  } else {
    std::cerr << "ignored " << when << speech::toString(r.outcome);
    if (!r.hypothesis.empty()) std::cerr << " (closest command: \"" << r.hypothesis << "\")";
    std::cerr << "\n";
  }
}

std::string turnJson(const ListenTurn& t) {
  const auto& u = t.event.utterance;
  const auto& r = u.recognition;
  std::ostringstream j;
  if (t.event.expired) {
    j << "{\"expired\": true, \"decision\": \"cancelled\", \"command\": "
      << jsonString(std::string(commandInfo(t.event.response->command).id)) << "}";
    return j.str();
  }
  j << "{\"start_s\": " << num(u.start_seconds, 2) << ", \"end_s\": " << num(u.end_seconds, 2)
    << ", \"outcome\": " << jsonString(speech::toString(r.outcome)) << ", \"command\": "
    << (r.command ? jsonString(std::string(commandInfo(*r.command).id)) : "null")
    << ", \"answer\": " << (r.answer ? jsonString(toString(*r.answer)) : "null")
    << ", \"decision\": " << (t.decision.empty() ? "null" : jsonString(t.decision))
    << ", \"hypothesis\": " << jsonString(r.hypothesis) << ", \"utterance_llr\": " << num(r.utterance_llr)
    << ", \"worst_word_llr\": " << num(r.worst_word_llr) << ", \"worst_word\": " << jsonString(r.worst_word)
    << ", \"silence_llr\": " << num(r.silence_llr) << ", \"margin\": " << num(r.margin)
    << ", \"uncertain\": " << (r.uncertain ? "true" : "false") << ", \"frames\": " << r.frames << "}";
  return j.str();
}

int runListen(const ListenArgs& args) {
  std::unique_ptr<speech::Recognizer> recognizer;
  Status status = speech::Recognizer::create(args.recognizer, &recognizer);
  if (!status.ok()) {
    std::cerr << "pbd listen: " << status.message() << "\n";
    return kExitFailure;
  }
  std::vector<ListenTurn> turns;
  speech::ConfirmationDialog dialog;
  speech::VoiceSessionDriver driver(dialog, *recognizer, args.dialog, [&](const speech::VoiceEvent& e) {
    turns.push_back({e, decisionOf(e)});
    if (!args.json) printTurn(turns.back());
  });
  speech::WavInfo info;
  if (args.input.empty()) {
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    if (!args.json) std::cerr << "listening on ALSA device '" << args.device << "' (Ctrl-C stops)\n";
    status = driver.listenMicrophone(args.device, g_stop);
  } else if (args.raw) {
    status = driver.listenRaw(args.input);
  } else {
    // Validate (and report the format) before listening.
    speech::AudioBuffer probe;
    status = speech::readWav(args.input, &probe, &info);
    if (status.ok()) status = driver.listenWav(args.input);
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
    // The commands carried out (after any confirmation), in order.
    j << ",\n  \"commands\": [";
    bool first = true;
    for (const auto& t : turns)
      if (t.decision == "carried_out") {
        j << (first ? "" : ", ") << jsonString(std::string(commandInfo(t.event.response->command).id));
        first = false;
      }
    j << "],\n  \"utterances\": [";
    for (std::size_t i = 0; i < turns.size(); ++i) j << (i ? "," : "") << "\n    " << turnJson(turns[i]);
    j << (turns.empty() ? "" : "\n  ") << "]\n}\n";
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
  cmd->add_option("--min-answer-llr", r->min_answer_llr, "The same for YES or NO after a question")
      ->capture_default_str();
  cmd->add_option("--min-word-llr", r->min_word_llr, "Reject when a word is below this LLR")->capture_default_str();
  cmd->add_option("--min-silence-llr", r->min_silence_llr, "Reject when a silence is below this LLR")
      ->capture_default_str();
  cmd->add_option("--min-certain-margin", r->min_certain_margin,
                  "Ask a spoken command back when its margin above the thresholds is below this (0 = never)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

#ifdef PBD_HAVE_SPEECH_BENCH
struct BenchArgs {
  bool json = false;
  bool quick = false;
  bool verbose = false;
  bool oog_only = false;
  int progress_every = 0;  // trials between progress lines on stderr; 0: none
  std::vector<std::string> sources = {"espeak", "built_voices", "recordings"};
  bench::SpeechBenchOptions options;
};

using ojson = nlohmann::ordered_json;

ojson trialJson(const bench::SpeechTrial& t) {
  auto id = [](const std::optional<Command>& c) { return c ? ojson(std::string(commandInfo(*c).id)) : ojson(nullptr); };
  ojson j = {{"source", bench::toString(t.source)}, {"text", t.text}, {"expected", id(t.expected)},
             {"held_out", t.held_out}, {"third_list", t.third_list}, {"voice", t.voice}, {"rate_wpm", t.rate_wpm},
             {"snr_db", t.snr_db < 0 ? ojson(nullptr) : ojson(t.snr_db)}, {"accepted", id(t.accepted)},
             {"asked", t.asked}, {"confirmed", t.confirmed}, {"carried_out", t.carried_out},
             {"latency_ms", t.latency_ms}, {"latency_own_core_ms", t.latency_own_core_ms}};
  j["utterances"] = ojson::array();
  for (const auto& u : t.utterances) {
    const auto& r = u.recognition;
    j["utterances"].push_back({{"outcome", speech::toString(r.outcome)}, {"hypothesis", r.hypothesis},
                               {"utterance_llr", r.utterance_llr}, {"worst_word_llr", r.worst_word_llr},
                               {"silence_llr", r.silence_llr}, {"worst_word", r.worst_word},
                               {"margin", r.margin}, {"uncertain", r.uncertain}});
  }
  return j;
}

// One split of the trials (SpeechSplit) as JSON.
ojson splitJson(const bench::SpeechSplit& s) {
  return {{"command_trials", s.command_trials}, {"correct", s.correct}, {"accuracy", s.accuracy},
          {"asked_back", s.asked}, {"out_of_grammar_trials", s.oog_trials}, {"false_accepts", s.false_accepts},
          {"carried_out", s.carried_out}, {"risky_carried_out", s.risky_carried_out}};
}

ojson sourceJson(const bench::SpeechSourceReport& r) {
  return {{"trials", r.total.command_trials + r.total.oog_trials},
          {"command_trials", r.total.command_trials},
          {"non_command_trials", r.total.oog_trials},
          {"all", splitJson(r.total)},          {"tuning", splitJson(r.tuning)},
          {"held_out", splitJson(r.held_out)},  {"third", splitJson(r.third)},
          {"median_latency_ms", r.median_latency_ms}, {"p90_latency_ms", r.p90_latency_ms},
          {"max_latency_ms", r.max_latency_ms},       {"median_decide_ms", r.median_decide_ms},
          {"median_latency_own_core_ms", r.median_latency_own_core_ms},
          {"p90_latency_own_core_ms", r.p90_latency_own_core_ms}};
}

// The targets (speech/README.md), each with its value and whether it is met; a target
// whose source was not run is left out.
ojson targetsJson(const bench::SpeechBenchReport& rep) {
  ojson t = ojson::object();
  for (const auto& s : rep.sources) {
    if (s.source == bench::SpeechSource::kRecordings)
      t["recordings_commands_accepted"] = {{"value", s.total.false_accepts}, {"target", 0},
                                           {"met", s.total.false_accepts == 0}};
    if (s.source == bench::SpeechSource::kBuiltVoices && s.total.command_trials > 0)
      t["built_voices_accuracy"] = {{"value", s.total.accuracy}, {"target", 0.98}, {"met", s.total.accuracy >= 0.98}};
    if (s.source == bench::SpeechSource::kEspeak && s.total.oog_trials > 0) {
      t["espeak_risky_carried_out"] = {{"value", s.total.risky_carried_out}, {"target", 0},
                                       {"met", s.total.risky_carried_out == 0}};
      t["espeak_other_carried_out_rate"] = {
          {"value", static_cast<double>(s.total.carried_out) / s.total.oog_trials}, {"target", nullptr}};
    }
    if (s.total.command_trials > 0) {
      // Wall clock: what this run's load gave. Own core: the listener with a core to
      // itself (bench/speech_bench.h). Both are judged against the same target.
      t[std::string(bench::toString(s.source)) + "_median_latency_ms"] = {
          {"value", s.median_latency_ms}, {"target", 300}, {"met", s.median_latency_ms <= 300}};
      t[std::string(bench::toString(s.source)) + "_median_latency_own_core_ms"] = {
          {"value", s.median_latency_own_core_ms}, {"target", 300}, {"met", s.median_latency_own_core_ms <= 300}};
    }
  }
  bool all = true;
  for (const auto& item : t.items())
    if (item.value().contains("met")) all = all && item.value()["met"].get<bool>();
  t["all_met"] = all;
  return t;
}

void printSource(const bench::SpeechSourceReport& r) {
  auto split = [](const char* name, const bench::SpeechSplit& s) {
    std::cout << "    " << name << ": commands " << s.correct << " / " << s.command_trials << " (asked back "
              << s.asked << "), non-commands accepted " << s.false_accepts << " / " << s.oog_trials << ", carried out "
              << s.carried_out << " (moving or deleting " << s.risky_carried_out << ")\n";
  };
  std::cout << "  " << bench::toString(r.source) << "\n";
  split("all       ", r.total);
  split("tuning    ", r.tuning);
  split("held out  ", r.held_out);
  split("third list", r.third);
  if (r.total.command_trials > 0)
    std::cout << "    latency to the command or question: median " << num(r.median_latency_ms, 1) << " ms, p90 "
              << num(r.p90_latency_ms, 1) << " ms, max " << num(r.max_latency_ms, 1) << " ms (wall clock); median "
              << num(r.median_latency_own_core_ms, 1) << " ms, p90 " << num(r.p90_latency_own_core_ms, 1)
              << " ms on a core of its own\n";
}

// A line on stderr every N trials: how far a long run is, how fast, under what load.
class Progress {
 public:
  void count(const bench::SpeechTrial& t, int every) {
    ++trials_;
    if (trials_ % every != 0) return;
    double load[1] = {-1};
    getloadavg(load, 1);
    const double minutes = clock_.elapsed().wall_ms / 60000.0;
    std::cerr << "progress: " << trials_ << " trials, now " << bench::toString(t.source) << " " << t.voice << ", "
              << num(minutes, 1) << " min, " << num(trials_ / std::max(minutes, 1e-9), 1)
              << " trials/min, load average " << num(load[0], 2) << "\n";
  }

 private:
  Stopwatch clock_;
  int trials_ = 0;
};

int runBench(BenchArgs args) {
  if (args.quick) {
    args.options.voices = {"en-us"};
    args.options.rates_wpm = {175};
    args.options.oog_voices = {"en-us"};
    args.options.built_voices = {"flite:slt"};
    args.options.built_oog_voices = {"flite:slt"};
  }
  if (args.oog_only) {
    args.options.voices.clear();
    args.options.built_voices.clear();
  }
  // An empty name (`--oog-voices ""`) leaves that list empty: no such trials.
  for (auto* list : {&args.options.voices, &args.options.oog_voices, &args.options.built_voices,
                     &args.options.built_oog_voices})
    list->erase(std::remove(list->begin(), list->end(), std::string()), list->end());
  args.options.sources.clear();
  for (const std::string& name : args.sources)  // checked by the option
    for (auto s : {bench::SpeechSource::kEspeak, bench::SpeechSource::kBuiltVoices, bench::SpeechSource::kRecordings})
      if (name == bench::toString(s)) args.options.sources.push_back(s);
  auto progress = std::make_shared<Progress>();
  args.options.on_trial = [verbose = args.verbose, every = args.progress_every, progress](const bench::SpeechTrial& t) {
    if (verbose) std::cerr << (t.correct ? "ok   " : "FAIL ") << trialJson(t).dump() << "\n";
    if (every > 0) progress->count(t, every);
  };
  bench::SpeechBenchReport rep;
  Status status = bench::runSpeechBench(args.options, &rep);
  if (!status.ok()) {
    std::cerr << "pbd bench speech: " << status.message() << "\n";
    return kExitFailure;
  }
  const ojson targets = targetsJson(rep);
  if (args.json) {
    ojson j;
    j["sources"] = ojson::object();
    for (const auto& s : rep.sources) j["sources"][bench::toString(s.source)] = sourceJson(s);
    j["targets"] = targets;
    j["real_time_factor"] = rep.real_time_factor;
    j["cpu_real_time_factor"] = rep.cpu_real_time_factor;
    j["trials"] = rep.trials.size();
    j["time"] = {{"speak_wall_s", rep.speak_seconds}, {"listen_wall_s", rep.listen_seconds},
                 {"syntheses", rep.syntheses}, {"syntheses_reused", rep.syntheses_reused}};
    const auto& o = args.options;
    j["espeak"] = {{"voices", o.voices}, {"oog_voices", o.oog_voices}, {"tuning_voices", o.tuning_voices}};
    j["built_voices"] = {{"voices", o.built_voices}, {"oog_voices", o.built_oog_voices},
                         {"tuning_voices", o.built_tuning_voices}};
    j["recordings_dirs"] = o.recordings_dirs;
    j["rates_wpm"] = o.rates_wpm;
    j["built_rates_wpm"] = o.built_rates_wpm;
    j["snr_db"] = ojson::array();
    for (double snr : o.snrs_db) j["snr_db"].push_back(snr < 0 ? ojson(nullptr) : ojson(snr));
    j["thresholds"] = {{"min_utterance_llr", o.recognizer.min_utterance_llr},
                       {"min_single_word_llr", o.recognizer.min_single_word_llr},
                       {"min_answer_llr", o.recognizer.min_answer_llr},
                       {"min_word_llr", o.recognizer.min_word_llr},
                       {"min_silence_llr", o.recognizer.min_silence_llr},
                       {"min_certain_margin", o.recognizer.min_certain_margin}};
    j["hangover_s"] = o.listener.hangover_seconds;
    j["lead_s"] = o.lead_seconds;
    j["warm_utterances"] = o.warm_utterances;
    j["hear_background"] = o.listener.hear_background;
    j["jobs"] = o.jobs;
    j["failures"] = ojson::array();
    for (const auto& t : rep.trials)
      if (!t.correct) j["failures"].push_back(trialJson(t));
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "speech benchmark (voices x rates x {clean, 20 dB SNR}, fed in 10 ms chunks; asked back: "
                 "confirmed by a spoken yes for commands, cancelled for the rest)\n";
    for (const auto& s : rep.sources) printSource(s);
    std::cout << "  real-time factor " << num(rep.real_time_factor, 3) << " wall, " << num(rep.cpu_real_time_factor, 3)
              << " CPU of the listening thread\n  targets:";
    for (const auto& item : targets.items())
      if (item.value().is_object() && item.value().contains("met"))
        std::cout << " " << item.key() << (item.value()["met"].get<bool>() ? " met;" : " NOT met;");
    std::cout << "\n";
    for (const auto& t : rep.trials)
      if (!t.correct) std::cout << "  failed: " << trialJson(t).dump() << "\n";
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
  listen->add_option("--hangover", listen_args->dialog.listener.hangover_seconds, "Silence (s) that ends an utterance")
      ->capture_default_str();
  listen->add_option("--answer-timeout", listen_args->dialog.answer_timeout_seconds,
                     "Seconds after a question (\"Did you say execute action?\") within which YES or NO must begin")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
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
  cmd->add_option("--progress", args->progress_every,
                  "Print a progress line (trials, minutes, load average) to stderr every N trials; 0: none")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--jobs", args->options.jobs,
                  "Listening threads, each with its own recognizer (trials dealt out in turn; every trial starts from its "
                  "channel's saved recognizer state: the decisions are those of --jobs 1, the ratios within ~0.12; "
                  "speech/README.md, \"Two listening threads\")")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--voices", args->options.voices, "eSpeak NG voices of the command trials")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--rates", args->options.rates_wpm, "Speaking rates (words per minute) of the command trials")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--oog-voices", args->options.oog_voices, "eSpeak NG voices of the non-command sentences")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_flag("--oog-only", args->oog_only, "Only the non-command sentences (and the recordings)");
  cmd->add_option("--sources", args->sources, "Which speech: espeak, built_voices (flite, festival), recordings")
      ->delimiter(',')
      ->check(CLI::IsMember({"espeak", "built_voices", "recordings"}))
      ->capture_default_str();
  cmd->add_option("--built-voices", args->options.built_voices,
                  "Voices built from real speakers for the command trials (flite:NAME, festival:NAME)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--built-oog-voices", args->options.built_oog_voices,
                  "Voices built from real speakers for the non-command sentences")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--built-rates", args->options.built_rates_wpm,
                  "Speaking rates of the built voices' command trials (flite; festival speaks at its own)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--built-tuning-voices", args->options.built_tuning_voices,
                  "Built voices in the tuning split (the rest is held out)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--recordings", args->options.recordings_dirs,
                  "Folders of real recordings (.wav, 16 kHz .raw), held out entirely (packages pocketsphinx-testdata, "
                  "alsa-utils)")
      ->delimiter(',')
      ->capture_default_str();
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
  cmd->add_option("--warm-utterances", args->options.warm_utterances,
                  "Utterances each voice and noise condition is heard before its trials (its first trials, one "
                  "after the other); every trial starts from the recognizer state they leave")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--lead", args->options.lead_seconds,
                  "Seconds of the room's noise before the speech of every trial (what the listener hears first)")
      ->check(CLI::Range(0.0, 30.0))
      ->capture_default_str();
  cmd->add_flag("--no-background{false}", args->options.listener.hear_background,
                "The recognizer's front end does not hear the audio between utterances (its noise estimate then "
                "learns only from the pre-roll of each utterance)");
  cmd->callback([args] {
    const int rc = runBench(*args);
    if (rc != kExitOk) throw CLI::RuntimeError(rc);
  });
#else
  (void)bench;
#endif
}

}  // namespace pbd::cli
