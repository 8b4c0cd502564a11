#include "speech_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "pbd/core/statistics.h"
#include "pbd/core/stopwatch.h"
#include "pbd/core/confirmation.h"
#include "pbd/speech/audio.h"
#include "speech_voices.h"

namespace pbd::bench {
namespace {

using speech::AudioBuffer;

constexpr std::size_t kChunk = speech::kRecognizerSampleRate / 100;  // 10 ms, as a sound card period
constexpr double kTailSeconds = 0.8;
constexpr double kNoiseFloorDbfs = -66.0;  // ~16 LSB RMS: a quiet microphone's floor

double threadCpuSeconds() { return 1e-3 * threadCpuMs(); }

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

bool contains(const std::vector<std::string>& list, const std::string& s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

// What a trial feeds the listener: silence, the speech, silence, with noise.
struct Stream {
  AudioBuffer audio;
  double speech_end = 0;  // s: the end of the speech in it
};

Stream makeStream(const AudioBuffer& spoken, double lead_seconds, double snr, std::uint32_t seed) {
  Stream s;
  const std::size_t lead = static_cast<std::size_t>(lead_seconds * speech::kRecognizerSampleRate);
  s.audio.samples.assign(lead, 0);
  s.audio.samples.insert(s.audio.samples.end(), spoken.samples.begin(), spoken.samples.end());
  s.audio.samples.resize(s.audio.samples.size() + static_cast<std::size_t>(kTailSeconds * speech::kRecognizerSampleRate), 0);
  s.speech_end = (lead + speech::speechEndSample(spoken)) / static_cast<double>(speech::kRecognizerSampleRate);
  if (snr >= 0) speech::addNoiseAtSnr(&s.audio, snr, seed);
  speech::addNoiseFloor(&s.audio, kNoiseFloorDbfs, seed + 1);
  return s;
}

// The listening thread's time, over every stream fed.
struct Meter {
  double audio_seconds = 0, busy_seconds = 0, cpu_seconds = 0;
};

// One stream through a listener on the simulated real-time clock (see the header):
// every utterance, and for each the simulated time its decision was done.
struct Heard {
  std::vector<speech::Utterance> utterances;
  std::vector<double> done_at;           // per utterance, s
  std::vector<double> done_at_own_core;  // the same on the own-core clock (see the header), s
  std::vector<double> arrived;           // per utterance: when the chunk it was decided in arrived, s
};

// The simulated real-time clock of one stream: a chunk's processing starts when it has
// arrived and the previous chunk is done, and lasts `took` seconds.
struct ChunkClock {
  double now = 0;
  std::vector<double> done_at;  // per chunk fed, and one for finish()
  void advance(double arrives, double took) {
    now = std::max(now, arrives) + took;
    done_at.push_back(now);
  }
};

Heard listen(speech::Recognizer& recognizer, const speech::ListenerOptions& options, const AudioBuffer& stream,
             Meter* meter) {
  Heard heard;
  std::vector<std::size_t> decided_in_chunk;
  std::size_t chunk = 0;
  speech::SpeechListener listener(recognizer, options, [&](const speech::Utterance& u) {
    heard.utterances.push_back(u);
    decided_in_chunk.push_back(chunk);
  });
  ChunkClock wall, own_core;
  const double cpu0 = threadCpuSeconds();
  // Runs one piece of the listener's work at `arrives` and advances both clocks: the
  // wall clock by the wall time it took, the own-core clock by the listening thread's
  // CPU time (what it takes when no other process wants the core).
  auto timed = [&](double arrives, const std::function<void()>& work) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = threadCpuSeconds();
    work();
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    meter->busy_seconds += took;
    wall.advance(arrives, took);
    own_core.advance(arrives, threadCpuSeconds() - c0);
  };
  for (std::size_t i = 0; i < stream.samples.size(); i += kChunk, ++chunk) {
    const std::size_t n = std::min(kChunk, stream.samples.size() - i);
    const double arrives = static_cast<double>(i + n) / speech::kRecognizerSampleRate;
    timed(arrives, [&] { listener.feed(stream.samples.data() + i, n); });
  }
  timed(stream.durationSeconds(), [&] { listener.finish(); });
  meter->audio_seconds += stream.durationSeconds();
  meter->cpu_seconds += threadCpuSeconds() - cpu0;
  for (std::size_t c : decided_in_chunk) {
    c = std::min(c, wall.done_at.size() - 1);
    heard.done_at.push_back(wall.done_at[c]);
    heard.done_at_own_core.push_back(own_core.done_at[c]);
    heard.arrived.push_back(std::min(static_cast<double>((c + 1) * kChunk), static_cast<double>(stream.samples.size())) /
                            speech::kRecognizerSampleRate);
  }
  return heard;
}

// Whether "yes" in the trial's voice, rate and noise is heard as YES with the answer
// grammar (and nothing else is accepted).
Status hearYes(speech::Recognizer& recognizer, const SpeechBenchOptions& options, const SpeechTrial& trial,
               const AudioBuffer& yes_audio, Meter* meter, bool* confirmed) {
  const Stream stream = makeStream(yes_audio, options.lead_seconds, trial.snr_db, seedOf("yes " + trial.text, trial.voice, trial.rate_wpm, trial.snr_db));
  recognizer.expectAnswer(true);
  const Heard heard = listen(recognizer, options.listener, stream.audio, meter);
  recognizer.expectAnswer(false);
  int yes = 0, other = 0;
  for (const auto& u : heard.utterances) {
    const auto& r = u.recognition;
    if (r.outcome == speech::Recognition::Outcome::kAnswer && r.answer == Answer::kYes)
      ++yes;
    else if (r.outcome == speech::Recognition::Outcome::kAnswer || r.accepted())
      ++other;
  }
  *confirmed = yes == 1 && other == 0;
  return Status::Ok();
}

// Fills the trial's decisions from what was heard: the accepted commands, which the
// dialog asks back, the first one's latency, and (commands) the confirmation round.
Status decide(speech::Recognizer& recognizer, const SpeechBenchOptions& options, const Heard& heard,
              double speech_end, const AudioBuffer* yes_audio, SpeechTrial* trial, Meter* meter) {
  trial->utterances = heard.utterances;
  bool first = true;
  for (std::size_t k = 0; k < heard.utterances.size(); ++k) {
    const auto& r = heard.utterances[k].recognition;
    if (!r.accepted()) continue;
    ++trial->accepted_count;
    Confirmation dialog;
    const bool asked = dialog.spoken(*r.command, r.uncertain).kind == Confirmation::Decision::Kind::kAsk;
    const bool is_first = first;
    first = false;
    if (is_first) {
      trial->accepted = r.command;
      trial->asked = asked;
      trial->latency_ms = 1000.0 * (heard.done_at[k] - speech_end);
      trial->latency_own_core_ms = 1000.0 * (heard.done_at_own_core[k] - speech_end);
      trial->decide_ms = 1000.0 * (heard.done_at[k] - heard.arrived[k]);
      if (asked && trial->expected) {
        if (!yes_audio) return Status::Error("speech bench: no \"yes\" was synthesized for " + trial->voice);
        if (Status s = hearYes(recognizer, options, *trial, *yes_audio, meter, &trial->confirmed); !s.ok()) return s;
      }
    }
    // Asked back and not confirmed: cancelled (a non-command's speaker stays silent).
    if (!asked || (is_first && trial->expected && trial->confirmed)) ++trial->carried_out;
  }
  if (trial->expected)
    trial->correct = trial->accepted_count == 1 && trial->accepted == trial->expected && (!trial->asked || trial->confirmed);
  else
    trial->correct = trial->accepted_count == 0;
  return Status::Ok();
}

}  // namespace

const char* toString(SpeechSource source) {
  switch (source) {
    case SpeechSource::kEspeak: return "espeak";
    case SpeechSource::kBuiltVoices: return "built_voices";
    case SpeechSource::kRecordings: return "recordings";
  }
  return "unknown";
}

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

std::vector<std::string> randomSentences(std::uint32_t seed, int count) {
  // Everyday words, a few of them command words ("right", "open", "last", ...) as in
  // real talk near the robot. Sentences of 3 to 6 of them drawn at random are not
  // grammatical, which is the point: speech with no relation to the commands at all.
  static const std::vector<std::string> kWords = {
      "the",     "a",      "of",      "and",    "to",     "in",     "is",     "you",    "that",   "it",
      "he",      "was",    "for",     "on",     "are",    "with",   "they",   "be",     "at",     "one",
      "have",    "this",   "from",    "by",     "hot",    "word",   "but",    "what",   "some",   "we",
      "can",     "out",    "other",   "were",   "all",    "there",  "when",   "up",     "use",    "your",
      "how",     "said",   "an",      "each",   "she",    "which",  "do",     "their",  "time",   "if",
      "will",    "way",    "about",   "many",   "then",   "them",   "write",  "would",  "like",   "so",
      "these",   "her",    "long",    "make",   "thing",  "see",    "him",    "two",    "has",    "look",
      "more",    "day",    "could",   "go",     "come",   "did",    "number", "sound",  "no",     "most",
      "people",  "my",     "over",    "know",   "water",  "than",   "call",   "first",  "who",    "may",
      "down",    "side",   "been",    "now",    "find",   "any",    "new",    "work",   "part",   "take",
      "get",     "place",  "made",    "live",   "where",  "after",  "back",   "little", "only",   "round",
      "man",     "year",   "came",    "show",   "every",  "good",   "me",     "give",   "our",    "under",
      "name",    "very",   "through", "just",   "form",   "much",   "great",  "think",  "say",    "help",
      "low",     "line",   "before",  "turn",   "cause",  "same",   "mean",   "differ", "move",   "right",
      "boy",     "old",    "too",     "does",   "tell",   "sentence", "set",  "three",  "want",   "air",
      "well",    "also",   "play",    "small",  "end",    "put",    "home",   "read",   "hand",   "port",
      "large",   "spell",  "add",     "even",   "land",   "here",   "must",   "big",    "high",   "such",
      "follow",  "act",    "why",     "ask",    "men",    "change", "went",   "light",  "kind",   "off",
      "need",    "house",  "picture", "try",    "us",     "again",  "animal", "point",  "mother", "world",
      "near",    "build",  "self",    "earth",  "father", "head",   "stand",  "own",    "page",   "should",
      "country", "found",  "answer",  "school", "grow",   "study",  "still",  "learn",  "plant",  "cover",
      "food",    "sun",    "four",    "thought", "let",   "keep",   "eye",    "never",  "last",   "door",
      "between", "city",   "tree",    "cross",  "since",  "hard",   "start",  "might",  "story",  "saw",
      "far",     "sea",    "draw",    "left",   "late",   "run",    "while",  "press",  "close",  "night",
      "real",    "life",   "few",     "stop",   "open",   "seem",   "together", "next", "white",  "children",
  };
  // A small linear congruential generator (Numerical Recipes' constants) rather than a
  // <random> distribution, whose output the standard leaves to the implementation: the
  // lists must be the same on every build.
  std::uint32_t state = seed;
  auto next = [&state](std::uint32_t n) {
    state = state * 1664525u + 1013904223u;
    return (state >> 8) % n;
  };
  std::vector<std::string> sentences;
  while (static_cast<int>(sentences.size()) < count) {
    const std::uint32_t length = 3 + next(4);
    std::string sentence;
    for (std::uint32_t i = 0; i < length; ++i) sentence += (i ? " " : "") + kWords[next(kWords.size())];
    if (!parseCommand(sentence) && !contains(sentences, sentence)) sentences.push_back(sentence);
  }
  return sentences;
}

const std::vector<std::string>& randomTuningSentences() {
  static const std::vector<std::string> kSentences = randomSentences(1, 30);
  return kSentences;
}

const std::vector<std::string>& randomHeldOutSentences() {
  static const std::vector<std::string> kSentences = randomSentences(2, 30);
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
    if (trial.asked) ++asked;
  } else {
    ++oog_trials;
    if (trial.accepted_count > 0) ++false_accepts;
    if (trial.carried_out > 0) ++carried_out;
    if (trial.carried_out > 0 && trial.accepted && asksBack(*trial.accepted)) ++risky_carried_out;
  }
}

void SpeechSplit::finish() {
  accuracy = command_trials ? static_cast<double>(correct) / command_trials : 0;
}

namespace {

// One trial to run: what is said (or the recording), by whom, in which condition, and
// its split; the rest of the SpeechTrial is filled when it has run.
struct TrialPlan {
  SpeechTrial trial;
  const AudioBuffer* recording = nullptr;  // a real recording; else `trial.voice` speaks `trial.text`
  // Filled by speakPlans(): what `trial.voice` said, and its "yes" (command trials).
  std::shared_ptr<const AudioBuffer> spoken, yes;
  // The trial's channel (source, voice, rate, noise), and the first planned trials of it,
  // whose audio sets the recognizer state every trial of the channel starts from
  // (channelStates()).
  std::string channel;
  std::vector<std::size_t> channel_warmup;
};

// Sets each plan's channel and the first `warm_utterances` plans of it, in the plans'
// order.
void assignChannels(std::vector<TrialPlan>* plans, int warm_utterances) {
  std::map<std::string, std::vector<std::size_t>> first;
  for (std::size_t i = 0; i < plans->size(); ++i) {
    TrialPlan& p = (*plans)[i];
    p.channel = std::string(toString(p.trial.source)) + '|' + p.trial.voice + '|' + std::to_string(p.trial.rate_wpm) +
                '|' + std::to_string(p.trial.snr_db);
    std::vector<std::size_t>& warmup = first[p.channel];
    if (static_cast<int>(warmup.size()) < warm_utterances) warmup.push_back(i);
  }
  for (TrialPlan& p : *plans) p.channel_warmup = first[p.channel];
}

// Synthesizes the speech of every planned trial before any trial is heard (eSpeak NG's
// in the plans' order on the calling thread, the external voices' on `jobs` threads:
// synthesizeAll()). One synthesis per (voice, rate, text): the clean and
// the noisy trials of a sentence share it (the noise goes on a copy, makeStream()), and a
// voice's "yes" at a rate is synthesized once, just before its first command. Why before
// and in this order: eSpeak NG carries state from one sentence to the next (the same
// phrase right after another comes out with other samples, even another length: 22066
// against 22502 samples for "release left arm", 2026-12-25), so a sentence's audio
// depends on what was synthesized before it; synthesized by the listening threads as they
// took their turns, it depended on the threads' timing, and two threads heard other audio
// than one (speech/README.md, "Two listening threads"). flite and festival run as
// programs (festival loads its voice at every call, ~0.5 s of CPU): the sharing also
// halves the run's synthesis. Returns the wall seconds it took and the counts.
struct SpeakCount {
  double seconds = 0;
  int syntheses = 0, reused = 0;
};

// One synthesis the plans need: who says what at which rate, and its audio.
struct Sentence {
  std::string voice, text;
  int rate = 0;
  std::shared_ptr<AudioBuffer> audio = std::make_shared<AudioBuffer>();
  Status status = Status::Ok();
};

// Synthesizes `sentences`: eSpeak NG's one after the other on this thread (each in a
// child process forked from here, speech_voices.cpp), flite's and festival's, separate
// programs with nothing shared, on `jobs` threads at once (festival was 1147 s of the
// 40 min of the first complete run, one sentence after the other). Each sentence's audio
// depends only on its voice, rate and text, not on which thread or when.
Status synthesizeAll(std::vector<Sentence>* sentences, int jobs) {
  std::vector<Sentence*> external;
  for (Sentence& s : *sentences) {
    if (BenchVoice::parse(s.voice).engine != BenchVoice::Engine::kEspeak) {
      external.push_back(&s);
      continue;
    }
    s.status = speakWith(BenchVoice::parse(s.voice), s.text, s.rate, s.audio.get());
    if (!s.status.ok()) return s.status;
  }
  const std::size_t threads_n = std::max<std::size_t>(1, std::min<std::size_t>(jobs, external.size()));
  auto work = [&](std::size_t w) {
    for (std::size_t i = w; i < external.size(); i += threads_n) {
      Sentence& s = *external[i];
      s.status = speakWith(BenchVoice::parse(s.voice), s.text, s.rate, s.audio.get());
      if (!s.status.ok()) return;
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t w = 1; w < threads_n; ++w) threads.emplace_back(work, w);
  work(0);
  for (std::thread& t : threads) t.join();
  for (const Sentence* s : external)
    if (!s->status.ok()) return s->status;
  return Status::Ok();
}

Status speakPlans(std::vector<TrialPlan>* plans, int jobs, SpeakCount* count) {
  const auto t0 = std::chrono::steady_clock::now();
  // What every plan needs, once per (voice, rate, text), in the plans' order.
  std::vector<Sentence> sentences;
  std::map<std::string, std::size_t> index;
  std::vector<std::pair<std::size_t, std::size_t>> uses;  // (plan, sentence) for the spoken text
  std::vector<std::pair<std::size_t, std::size_t>> yes_uses;
  auto need = [&](const std::string& voice, const std::string& text, int rate) {
    const std::string key = voice + '\n' + std::to_string(rate) + '\n' + text;
    auto [it, added] = index.emplace(key, sentences.size());
    if (added) {
      sentences.emplace_back();
      sentences.back().voice = voice;
      sentences.back().text = text;
      sentences.back().rate = rate;
    } else {
      ++count->reused;
    }
    return it->second;
  };
  for (std::size_t p = 0; p < plans->size(); ++p) {
    const TrialPlan& plan = (*plans)[p];
    if (plan.recording) continue;
    const SpeechTrial& t = plan.trial;
    if (t.expected) yes_uses.emplace_back(p, need(t.voice, "yes", t.rate_wpm));
    uses.emplace_back(p, need(t.voice, t.text, t.rate_wpm));
  }
  if (Status s = synthesizeAll(&sentences, jobs); !s.ok()) return s;
  count->syntheses += static_cast<int>(sentences.size());
  for (auto [p, k] : uses) (*plans)[p].spoken = sentences[k].audio;
  for (auto [p, k] : yes_uses) (*plans)[p].yes = sentences[k].audio;
  count->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return Status::Ok();
}

// A listening thread of the run: its own recognizer and time meter.
struct Worker {
  std::unique_ptr<speech::Recognizer> recognizer;
  Meter meter;
};

// The recognizer state each channel's trials start from (channelStates()).
using ChannelStates = std::map<std::string, std::shared_ptr<const speech::Recognizer::Channel>>;

// The trials of one source, in the order of the header.
class SourcePlan {
 public:
  SourcePlan(const SpeechBenchOptions& options, SpeechSource source) : options_(options), source_(source) {}

  Status make(std::vector<TrialPlan>* plans) {
    plans_ = plans;
    if (source_ == SpeechSource::kRecordings) return planRecordings();
    const bool espeak = source_ == SpeechSource::kEspeak;
    const auto& voices = espeak ? options_.voices : options_.built_voices;
    const auto& oog_voices = espeak ? options_.oog_voices : options_.built_oog_voices;
    for (const std::string& voice : voices) {
      if (options_.tuning_only && !isTuningVoice(voice)) continue;
      for (int rate : ratesOf(voice, espeak ? options_.rates_wpm : options_.built_rates_wpm))
        for (double snr : options_.snrs_db)
          for (const CommandInfo& info : allCommands()) {
            // Say the phrase as written in the command list, in lower case.
            std::string text(info.phrase);
            std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
            planSpoken(text, info.command, voice, rate, snr);
          }
    }
    for (const std::string& voice : oog_voices) {
      if (options_.tuning_only && !isTuningVoice(voice)) continue;
      for (int rate : ratesOf(voice, options_.oog_rates_wpm))
        for (double snr : options_.snrs_db)
          for (const auto* list : {&outOfGrammarSentences(), &randomTuningSentences(), &heldOutSentences(),
                                   &randomHeldOutSentences(), &thirdSentences()}) {
            if (options_.tuning_only && list != &outOfGrammarSentences() && list != &randomTuningSentences()) continue;
            for (const std::string& sentence : *list) planSpoken(sentence, std::nullopt, voice, rate, snr);
          }
    }
    return Status::Ok();
  }

  // The recordings the plans point to (kept alive with this object).
  std::vector<Recording> recordings;

 private:
  bool isTuningVoice(const std::string& voice) const {
    return contains(source_ == SpeechSource::kEspeak ? options_.tuning_voices : options_.built_tuning_voices, voice);
  }
  // festival speaks at its own rate: one "rate" (the nominal 175 wpm) for its voices.
  static std::vector<int> ratesOf(const std::string& voice, const std::vector<int>& rates) {
    if (BenchVoice::parse(voice).followsRate() || rates.empty()) return rates;
    return {175};
  }

  void planSpoken(const std::string& text, std::optional<Command> expected, const std::string& voice, int rate,
                  double snr) {
    TrialPlan plan;
    SpeechTrial& trial = plan.trial;
    trial.source = source_;
    trial.text = text;
    trial.expected = expected;
    trial.voice = voice;
    trial.rate_wpm = rate;
    trial.snr_db = snr;
    trial.third_list = !expected && contains(thirdSentences(), text);
    const bool held_out_sentence =
        !expected && (contains(heldOutSentences(), text) || contains(randomHeldOutSentences(), text));
    trial.held_out = !isTuningVoice(voice) || trial.third_list || held_out_sentence;
    plans_->push_back(std::move(plan));
  }

  Status planRecordings() {
    if (options_.tuning_only) return Status::Ok();  // held out entirely
    for (const std::string& dir : options_.recordings_dirs) {
      std::vector<Recording> in_dir;
      if (Status s = readRecordings(dir, &in_dir); !s.ok()) return s;
      recordings.insert(recordings.end(), in_dir.begin(), in_dir.end());
    }
    for (const Recording& rec : recordings)
      for (double snr : options_.snrs_db) {
        TrialPlan plan;
        plan.trial.source = source_;
        plan.trial.text = rec.name;
        plan.trial.snr_db = snr;
        plan.trial.held_out = true;
        plan.recording = &rec.audio;
        plans_->push_back(std::move(plan));
      }
    return Status::Ok();
  }

  const SpeechBenchOptions& options_;
  SpeechSource source_;
  std::vector<TrialPlan>* plans_ = nullptr;
};

// The stream a planned trial feeds the listener.
Status trialStream(const SpeechBenchOptions& options, const TrialPlan& plan, Stream* out) {
  const SpeechTrial& t = plan.trial;
  const AudioBuffer* audio = plan.recording ? plan.recording : plan.spoken.get();
  if (!audio) return Status::Error("speech bench: nothing was synthesized for \"" + t.text + "\"");
  *out = makeStream(*audio, options.lead_seconds, t.snr_db, seedOf(t.text, t.voice, t.rate_wpm, t.snr_db));
  return Status::Ok();
}

// The recognizer state the trials of a channel start from: a reset recognizer after
// hearing the channel's first planned trials (TrialPlan::channel_warmup), one after the
// other, as a listener that a person has already spoken to a few times. Pocketsphinx's
// live cepstral mean starts from the model's -cmninit with the weight of 500 frames
// (sphinxbase cmn_prior.c, CMN_WIN) and each utterance adds its ~150-250 frames: after
// one utterance the mean is still ~70% the model's, so at 20 dB SNR, whose mean lies far
// from it, the first trials of a channel heard with it fared worse than after a few
// (speech/README.md, "Warming a channel"). The state is the front end's alone (the
// cepstral means), the same whichever recognizer computed it, so the channels are dealt
// out to the workers; every trial of the channel then starts from it (runTrial()),
// whichever thread runs it.
Status channelStates(const SpeechBenchOptions& options, const std::vector<TrialPlan>& plans,
                     std::vector<std::unique_ptr<Worker>>& workers, ChannelStates* out) {
  std::vector<const TrialPlan*> firsts;  // one plan per channel, in the order of first use
  for (const TrialPlan& p : plans)
    if (p.channel_warmup.empty() || &plans[p.channel_warmup.front()] == &p) firsts.push_back(&p);
  std::vector<ChannelStates> found(workers.size());
  std::vector<Status> status(workers.size(), Status::Ok());
  auto work = [&](std::size_t w) {
    for (std::size_t c = w; c < firsts.size(); c += workers.size()) {
      speech::Recognizer& recognizer = *workers[w]->recognizer;
      recognizer.reset();
      Meter unmetered;
      for (std::size_t i : firsts[c]->channel_warmup) {
        Stream stream;
        if (status[w] = trialStream(options, plans[i], &stream); !status[w].ok()) return;
        listen(recognizer, options.listener, stream.audio, &unmetered);
      }
      found[w][firsts[c]->channel] = recognizer.channel();
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t w = 1; w < workers.size(); ++w) threads.emplace_back(work, w);
  work(0);
  for (std::thread& t : threads) t.join();
  for (std::size_t w = 0; w < workers.size(); ++w) {
    if (!status[w].ok()) return status[w];
    out->insert(found[w].begin(), found[w].end());
  }
  return Status::Ok();
}

// Hears one planned trial, from its channel's state.
Status runTrial(const SpeechBenchOptions& options, const ChannelStates& channels, const TrialPlan& plan,
                Worker* worker, SpeechTrial* out) {
  SpeechTrial trial = plan.trial;
  Stream stream;
  if (Status s = trialStream(options, plan, &stream); !s.ok()) return s;
  const auto channel = channels.find(plan.channel);
  if (channel == channels.end())
    return Status::Error("speech bench: no recognizer state for the channel '" + plan.channel + "'");
  worker->recognizer->setChannel(*channel->second);
  const Heard heard = listen(*worker->recognizer, options.listener, stream.audio, &worker->meter);
  if (Status s = decide(*worker->recognizer, options, heard, stream.speech_end, plan.yes.get(), &trial,
                        &worker->meter);
      !s.ok())
    return s;
  *out = std::move(trial);
  return Status::Ok();
}

// Runs `plans` on the workers: plan i on worker i mod workers.size(), each worker's in
// order; `on_trial` (serialized) after each. The trials come out in the plans' order.
Status runPlans(const SpeechBenchOptions& options, const std::vector<TrialPlan>& plans,
                std::vector<std::unique_ptr<Worker>>& workers, std::vector<SpeechTrial>* trials) {
  ChannelStates channels;
  if (Status s = channelStates(options, plans, workers, &channels); !s.ok()) return s;
  std::vector<SpeechTrial> done(plans.size());
  std::vector<Status> status(workers.size(), Status::Ok());
  std::mutex report_mutex;
  auto work = [&](std::size_t w) {
    for (std::size_t i = w; i < plans.size(); i += workers.size()) {
      status[w] = runTrial(options, channels, plans[i], workers[w].get(), &done[i]);
      if (!status[w].ok()) return;
      std::lock_guard<std::mutex> lock(report_mutex);
      if (options.on_trial) options.on_trial(done[i]);
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t w = 1; w < workers.size(); ++w) threads.emplace_back(work, w);
  work(0);
  for (std::thread& t : threads) t.join();
  for (const Status& s : status)
    if (!s.ok()) return s;
  trials->insert(trials->end(), std::make_move_iterator(done.begin()), std::make_move_iterator(done.end()));
  return Status::Ok();
}

SpeechSourceReport summarize(SpeechSource source, const std::vector<SpeechTrial>& trials) {
  SpeechSourceReport rep;
  rep.source = source;
  std::vector<double> latencies, own_core_latencies, decides;
  for (const SpeechTrial& t : trials) {
    if (t.source != source) continue;
    rep.total.add(t);
    (t.third_list ? rep.third : t.held_out ? rep.held_out : rep.tuning).add(t);
    if (t.expected && t.accepted) {
      latencies.push_back(t.latency_ms);
      own_core_latencies.push_back(t.latency_own_core_ms);
      decides.push_back(t.decide_ms);
    }
  }
  for (SpeechSplit* split : {&rep.total, &rep.tuning, &rep.held_out, &rep.third}) split->finish();
  rep.median_latency_ms = percentile(latencies, 0.5);
  rep.p90_latency_ms = percentile(latencies, 0.9);
  rep.max_latency_ms = latencies.empty() ? 0 : *std::max_element(latencies.begin(), latencies.end());
  rep.median_decide_ms = percentile(decides, 0.5);
  rep.median_latency_own_core_ms = percentile(own_core_latencies, 0.5);
  rep.p90_latency_own_core_ms = percentile(own_core_latencies, 0.9);
  return rep;
}

}  // namespace

Status runSpeechBench(const SpeechBenchOptions& options, SpeechBenchReport* report) {
  if (options.jobs < 1) return Status::Error("speech bench: jobs must be >= 1 (got " + std::to_string(options.jobs) + ")");
  if (options.warm_utterances < 1)
    return Status::Error("speech bench: warm_utterances must be >= 1 (got " + std::to_string(options.warm_utterances) +
                         ")");
  if (!(options.lead_seconds >= 0))
    return Status::Error("speech bench: lead_seconds must be >= 0 (got " + std::to_string(options.lead_seconds) + ")");
  std::vector<std::unique_ptr<Worker>> workers;
  for (int w = 0; w < options.jobs; ++w) {
    workers.push_back(std::make_unique<Worker>());
    if (Status s = speech::Recognizer::create(options.recognizer, &workers.back()->recognizer); !s.ok()) return s;
  }
  *report = SpeechBenchReport{};
  SpeakCount spoken;
  for (SpeechSource source : options.sources) {
    SourcePlan source_plan(options, source);
    std::vector<TrialPlan> plans;
    if (Status s = source_plan.make(&plans); !s.ok()) return s;
    if (Status s = speakPlans(&plans, options.jobs, &spoken); !s.ok()) return s;
    assignChannels(&plans, options.warm_utterances);
    if (Status s = runPlans(options, plans, workers, &report->trials); !s.ok()) return s;
    report->sources.push_back(summarize(source, report->trials));
  }
  Meter meter;
  for (const auto& w : workers) {
    meter.audio_seconds += w->meter.audio_seconds;
    meter.busy_seconds += w->meter.busy_seconds;
    meter.cpu_seconds += w->meter.cpu_seconds;
  }
  report->speak_seconds = spoken.seconds;
  report->listen_seconds = meter.busy_seconds;
  report->syntheses = spoken.syntheses;
  report->syntheses_reused = spoken.reused;
  report->real_time_factor = meter.audio_seconds > 0 ? meter.busy_seconds / meter.audio_seconds : 0;
  report->cpu_real_time_factor = meter.audio_seconds > 0 ? meter.cpu_seconds / meter.audio_seconds : 0;
  return Status::Ok();
}

}  // namespace pbd::bench
