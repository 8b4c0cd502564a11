#include "pbd/speech/recognizer.h"

#include <pocketsphinx.h>
#include <sphinxbase/cmn.h>
#include <sphinxbase/err.h>
#include <sphinxbase/fe.h>
#include <sphinxbase/feat.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <unistd.h>

#include "pbd/speech/grammar.h"

namespace pbd::speech {
namespace {

constexpr const char* kModelPackage = "pocketsphinx-en-us";
// The grammar decoder's two searches: the commands, and the commands with YES and NO.
constexpr const char* kCommandSearch = "commands";
constexpr const char* kAnswerSearch = "answers";

// A time-aligned segment of a decoder's best path.
struct Segment {
  std::string label;
  int start = 0, end = 0;  // frames, inclusive
  double ascr = 0;         // natural log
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
// pronunciations, "record(2)") are copied into a temporary one.
Status writeGrammarDictionary(const std::string& dictionary, const std::string& out_path) {
  std::ifstream in(dictionary);
  if (!in) return Status::Error("speech recognizer: cannot read dictionary '" + dictionary + "'");
  std::set<std::string> words = commandWords();
  for (const char* w : kAnswerWords) words.insert(w);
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
  }
  for (const std::string& w : words)
    if (!found.count(w))
      return Status::Error("speech recognizer: the command word '" + w + "' is not in the dictionary '" + dictionary +
                           "'");
  out.close();
  if (!out) return Status::Error("speech recognizer: cannot write a temporary dictionary '" + out_path + "'");
  return Status::Ok();
}

ps_decoder_t* makeDecoder(const RecognizerOptions& o, const std::string& dict, bool phone_loop) {
  // -remove_silence no: the listener does its own endpointing and hands over exactly
  //   the utterance; both decoders must see the same frames for the ratio to mean anything.
  // -compallsen yes: Pocketsphinx normalizes senone scores per frame by the best
  //   *computed* one; computing all senones in both decoders gives them the same
  //   normalization, so their acoustic scores are comparable.
  // -dither no: the Recognizer dithers the samples itself (addDither()). Sphinxbase's
  //   dither draws from one Mersenne twister for the whole process (genrand.c; every
  //   fe_init reseeds it), so with it every decoder's input depended on the draws of
  //   all the others, those of other threads included (a data race): two listening
  //   threads decided otherwise than one (speech/README.md, "Two listening threads").
  // The phone loop uses context-independent phones (-allphone_ci): with triphones
  //   Pocketsphinx's allphone search ran about 8 CPU seconds per second of audio here
  //   (speech/README.md); CI it runs at ~0.1x. Its language weight is lowered from the
  //   default 6.5 to 2 so that the phone bigram does not force long phone runs onto the
  //   audio: the reference should follow the acoustics.
  cmd_ln_t* config =
      phone_loop
          ? cmd_ln_init(nullptr, ps_args(), TRUE, "-hmm", o.acoustic_model.c_str(), "-dict", dict.c_str(),
                        "-remove_silence", "no", "-compallsen", "yes", "-dither", "no", "-logfn",
                        "/dev/null", "-allphone_ci", "yes", "-lw", "2.0", nullptr)
          : cmd_ln_init(nullptr, ps_args(), TRUE, "-hmm", o.acoustic_model.c_str(), "-dict", dict.c_str(),
                        "-remove_silence", "no", "-compallsen", "yes", "-dither", "no", "-logfn",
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
    rc = ps_set_jsgf_string(ps, kCommandSearch, commandGrammarJsgf().c_str());
    if (rc == 0) rc = ps_set_jsgf_string(ps, kAnswerSearch, commandOrAnswerGrammarJsgf().c_str());
    if (rc == 0) rc = ps_set_search(ps, kCommandSearch);
  }
  if (rc != 0) {
    ps_free(ps);
    return nullptr;
  }
  return ps;
}

// The live cepstral mean of a decoder (sphinxbase cmn_t): the state that carries from
// one utterance to the next (Recognizer::reset()).
struct CmnState {
  std::vector<mfcc_t> mean, sum;
  int32 nframe = 0;
};

CmnState saveCmn(ps_decoder_t* ps) {
  const cmn_t* cmn = ps_get_feat(ps)->cmn_struct;
  CmnState s;
  s.mean.assign(cmn->cmn_mean, cmn->cmn_mean + cmn->veclen);
  s.sum.assign(cmn->sum, cmn->sum + cmn->veclen);
  s.nframe = cmn->nframe;
  return s;
}

void restoreCmn(ps_decoder_t* ps, const CmnState& s) {
  cmn_t* cmn = ps_get_feat(ps)->cmn_struct;
  std::copy(s.mean.begin(), s.mean.end(), cmn->cmn_mean);
  std::copy(s.sum.begin(), s.sum.end(), cmn->sum);
  cmn->nframe = s.nframe;
}

// Dither: +1 on about a quarter of the samples, as sphinxbase's own -dither (fe_sigproc.c),
// so that exact digital zeros (eSpeak's silence, some capture paths), whose log spectrum
// is -inf, give finite features. The generator is the Recognizer's own and restarts at
// every utterance: the same samples are always decoded the same way, whatever was
// decoded before or on another thread, and both decoders get the same input.
constexpr std::uint32_t kDitherSeed = 7;

void addDither(const std::int16_t* in, std::size_t count, std::uint32_t* state, std::vector<std::int16_t>* out) {
  out->resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    // xorshift32 (Marsaglia, "Xorshift RNGs", J. Stat. Softw. 8(14), 2003).
    std::uint32_t x = *state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *state = x;
    const bool bump = (x >> 30) == 0 && in[i] < INT16_MAX;  // top two bits zero: p = 1/4
    (*out)[i] = static_cast<std::int16_t>(in[i] + (bump ? 1 : 0));
  }
}

// Runs `samples` through a decoder's front end alone, for what it learns on the way
// (the noise estimate, fe_noise.c, which fe_start_utt() keeps and only fe_start_stream()
// resets); the cepstra are dropped. Samples short of a whole frame wait in the front
// end's overflow for the next call; the decoder's next ps_start_utt() drops them
// (fe_start_utt()). No fe_end_utt(): it would pad that remainder with zeros into a frame
// whose low power the noise estimate, which falls fast, would follow.
void runFrontEnd(fe_t* fe, const std::vector<std::int16_t>& samples, std::vector<mfcc_t>* buffer) {
  constexpr int kFramesPerCall = 64;
  const int dim = fe_get_output_size(fe);
  buffer->resize(static_cast<std::size_t>(kFramesPerCall) * dim);
  std::vector<mfcc_t*> rows(kFramesPerCall);
  for (int i = 0; i < kFramesPerCall; ++i) rows[i] = buffer->data() + static_cast<std::size_t>(i) * dim;
  const std::int16_t* in = samples.data();
  std::size_t left = samples.size();
  while (left > 0) {
    int32 nframes = kFramesPerCall;
    const std::size_t before = left;
    fe_process_frames(fe, &in, &left, rows.data(), &nframes, nullptr);
    if (left == before) break;  // nothing consumed: never loop forever
  }
}

// The three ratios of a grammar path against the phone loop (see Recognition). The
// LLRs are taken over the frames of the hypothesis' words only: silence around an
// utterance (the endpointer's pre-roll and hangover, which differ between utterances)
// would otherwise pull every utterance toward 0.
struct PathRatios {
  double utterance_llr = 0;   // over the words' frames
  double worst_word_llr = 0;  // the lowest word
  std::string worst_word;
  double silence_llr = 0;     // the lowest silence (0 when there is none)
  int word_count = 0;
};

PathRatios pathRatios(const std::vector<Segment>& words, const std::vector<Segment>& phones) {
  PathRatios r;
  double word_llr_sum = 0;
  int word_frames = 0;
  for (const Segment& s : words) {
    const int n = s.end - s.start + 1;
    const double llr_sum = s.ascr - scoreOver(phones, s.start, s.end);
    const double llr = llr_sum / n;
    if (isFiller(s.label)) {
      // Silence the grammar path uses to skip speech it cannot explain ("the weather
      // is nice today" heard as <sil> UNDO): the phone loop explains it far better.
      r.silence_llr = std::min(r.silence_llr, llr);
      continue;
    }
    // Per word: catches "save the file" decoded as SAVE POSE, whose average over the
    // utterance a well-fitting word can hide.
    if (r.word_count == 0 || llr < r.worst_word_llr) {
      r.worst_word_llr = llr;
      r.worst_word = stripAlternate(s.label);
    }
    word_llr_sum += llr_sum;
    word_frames += n;
    ++r.word_count;
  }
  r.utterance_llr = word_frames > 0 ? word_llr_sum / word_frames : 0;
  return r;
}

// The rejection rule on the three ratios, and the margin above it.
void decideOutcome(const PathRatios& ratios, const RecognizerOptions& o, bool answer_expected, Recognition* r) {
  const std::optional<Command> command = parseCommand(r->hypothesis);
  const std::optional<Answer> answer = answer_expected ? parseAnswer(r->hypothesis) : std::nullopt;
  if ((!command && !answer) || ratios.word_count == 0) {
    // The grammar decoder reached no final state: nothing in the grammar fits.
    r->outcome = Recognition::Outcome::kOutOfGrammar;
    return;
  }
  const double min_utterance =
      !command ? o.min_answer_llr : ratios.word_count == 1 ? o.min_single_word_llr : o.min_utterance_llr;
  if (r->utterance_llr < min_utterance || r->silence_llr < o.min_silence_llr) {
    r->outcome = Recognition::Outcome::kOutOfGrammar;
  } else if (r->worst_word_llr < o.min_word_llr) {
    r->outcome = Recognition::Outcome::kLowConfidence;
  } else {
    r->outcome = command ? Recognition::Outcome::kCommand : Recognition::Outcome::kAnswer;
    r->command = command;
    r->answer = answer;
    r->margin = std::min({r->utterance_llr - min_utterance, r->worst_word_llr - o.min_word_llr,
                          r->silence_llr - o.min_silence_llr});
    r->uncertain = r->margin < o.min_certain_margin;
  }
}

}  // namespace

const char* toString(Recognition::Outcome outcome) {
  switch (outcome) {
    case Recognition::Outcome::kCommand: return "command";
    case Recognition::Outcome::kOutOfGrammar: return "out_of_grammar";
    case Recognition::Outcome::kLowConfidence: return "low_confidence";
    case Recognition::Outcome::kNoSpeech: return "no_speech";
    case Recognition::Outcome::kAnswer: return "answer";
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
  if (!(min_utterance_llr <= 0)) return fail("RecognizerOptions::min_utterance_llr must be <= 0");
  if (!(min_word_llr <= 0)) return fail("RecognizerOptions::min_word_llr must be <= 0");
  if (!(min_single_word_llr <= 0)) return fail("RecognizerOptions::min_single_word_llr must be <= 0");
  if (!(min_answer_llr <= 0)) return fail("RecognizerOptions::min_answer_llr must be <= 0");
  if (!(min_silence_llr <= 0)) return fail("RecognizerOptions::min_silence_llr must be <= 0");
  if (!(min_certain_margin >= 0)) return fail("RecognizerOptions::min_certain_margin must be >= 0");
  if (!(min_speech_seconds >= 0 && min_speech_seconds < 10))
    return fail("RecognizerOptions::min_speech_seconds must be in [0, 10)");
  return true;
}

struct Recognizer::Impl {
  RecognizerOptions options;
  ps_decoder_t* grammar = nullptr;
  ps_decoder_t* phones = nullptr;
  bool in_utterance = false;
  bool answer_expected = false;
  // Until the first utterance with speech ended: its samples, to decode it again with
  // the cepstral mean it set (Recognizer::end()).
  bool cmn_warm = false;
  std::vector<std::int16_t> first_audio;
  // Both decoders' cepstral means as create() left them (reset()).
  CmnState grammar_cmn0, phones_cmn0;
  std::uint32_t dither_state = kDitherSeed;
  std::vector<std::int16_t> dithered;  // feed()'s and hearBackground()'s buffer
  std::vector<mfcc_t> cepstra;         // hearBackground()'s discarded output
  // Between begin()s: whether the front ends are in a stretch of background
  // (hearBackground()), and its dither.
  bool background_open = false;
  std::uint32_t background_dither_state = kDitherSeed;
  ~Impl() {
    if (grammar) ps_free(grammar);
    if (phones) ps_free(phones);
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

  // Pocketsphinx logs to stderr before -logfn is applied; keep it quiet.
  err_set_logfp(nullptr);
  char tmpl[] = "/tmp/pbd-speech-dict-XXXXXX";
  const int fd = mkstemp(tmpl);
  if (fd < 0) return Status::Error("speech recognizer: cannot create a temporary dictionary file in /tmp");
  close(fd);
  const std::string dict_path = tmpl;
  Status status = writeGrammarDictionary(options.dictionary, dict_path);
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  if (status.ok()) {
    impl->grammar = makeDecoder(options, dict_path, false);
    impl->phones = impl->grammar ? makeDecoder(options, dict_path, true) : nullptr;
    if (!impl->grammar || !impl->phones)
      status = Status::Error("speech recognizer: Pocketsphinx could not load the model '" + options.acoustic_model +
                             "' with phone model '" + options.phone_lm +
                             "' (damaged files? reinstall package " + kModelPackage + ")");
  }
  std::remove(dict_path.c_str());
  if (!status.ok()) return status;
  impl->grammar_cmn0 = saveCmn(impl->grammar);
  impl->phones_cmn0 = saveCmn(impl->phones);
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
  }
  ps_start_utt(impl_->grammar);
  ps_start_utt(impl_->phones);
  impl_->in_utterance = true;
  impl_->background_open = false;  // ps_start_utt() restarted the front ends' framing
  impl_->first_audio.clear();
  impl_->dither_state = kDitherSeed;
}

void Recognizer::feed(const std::int16_t* samples, std::size_t count) {
  if (!impl_->in_utterance) begin();
  if (!impl_->cmn_warm) impl_->first_audio.insert(impl_->first_audio.end(), samples, samples + count);
  addDither(samples, count, &impl_->dither_state, &impl_->dithered);
  ps_process_raw(impl_->grammar, impl_->dithered.data(), count, FALSE, FALSE);
  ps_process_raw(impl_->phones, impl_->dithered.data(), count, FALSE, FALSE);
}

void Recognizer::hearBackground(const std::int16_t* samples, std::size_t count) {
  if (impl_->in_utterance || count == 0) return;
  for (ps_decoder_t* ps : {impl_->grammar, impl_->phones}) {
    if (!impl_->background_open) fe_start_utt(ps_get_fe(ps));
  }
  if (!impl_->background_open) impl_->background_dither_state = kDitherSeed;
  impl_->background_open = true;
  // The same dither as feed() (exact zeros have no finite log spectrum), restarted with
  // each stretch of background: the same background always leaves the same estimate.
  addDither(samples, count, &impl_->background_dither_state, &impl_->dithered);
  for (ps_decoder_t* ps : {impl_->grammar, impl_->phones}) runFrontEnd(ps_get_fe(ps), impl_->dithered, &impl_->cepstra);
}

struct Recognizer::Channel {
  CmnState grammar, phones;
  bool warm = false;
};

std::shared_ptr<const Recognizer::Channel> Recognizer::channel() const {
  auto c = std::make_shared<Channel>();
  c->grammar = saveCmn(impl_->grammar);
  c->phones = saveCmn(impl_->phones);
  c->warm = impl_->cmn_warm;
  return c;
}

void Recognizer::setChannel(const Channel& channel) {
  reset();
  restoreCmn(impl_->grammar, channel.grammar);
  restoreCmn(impl_->phones, channel.phones);
  impl_->cmn_warm = channel.warm;
}

void Recognizer::reset() {
  if (impl_->in_utterance) {
    ps_end_utt(impl_->grammar);
    ps_end_utt(impl_->phones);
    impl_->in_utterance = false;
  }
  for (ps_decoder_t* ps : {impl_->grammar, impl_->phones}) fe_start_stream(ps_get_fe(ps));
  restoreCmn(impl_->grammar, impl_->grammar_cmn0);
  restoreCmn(impl_->phones, impl_->phones_cmn0);
  impl_->cmn_warm = false;
  impl_->background_open = false;
  impl_->first_audio.clear();
}

bool Recognizer::partialComplete() {
  if (!impl_->in_utterance) return false;
  int32 score = 0;
  const char* hyp = ps_get_hyp(impl_->grammar, &score);
  if (!hyp) return false;
  return parseCommand(hyp).has_value() || (impl_->answer_expected && parseAnswer(hyp).has_value());
}

void Recognizer::expectAnswer(bool expect) {
  if (expect == impl_->answer_expected || impl_->in_utterance) return;
  // Both searches were built at create(): switching only selects one.
  if (ps_set_search(impl_->grammar, expect ? kAnswerSearch : kCommandSearch) == 0) impl_->answer_expected = expect;
}

bool Recognizer::answerExpected() const { return impl_->answer_expected; }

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
  r.frames = ps_get_n_frames(impl_->grammar);
  if (r.frames < std::max(1, static_cast<int>(impl_->options.min_speech_seconds * 100))) return r;

  int32 score = 0;
  const char* hyp = ps_get_hyp(impl_->grammar, &score);
  r.hypothesis = hyp ? hyp : "";
  const std::vector<Segment> words = bestPath(impl_->grammar);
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
  const PathRatios ratios = pathRatios(words, phones);
  r.utterance_llr = ratios.utterance_llr;
  r.worst_word_llr = ratios.worst_word_llr;
  r.worst_word = ratios.worst_word;
  r.silence_llr = ratios.silence_llr;
  decideOutcome(ratios, impl_->options, impl_->answer_expected, &r);
  return r;
}

Recognition Recognizer::recognize(const AudioBuffer& audio) {
  const AudioBuffer pcm = resample(audio, kRecognizerSampleRate);
  begin();
  feed(pcm.samples.data(), pcm.samples.size());
  return end();
}

}  // namespace pbd::speech
