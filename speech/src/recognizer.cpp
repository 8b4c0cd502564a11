#include "pbd/speech/recognizer.h"

#include <pocketsphinx.h>
#include <sphinxbase/err.h>
#include <sphinxbase/ngram_model.h>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <unistd.h>

#include "pbd/speech/grammar.h"

namespace pbd::speech {
namespace {

constexpr const char* kModelPackage = "pocketsphinx-en-us";
// The N-best margin when the lattice holds no other command, and how many N-best
// entries (the same command with other silences) are looked through for one.
constexpr double kNoRunnerUp = 10.0;
constexpr int kMaxNbest = 50;

// A time-aligned segment of a decoder's best path.
struct Segment {
  std::string label;
  int start = 0, end = 0;  // frames, inclusive
  double ascr = 0;         // natural log
  std::vector<std::string> phones;  // its pronunciation (words only; filled where needed)
};

bool isFiller(const std::string& w) {
  return w.empty() || w[0] == '<' || w[0] == '[' || w[0] == '+';
}

std::string stripAlternate(const std::string& w) {
  const auto paren = w.find('(');
  return paren == std::string::npos ? w : w.substr(0, paren);
}

std::vector<Segment> bestPath(ps_decoder_t* ps) {
  std::vector<Segment> segs;
  logmath_t* lmath = ps_get_logmath(ps);
  for (ps_seg_t* it = ps_seg_iter(ps); it; it = ps_seg_next(it)) {
    Segment s;
    const char* w = ps_seg_word(it);
    s.label = w ? w : "";
    ps_seg_frames(it, &s.start, &s.end);
    int32 ascr = 0, lscr = 0, lback = 0;
    ps_seg_prob(it, &ascr, &lscr, &lback);
    // Pocketsphinx keeps senone scores right-shifted by SENSCR_SHIFT = 10 bits (its
    // internal hmm.h); scaling back by 2^10 puts the ratios in roughly natural-log
    // units. Only relative values matter: the thresholds were calibrated in these units.
    s.ascr = logmath_log_to_ln(lmath, ascr) * 1024.0;
    segs.push_back(s);
  }
  return segs;
}

// The reference path's acoustic score over frames [start, end], pro-rating segments
// that straddle the boundaries by their overlap.
double scoreOver(const std::vector<Segment>& path, int start, int end) {
  double sum = 0;
  for (const Segment& s : path) {
    const int lo = std::max(start, s.start), hi = std::min(end, s.end);
    if (hi < lo) continue;
    sum += s.ascr * (hi - lo + 1) / static_cast<double>(s.end - s.start + 1);
  }
  return sum;
}

std::string missingFileMessage(const std::string& what, const std::string& path, const char* option) {
  std::string m = "speech recognizer: " + what + " '" + path + "' not found";
  if (path.rfind(kDefaultModelDir, 0) == 0)
    m += std::string("; it is installed by the Debian package ") + kModelPackage + " (apt-get install " + kModelPackage +
         ")";
  else
    m += std::string(" (RecognizerOptions::") + option + "; the default model is in package " + kModelPackage + ")";
  return m;
}

// Pocketsphinx needs a dictionary file; loading all of cmudict (134k words) costs
// ~0.5 s per decoder, so only the grammar's words (with their alternate
// pronunciations, "record(2)") are copied into a temporary one; filler words are
// copied under their grammar spelling (kFillerPrefix + the word).
Status writeGrammarDictionary(const std::string& dictionary, const std::set<std::string>& fillers,
                              const std::string& out_path) {
  std::ifstream in(dictionary);
  if (!in) return Status::Error("speech recognizer: cannot read dictionary '" + dictionary + "'");
  const std::set<std::string> words = commandWords();
  std::set<std::string> found;
  std::ofstream out(out_path);
  std::string line;
  while (std::getline(in, line)) {
    const auto space = line.find_first_of(" \t");
    if (space == std::string::npos) continue;
    const std::string word = stripAlternate(line.substr(0, space));
    if (words.count(word)) {
      out << line << "\n";
      found.insert(word);
    }
    if (fillers.count(word)) out << kFillerPrefix << line << "\n";
  }
  for (const std::string& w : words)
    if (!found.count(w))
      return Status::Error("speech recognizer: the command word '" + w + "' is not in the dictionary '" + dictionary +
                           "'");
  out.close();
  if (!out) return Status::Error("speech recognizer: cannot write a temporary dictionary '" + out_path + "'");
  return Status::Ok();
}

// The words of a dictionary (without alternates).
std::set<std::string> dictionaryWords(const std::string& dictionary) {
  std::set<std::string> words;
  std::ifstream in(dictionary);
  std::string line;
  while (std::getline(in, line)) {
    const auto space = line.find_first_of(" \t");
    if (space != std::string::npos) words.insert(stripAlternate(line.substr(0, space)));
  }
  return words;
}

// The `count` most probable words of an n-gram model by unigram probability (ties by
// spelling), plain lower-case words of `in_dictionary` only (no sentence markers, no
// "don't": JSGF tokens). Debian's sphinxbase 0.8 exports no n-gram iterator, so every
// word id is scored as a unigram (ngram_probv: without language weight or penalty).
Status topUnigrams(const std::string& lm_path, int count, const std::set<std::string>& in_dictionary,
                   std::vector<std::string>* out) {
  ngram_model_t* lm = ngram_model_read(nullptr, lm_path.c_str(), NGRAM_AUTO, logmath_init(1.0001, 0, 0));
  if (!lm)
    return Status::Error("speech recognizer: cannot read the word language model '" + lm_path +
                         "' (damaged file? reinstall package " + kModelPackage + ")");
  std::vector<std::pair<int32, std::string>> scored;
  const int32 n = static_cast<int32>(ngram_model_get_counts(lm)[0]);
  for (int32 wid = 0; wid < n; ++wid) {
    const char* w = ngram_word(lm, wid);
    if (!w) continue;
    const std::string word = w;
    if (word.empty() || !std::all_of(word.begin(), word.end(), [](char c) { return c >= 'a' && c <= 'z'; }) ||
        !in_dictionary.count(word))
      continue;
    scored.emplace_back(-ngram_probv(lm, w, nullptr), word);
  }
  ngram_model_free(lm);
  std::sort(scored.begin(), scored.end());
  out->clear();
  for (std::size_t i = 0; i < scored.size() && static_cast<int>(i) < count; ++i) out->push_back(scored[i].second);
  return Status::Ok();
}

// The word decoder: general trigram, whole dictionary. Its first pass (fwdtree) alone:
// the second passes (fwdflat, bestpath) would re-search the whole utterance after its
// end, which is latency; the check needs the words, and fwdtree's are good enough on
// the probe (speech/README.md). Only its hypothesis is used, not its score, so it
// does not need -compallsen (computing all senones would double its cost).
ps_decoder_t* makeWordDecoder(const RecognizerOptions& o) {
  std::vector<std::string> args = {"-hmm",     o.acoustic_model, "-dict",    o.dictionary, "-lm",      o.word_lm,
                                   "-remove_silence", "no",      "-dither",  "yes",        "-seed",    "7",
                                   "-logfn",   "/dev/null",      "-fwdflat", "no",         "-bestpath", "no"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  cmd_ln_t* config = cmd_ln_parse_r(nullptr, ps_args(), static_cast<int32>(argv.size()), argv.data(), TRUE);
  if (!config) return nullptr;
  ps_decoder_t* ps = ps_init(config);
  cmd_ln_free_r(config);
  return ps;
}

std::vector<std::string> lookupPhones(ps_decoder_t* ps, const std::string& word) {
  std::vector<std::string> phones;
  char* p = ps_lookup_word(ps, word.c_str());
  if (!p) return phones;
  std::istringstream in(p);
  std::free(p);
  for (std::string ph; in >> ph;) phones.push_back(ph);
  return phones;
}

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The word decoder on its own thread, fed in order through a queue: the grammar and
// phone-loop decoders keep pace with the audio on the caller's thread while this one
// (the 134k-word search, several times their cost) runs on another core, so after the
// end of speech only its backlog and its final step are left.
class WordDecoderThread {
 public:
  struct Result {
    std::string hypothesis;
    std::vector<Segment> path;  // with phones
    double cpu_seconds = 0;
  };

  explicit WordDecoderThread(ps_decoder_t* ps) : ps_(ps), thread_([this] { run(); }) {}
  ~WordDecoderThread() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
    ps_free(ps_);
  }

  void start() { push(Job{Job::kStart, {}}); }
  void feed(const std::int16_t* samples, std::size_t count) {
    push(Job{Job::kAudio, std::vector<std::int16_t>(samples, samples + count)});
  }
  // Ends the utterance without waiting for it.
  void abandon() {
    push(Job{Job::kEnd, {}});
    ++ends_requested_;
  }
  // Ends the utterance and waits for its result.
  Result finish() {
    push(Job{Job::kEnd, {}});
    const long target = ++ends_requested_;
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [&] { return ends_done_ >= target; });
    return last_;
  }

 private:
  struct Job {
    enum Kind { kStart, kAudio, kEnd } kind;
    std::vector<std::int16_t> samples;
  };

  void push(Job job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(job));
    }
    cv_.notify_all();
  }

  void run() {
    double cpu = 0;
    for (;;) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [&] { return quit_ || !jobs_.empty(); });
        if (jobs_.empty()) return;  // quit, nothing left
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      const double t0 = threadCpuSeconds();
      if (job.kind == Job::kStart) {
        cpu = 0;
        ps_start_utt(ps_);
      } else if (job.kind == Job::kAudio) {
        ps_process_raw(ps_, job.samples.data(), job.samples.size(), FALSE, FALSE);
      } else {
        ps_end_utt(ps_);
        Result r;
        int32 score = 0;
        const char* hyp = ps_get_hyp(ps_, &score);
        r.hypothesis = hyp ? hyp : "";
        r.path = bestPath(ps_);
        for (Segment& seg : r.path)
          if (!isFiller(seg.label)) seg.phones = lookupPhones(ps_, seg.label);
        r.cpu_seconds = cpu + (threadCpuSeconds() - t0);
        std::lock_guard<std::mutex> lock(mutex_);
        last_ = std::move(r);
        ++ends_done_;
        cv_.notify_all();
        continue;
      }
      cpu += threadCpuSeconds() - t0;
    }
  }

  ps_decoder_t* ps_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  bool quit_ = false;
  long ends_requested_ = 0;  // caller's thread only
  long ends_done_ = 0;
  Result last_;
  std::thread thread_;  // last: starts after the members it uses
};

// How well the word decoder's phones agree with the command's pronunciation.
struct PhoneAgreement {
  double error = 0;        // edit cost / the command's phone count
  double worst_word = 0;   // the largest cost / phone count of one command word
  std::string worst;       // that word
};

// Levenshtein alignment (unit costs) of the command's phones to the heard ones; each
// edit is charged to a command word: a substitution or deletion to the word of that
// command phone, an insertion to the word of the command phone before it (the first
// word at the very start). A word whose phones were heard differently ("hold it right
// there" for HOLD RIGHT ARM: "arm" against "there") is charged most of its length.
PhoneAgreement agreement(const std::vector<Segment>& command_words, const std::vector<std::string>& heard) {
  std::vector<std::string> ref;
  std::vector<std::size_t> word_of;
  for (std::size_t w = 0; w < command_words.size(); ++w)
    for (const std::string& ph : command_words[w].phones) {
      ref.push_back(ph);
      word_of.push_back(w);
    }
  PhoneAgreement a;
  if (ref.empty()) return a;
  const std::size_t n = ref.size(), m = heard.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1, 0));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= n; ++i)
    for (std::size_t j = 1; j <= m; ++j)
      d[i][j] = std::min({d[i - 1][j - 1] + (ref[i - 1] == heard[j - 1] ? 0 : 1), d[i - 1][j] + 1, d[i][j - 1] + 1});
  std::vector<double> cost(command_words.size(), 0.0);
  std::size_t i = n, j = m;
  while (i > 0 || j > 0) {
    if (i > 0 && j > 0 && d[i][j] == d[i - 1][j - 1] + (ref[i - 1] == heard[j - 1] ? 0 : 1)) {
      cost[word_of[i - 1]] += ref[i - 1] == heard[j - 1] ? 0 : 1;
      --i;
      --j;
    } else if (i > 0 && d[i][j] == d[i - 1][j] + 1) {
      cost[word_of[i - 1]] += 1;
      --i;
    } else {
      cost[i > 0 ? word_of[i - 1] : 0] += 1;
      --j;
    }
  }
  a.error = static_cast<double>(d[n][m]) / static_cast<double>(n);
  for (std::size_t w = 0; w < command_words.size(); ++w) {
    const double e = cost[w] / static_cast<double>(std::max<std::size_t>(1, command_words[w].phones.size()));
    if (w == 0 || e > a.worst_word) {
      a.worst_word = e;
      a.worst = stripAlternate(command_words[w].label);
    }
  }
  return a;
}

ps_decoder_t* makeDecoder(const RecognizerOptions& o, const std::string& dict, bool phone_loop,
                          const std::string& grammar_jsgf) {
  // -remove_silence no: the listener does its own endpointing and hands over exactly
  //   the utterance; both decoders must see the same frames for the ratio to mean anything.
  // -compallsen yes: Pocketsphinx normalizes senone scores per frame by the best
  //   *computed* one; computing all senones in both decoders gives them the same
  //   normalization, so their acoustic scores are comparable.
  // -dither yes (fixed seed): eSpeak and some capture paths produce exact digital
  //   zeros, whose log spectrum is -inf; half-bit noise keeps the features finite.
  // The phone loop uses context-independent phones (-allphone_ci): with triphones
  //   Pocketsphinx's allphone search runs ~10x slower than real time; CI it runs at
  //   ~0.1x. Its language weight is lowered from the default 6.5 to 2 so that the
  //   phone bigram does not force long phone runs onto the audio: the reference should
  //   follow the acoustics.
  cmd_ln_t* config =
      phone_loop
          ? cmd_ln_init(nullptr, ps_args(), TRUE, "-hmm", o.acoustic_model.c_str(), "-dict", dict.c_str(),
                        "-remove_silence", "no", "-compallsen", "yes", "-dither", "yes", "-seed", "7", "-logfn",
                        "/dev/null", "-allphone_ci", o.context_dependent_phones ? "no" : "yes", "-lw", "2.0", nullptr)
          : cmd_ln_init(nullptr, ps_args(), TRUE, "-hmm", o.acoustic_model.c_str(), "-dict", dict.c_str(),
                        "-remove_silence", "no", "-compallsen", "yes", "-dither", "yes", "-seed", "7", "-logfn",
                        "/dev/null", nullptr);
  if (!config) return nullptr;
  ps_decoder_t* ps = ps_init(config);
  cmd_ln_free_r(config);
  if (!ps) return nullptr;
  int rc;
  if (phone_loop) {
    rc = ps_set_allphone_file(ps, "phones", o.phone_lm.c_str());
    if (rc == 0) rc = ps_set_search(ps, "phones");
  } else {
    rc = ps_set_jsgf_string(ps, "commands", grammar_jsgf.c_str());
    if (rc == 0) rc = ps_set_search(ps, "commands");
  }
  if (rc != 0) {
    ps_free(ps);
    return nullptr;
  }
  return ps;
}

}  // namespace

const char* toString(Recognition::Outcome outcome) {
  switch (outcome) {
    case Recognition::Outcome::kCommand: return "command";
    case Recognition::Outcome::kOutOfGrammar: return "out_of_grammar";
    case Recognition::Outcome::kLowConfidence: return "low_confidence";
    case Recognition::Outcome::kNoSpeech: return "no_speech";
  }
  return "unknown";
}

bool RecognizerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (acoustic_model.empty()) return fail("RecognizerOptions::acoustic_model is empty");
  if (dictionary.empty()) return fail("RecognizerOptions::dictionary is empty");
  if (phone_lm.empty()) return fail("RecognizerOptions::phone_lm is empty");
  if ((use_word_reference || filler_words > 0) && word_lm.empty()) return fail("RecognizerOptions::word_lm is empty");
  if (filler_words < 0) return fail("RecognizerOptions::filler_words must be >= 0");
  if (!(filler_weight > 0 && filler_weight <= 1)) return fail("RecognizerOptions::filler_weight must be in (0, 1]");
  if (!(min_filler_llr <= 0)) return fail("RecognizerOptions::min_filler_llr must be <= 0");
  if (!(min_nbest_margin >= 0)) return fail("RecognizerOptions::min_nbest_margin must be >= 0");
  if (!(max_word_phone_error >= 0 && max_word_phone_error <= 1))
    return fail("RecognizerOptions::max_word_phone_error must be in [0, 1]");
  if (!(min_utterance_llr <= 0)) return fail("RecognizerOptions::min_utterance_llr must be <= 0");
  if (!(min_word_llr <= 0)) return fail("RecognizerOptions::min_word_llr must be <= 0");
  if (!(min_single_word_llr <= 0)) return fail("RecognizerOptions::min_single_word_llr must be <= 0");
  if (!(min_silence_llr <= 0)) return fail("RecognizerOptions::min_silence_llr must be <= 0");
  if (!(min_speech_seconds >= 0 && min_speech_seconds < 10))
    return fail("RecognizerOptions::min_speech_seconds must be in [0, 10)");
  return true;
}

struct Recognizer::Impl {
  RecognizerOptions options;
  ps_decoder_t* grammar = nullptr;
  ps_decoder_t* phones = nullptr;
  ps_decoder_t* fillers = nullptr;  // the separate filler loop (filler_in_grammar false)
  std::unique_ptr<WordDecoderThread> words;  // null when use_word_reference is off
  bool in_utterance = false;
  // Until the first utterance with speech ended: its samples, to decode it again with
  // the cepstral mean it set (Recognizer::end()).
  bool cmn_warm = false;
  std::vector<std::int16_t> first_audio;
  ~Impl() {
    words.reset();
    if (grammar) ps_free(grammar);
    if (phones) ps_free(phones);
    if (fillers) ps_free(fillers);
  }
};

Status Recognizer::create(const RecognizerOptions& options, std::unique_ptr<Recognizer>* out) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  namespace fs = std::filesystem;
  if (!fs::is_directory(options.acoustic_model))
    return Status::Error(missingFileMessage("acoustic model directory", options.acoustic_model, "acoustic_model"));
  if (!fs::exists(fs::path(options.acoustic_model) / "mdef"))
    return Status::Error("speech recognizer: '" + options.acoustic_model +
                         "' is not a Pocketsphinx acoustic model (no 'mdef' file)");
  if (!fs::is_regular_file(options.dictionary))
    return Status::Error(missingFileMessage("dictionary", options.dictionary, "dictionary"));
  if (!fs::is_regular_file(options.phone_lm))
    return Status::Error(missingFileMessage("phone language model", options.phone_lm, "phone_lm"));
  if ((options.use_word_reference || options.filler_words > 0) && !fs::is_regular_file(options.word_lm))
    return Status::Error(missingFileMessage("word language model", options.word_lm, "word_lm"));

  // Pocketsphinx logs to stderr before -logfn is applied; keep it quiet.
  err_set_logfp(nullptr);
  char tmpl[] = "/tmp/pbd-speech-dict-XXXXXX";
  const int fd = mkstemp(tmpl);
  if (fd < 0) return Status::Error("speech recognizer: cannot create a temporary dictionary file in /tmp");
  close(fd);
  const std::string dict_path = tmpl;
  std::vector<std::string> fillers;
  Status status = options.filler_words > 0
                      ? topUnigrams(options.word_lm, options.filler_words, dictionaryWords(options.dictionary), &fillers)
                      : Status::Ok();
  if (status.ok())
    status = writeGrammarDictionary(options.dictionary, std::set<std::string>(fillers.begin(), fillers.end()), dict_path);
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  if (status.ok()) {
    const bool separate = !fillers.empty() && !options.filler_in_grammar;
    const std::string jsgf =
        separate ? commandGrammarJsgf() : commandGrammarWithFillerJsgf(fillers, options.filler_weight);
    impl->grammar = makeDecoder(options, dict_path, false, jsgf);
    impl->phones = impl->grammar ? makeDecoder(options, dict_path, true, jsgf) : nullptr;
    if (separate && impl->phones)
      impl->fillers = makeDecoder(options, dict_path, false, fillerLoopJsgf(fillers, options.filler_weight));
    if (!impl->grammar || !impl->phones || (separate && !impl->fillers))
      status = Status::Error("speech recognizer: Pocketsphinx could not load the model '" + options.acoustic_model +
                             "' with phone model '" + options.phone_lm +
                             "' (damaged files? reinstall package " + kModelPackage + ")");
  }
  std::remove(dict_path.c_str());
  if (status.ok() && options.use_word_reference) {
    if (ps_decoder_t* ps = makeWordDecoder(options)) impl->words = std::make_unique<WordDecoderThread>(ps);
    if (!impl->words)
      status = Status::Error("speech recognizer: Pocketsphinx could not load the word language model '" +
                             options.word_lm + "' with dictionary '" + options.dictionary +
                             "' (damaged files? reinstall package " + kModelPackage + ")");
  }
  if (!status.ok()) return status;
  out->reset(new Recognizer(std::move(impl)));
  return Status::Ok();
}

Recognizer::Recognizer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Recognizer::~Recognizer() = default;

const RecognizerOptions& Recognizer::options() const { return impl_->options; }

void Recognizer::begin() {
  if (impl_->in_utterance) {
    ps_end_utt(impl_->grammar);
    ps_end_utt(impl_->phones);
    if (impl_->fillers) ps_end_utt(impl_->fillers);
    if (impl_->words) impl_->words->abandon();
  }
  ps_start_utt(impl_->grammar);
  ps_start_utt(impl_->phones);
  if (impl_->fillers) ps_start_utt(impl_->fillers);
  if (impl_->words) impl_->words->start();
  impl_->in_utterance = true;
  impl_->first_audio.clear();
}

void Recognizer::feed(const std::int16_t* samples, std::size_t count) {
  if (!impl_->in_utterance) begin();
  if (!impl_->cmn_warm) impl_->first_audio.insert(impl_->first_audio.end(), samples, samples + count);
  ps_process_raw(impl_->grammar, samples, count, FALSE, FALSE);
  ps_process_raw(impl_->phones, samples, count, FALSE, FALSE);
  if (impl_->fillers) ps_process_raw(impl_->fillers, samples, count, FALSE, FALSE);
  if (impl_->words) impl_->words->feed(samples, count);
}

std::optional<Command> Recognizer::partialCommand() {
  if (!impl_->in_utterance) return std::nullopt;
  int32 score = 0;
  const char* hyp = ps_get_hyp(impl_->grammar, &score);
  return hyp ? parseCommand(hyp) : std::nullopt;
}

Recognition Recognizer::end() {
  Recognition r = decide();
  // Pocketsphinx's live cepstral mean normalization starts from the model's -cmninit
  // (feat.params) and is updated from each utterance's own frames when it ends
  // (sphinxbase feat/cmn_live.c): the first utterance on a new channel is decoded with
  // another channel's mean, every later one with its own. So the first utterance
  // with speech is decoded again, now with the mean it just set. Measured on the
  // end-to-end test's "create new action" (en-us, 175 wpm, the first utterance of
  // `pbd serve --speech`): rejected cold (a silence LLR below its threshold), accepted
  // once warm, utterance LLR -2.84 -> -2.38 (speech/README.md). Costs one re-decode of
  // one utterance per recognizer.
  if (!impl_->cmn_warm && r.outcome != Recognition::Outcome::kNoSpeech) {
    impl_->cmn_warm = true;
    const std::vector<std::int16_t> audio = std::move(impl_->first_audio);
    begin();
    feed(audio.data(), audio.size());
    r = decide();
  }
  return r;
}

Recognition Recognizer::decide() {
  Recognition r;
  if (!impl_->in_utterance) return r;
  impl_->in_utterance = false;
  ps_end_utt(impl_->grammar);
  ps_end_utt(impl_->phones);
  if (impl_->fillers) ps_end_utt(impl_->fillers);
  // Always collected (also for a too-short utterance): the thread's queue must be
  // drained in order.
  WordDecoderThread::Result heard;
  if (impl_->words) {
    heard = impl_->words->finish();
    r.word_hypothesis = heard.hypothesis;
    r.word_decoder_cpu_seconds = heard.cpu_seconds;
  }
  r.frames = ps_get_n_frames(impl_->grammar);
  if (r.frames < std::max(1, static_cast<int>(impl_->options.min_speech_seconds * 100))) return r;

  int32 score = 0;
  const char* hyp = ps_get_hyp(impl_->grammar, &score);
  r.hypothesis = hyp ? hyp : "";
  const std::vector<Segment> words = bestPath(impl_->grammar);
  for (const Segment& s : words)
    if (s.label.rfind(kFillerPrefix, 0) == 0) r.filler_path = true;
  const std::vector<Segment> phones = bestPath(impl_->phones);
  for (const Segment& p : phones) {
    if (!r.phones.empty()) r.phones += ' ';
    r.phones += p.label;
  }
  double g = 0, ref = 0;
  for (const Segment& s : words) g += s.ascr;
  for (const Segment& s : phones) ref += s.ascr;
  r.grammar_score = g / r.frames;
  r.reference_score = ref / r.frames;

  // The LLRs are taken over the frames of the hypothesis' words only: silence around
  // an utterance (the endpointer's pre-roll and hangover, which differ between
  // utterances) would otherwise pull every utterance toward 0.
  // Per word: the grammar path's score of that word against the phone loop over the
  // same frames. Catches "save the file" decoded as SAVE POSE, whose average over
  // the utterance a well-fitting word can hide.
  r.worst_word_llr = 0;
  r.silence_llr = 0;
  bool have_word = false;
  double word_llr_sum = 0;
  int word_frames = 0;
  int word_count = 0;
  for (const Segment& s : words) {
    const int n = s.end - s.start + 1;
    const double llr_sum = s.ascr - scoreOver(phones, s.start, s.end);
    if (isFiller(s.label)) {
      // Silence the grammar path uses to skip speech it cannot explain ("the weather
      // is nice today" heard as <sil> UNDO): the phone loop explains it far better.
      r.silence_llr = std::min(r.silence_llr, llr_sum / n);
      continue;
    }
    word_llr_sum += llr_sum;
    word_frames += n;
    ++word_count;
    if (!have_word || llr_sum / n < r.worst_word_llr) {
      r.worst_word_llr = llr_sum / n;
      r.worst_word = stripAlternate(s.label);
    }
    have_word = true;
  }
  r.utterance_llr = word_frames > 0 ? word_llr_sum / word_frames : 0;

  // The separate filler loop over the frames of the command's words: both paths are
  // word sequences of the same acoustic model, so (unlike the CI phone loop) the ratio
  // compares the command with other real words.
  if (impl_->fillers && have_word) {
    const std::vector<Segment> garbage = bestPath(impl_->fillers);
    double cmd = 0, ref_fill = 0;
    int lo = -1, hi = -1;
    for (const Segment& s : words)
      if (!isFiller(s.label)) {
        cmd += s.ascr;
        if (lo < 0) lo = s.start;
        hi = s.end;
      }
    for (const Segment& s : words)
      if (!isFiller(s.label)) ref_fill += scoreOver(garbage, s.start, s.end);
    for (const Segment& s : garbage)
      if (!isFiller(s.label) && s.end >= lo && s.start <= hi) ++r.filler_count;
    r.filler_llr = word_frames > 0 ? (cmd - ref_fill) / word_frames : 0;
  }

  // The word check: the words the word decoder heard over the span of the command's
  // words (a word counts when at least half of its frames lie inside), as phones,
  // against the command's pronunciation (the alternate the grammar path chose).
  bool words_agree = true;
  if (impl_->words && have_word) {
    std::vector<Segment> command_words;
    for (const Segment& s : words)
      if (!isFiller(s.label)) {
        command_words.push_back(s);
        command_words.back().phones = lookupPhones(impl_->grammar, s.label);
      }
    const int span_start = command_words.front().start, span_end = command_words.back().end;
    std::vector<std::string> heard_phones;
    for (const Segment& s : heard.path) {
      if (isFiller(s.label) || s.phones.empty()) continue;
      const int overlap = std::min(span_end, s.end) - std::max(span_start, s.start) + 1;
      if (2 * overlap < s.end - s.start + 1) continue;
      heard_phones.insert(heard_phones.end(), s.phones.begin(), s.phones.end());
    }
    const PhoneAgreement a = agreement(command_words, heard_phones);
    r.phone_error = a.error;
    r.worst_word_phone_error = a.worst_word;
    r.worst_phone_word = a.worst;
    words_agree = a.worst_word <= impl_->options.max_word_phone_error;
  }

  const std::optional<Command> command = parseCommand(r.hypothesis);

  // The N-best margin: the best path of another command in the grammar decoder's
  // lattice, per frame below the best one (the paths differ by whole commands, so
  // their difference is acoustic). Capped at kNoRunnerUp when the beam kept none.
  r.nbest_margin = kNoRunnerUp;
  if (command) {
    int best = 0;
    bool have_best = false;
    int n = 0;
    for (ps_nbest_t* it = ps_nbest(impl_->grammar); it; it = ps_nbest_next(it)) {
      int32 path_score = 0;
      const char* h = ps_nbest_hyp(it, &path_score);
      if (!have_best) {
        best = path_score;
        have_best = true;
      }
      const std::optional<Command> other = h ? parseCommand(h) : std::nullopt;
      if ((other && *other != *command) || ++n >= kMaxNbest) {
        if (other && *other != *command) {
          r.nbest_margin = std::min(kNoRunnerUp, logmath_log_to_ln(ps_get_logmath(impl_->grammar), best - path_score) *
                                                     1024.0 / r.frames);
          r.runner_up = h;
        }
        ps_nbest_free(it);
        break;
      }
    }
  }

  if (!command || !have_word) {
    // The grammar decoder reached no final state (nothing in the grammar fits), or its
    // best path is the filler branch (other English words fit better).
    r.outcome = Recognition::Outcome::kOutOfGrammar;
  } else if (r.utterance_llr < (word_count == 1 ? impl_->options.min_single_word_llr : impl_->options.min_utterance_llr) ||
             r.silence_llr < impl_->options.min_silence_llr || !words_agree ||
             (impl_->fillers && r.filler_llr < impl_->options.min_filler_llr) ||
             r.nbest_margin < impl_->options.min_nbest_margin) {
    r.outcome = Recognition::Outcome::kOutOfGrammar;
  } else if (r.worst_word_llr < impl_->options.min_word_llr) {
    r.outcome = Recognition::Outcome::kLowConfidence;
  } else {
    r.outcome = Recognition::Outcome::kCommand;
    r.command = command;
  }
  return r;
}

Recognition Recognizer::recognize(const AudioBuffer& audio) {
  const AudioBuffer pcm = resample(audio, kRecognizerSampleRate);
  begin();
  feed(pcm.samples.data(), pcm.samples.size());
  return end();
}

}  // namespace pbd::speech
