// pbd/speech/recognizer.h -- spoken command recognition restricted to the command set.
//
// Two Pocketsphinx decoders hear every utterance:
// - the grammar decoder, restricted by a JSGF grammar built from core's command list
//   (grammar.h), gives the best command and its acoustic score;
// - a phone-loop decoder (Pocketsphinx's "allphone" search with the model's phone
//   bigram) gives the best unconstrained phone sequence: a reference score for "any
//   speech at all";
// - opt-in, measured and off by default (speech/README.md): a loop of frequent English
//   words, inside the grammar as a garbage branch or as a reference decoder, and a
//   phone loop with context-dependent phones;
// - a word decoder with the general English language model (on its own thread) gives
//   the words an unconstrained listener would have heard; the command is kept only if
//   they sound like it (opt-in: RecognizerOptions::use_word_reference).
// A grammar alone forces every utterance onto some command (see ../shared/NOTES.md).
// The log-likelihood ratio between the two paths per frame is the confidence measure
// used for utterance verification since Rose & Paul (ICASSP 1990, "A hidden Markov
// model based keyword recognition system") and Young ("Detecting misrecognitions and
// out-of-vocabulary words", ICASSP 1994): in-grammar speech scores close to the phone
// loop, speech the grammar cannot explain scores far below it. Utterances outside the
// grammar or below threshold are rejected, never guessed.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/commands.h"
#include "pbd/core/status.h"
#include "pbd/speech/audio.h"

namespace pbd::speech {

// Where Debian's pocketsphinx-en-us package puts the US English model.
inline constexpr const char* kDefaultModelDir = "/usr/share/pocketsphinx/model/en-us";

struct RecognizerOptions {
  // The US English acoustic model directory (feat.params, mdef, means, ...).
  // Default: kDefaultModelDir + "/en-us" (package pocketsphinx-en-us).
  std::string acoustic_model = std::string(kDefaultModelDir) + "/en-us";
  // The pronunciation dictionary. Only the grammar's words are loaded from it.
  // Default: kDefaultModelDir + "/cmudict-en-us.dict" (package pocketsphinx-en-us).
  std::string dictionary = std::string(kDefaultModelDir) + "/cmudict-en-us.dict";
  // The phone bigram for the phone-loop reference decoder.
  // Default: kDefaultModelDir + "/en-us-phone.lm.bin" (package pocketsphinx-en-us).
  std::string phone_lm = std::string(kDefaultModelDir) + "/en-us-phone.lm.bin";

  // Rejection thresholds on per-frame log-likelihood ratios (natural log) between the
  // grammar's best path and the phone loop over the same frames (0 = as good as the
  // phone loop; more negative = worse; see Recognition). Calibrated with
  // `pbd bench speech --verbose` on eSpeak NG speech (speech/README.md).
  // Over the words of the best command: below this it is out of grammar. Default -3.4.
  double min_utterance_llr = -3.4;
  // The same for a one-word command (UNDO): a single short word is the easiest for
  // other speech to match, so it must fit better. Default -1.8.
  double min_single_word_llr = -1.8;
  // Each word of the best command: below this the utterance is low confidence (one
  // word of it was not said). Default -5.2.
  double min_word_llr = -5.2;
  // Each silence of the best path: below this the grammar path has explained speech
  // as silence (out of grammar). Default -3.6.
  double min_silence_llr = -3.6;
  // Utterances shorter than this (s) are "no speech" (a click, a cough). Default 0.2.
  double min_speech_seconds = 0.2;

  // The word check: a third decoder, the model's general English trigram with the
  // whole dictionary ("any English sentence"), hears the same audio on its own thread
  // while it is spoken. A command is accepted only if the words it heard are
  // pronounced like the command's words: its phones, aligned to the command's
  // pronunciation by edit distance, may disagree with at most `max_word_phone_error`
  // of each command word's phones. "strike a pose", which the grammar can only hear as
  // TEST MICROPHONE, is decoded by it as "strike a pose": every command word disagrees.
  // Its score is not used (a ratio against it did not separate near-misses from
  // commands). Measured on the tuning split (speech/README.md), the check does not work
  // on eSpeak NG speech either: the decoder transcribes the commands themselves badly
  // ("test microphone" as "dude like could own a"), so rejecting the 3 false accepts
  // kept 16 of 76 commands. Opt-in for voices it transcribes well. Default false.
  bool use_word_reference = false;
  // Its language model. Default kDefaultModelDir + "/en-us.lm.bin" (pocketsphinx-en-us).
  std::string word_lm = std::string(kDefaultModelDir) + "/en-us.lm.bin";
  // The largest fraction of one command word's phones (substituted, deleted, or with
  // phones inserted after them) the word decoder's phones may disagree with, in [0, 1].
  // Not calibrated (the check is off by default); the tuning split's false accepts had
  // 0.50-0.80, its commands a median of 0.75 (speech/README.md). Default 0.5.
  double max_word_phone_error = 0.5;

  // The garbage branch: the grammar decoder's grammar becomes
  // `<command> | <filler>+` (commandGrammarWithFillerJsgf), <filler> being the
  // `filler_words` most probable unigrams of `word_lm` (the general English model).
  // A command then competes in the same search against real words ("release the
  // hounds", "hold my hand"), not only against the phone loop; a filler path is out of
  // grammar. 0 = off. Default 0.
  int filler_words = 0;
  // The JSGF weight of every filler word (a per-word penalty of the filler loop), in
  // (0, 1]: smaller keeps a command's path when both fit about as well. Measured on the
  // tuning split with 400 words (speech/README.md): 1e-30 kept 64/76 commands, 1e-20
  // 61/76, 1e-8 lost 7 of the first 27. Default 1e-30 (about the smallest a JSGF
  // weight, a float, holds).
  double filler_weight = 1e-30;
  // Where the filler loop competes: inside the grammar (true: a filler path is out of
  // grammar), or in a decoder of its own (false: Recognition::filler_llr, the command
  // words' score against it, must reach min_filler_llr). Default true.
  bool filler_in_grammar = true;
  // The threshold on filler_llr (per frame, natural log) when filler_in_grammar is
  // false. Not calibrated: no value separates the near-misses from the commands on
  // eSpeak speech (speech/README.md). Default -1.0.
  double min_filler_llr = -1.0;
  // The phone loop with context-dependent phones (Pocketsphinx's -allphone_ci no): a
  // stronger "any speech" reference, but measured at about 8 CPU seconds per second of
  // audio, far slower than real time (speech/README.md). Default false.
  bool context_dependent_phones = false;

  // The N-best margin: per frame, how much better the grammar decoder's best path is
  // than its best path through another command (Recognition::nbest_margin); below
  // this the utterance is out of grammar. Default 0 (off).
  double min_nbest_margin = 0.0;

  bool IsValid(std::string* error) const;
};

struct Recognition {
  enum class Outcome {
    kCommand,        // `command` is set
    kOutOfGrammar,   // the grammar cannot explain the utterance
    kLowConfidence,  // it nearly can, but some word of the best command fits badly
    kNoSpeech,       // nothing (or too little) was heard
  };
  Outcome outcome = Outcome::kNoSpeech;
  std::optional<Command> command;  // only for kCommand
  // The grammar decoder's best phrase ("save pose"), also when rejected; may be empty.
  std::string hypothesis;
  // The phone loop's best phone sequence (diagnostics).
  std::string phones;
  // Acoustic log-likelihood per frame (natural log) of the grammar's best path and of
  // the phone loop over the whole utterance.
  double grammar_score = 0;
  double reference_score = 0;
  // The LLR (grammar path minus phone loop, per frame) over the frames of the
  // hypothesis' words, leaving out the silence around them.
  double utterance_llr = 0;
  // The lowest per-word LLR of the hypothesis and the word it belongs to.
  double worst_word_llr = 0;
  std::string worst_word;
  // The lowest per-segment LLR of the silences and fillers of the grammar's path (0
  // when there are none).
  double silence_llr = 0;
  int frames = 0;  // 10 ms frames decoded
  // The word check (use_word_reference): the word decoder's best sentence, the
  // fraction of the command's phones its phones disagree with, the largest such
  // fraction of one command word and that word (0 / empty when the check is off or
  // there is no command hypothesis).
  std::string word_hypothesis;
  double phone_error = 0;
  double worst_word_phone_error = 0;
  std::string worst_phone_word;
  // Whether the grammar decoder's best path went through the filler branch.
  bool filler_path = false;
  // With a separate filler decoder: the command words' score minus its score over the
  // same frames, per frame (0 otherwise), and how many filler words it decoded there.
  double filler_llr = 0;
  int filler_count = 0;
  // Per frame (natural log), the best path minus the best path of another command in
  // the grammar decoder's lattice (10 when there is none), and that command's phrase.
  double nbest_margin = 0;
  std::string runner_up;
  // CPU seconds the word decoder's thread spent on this utterance (0 when off).
  double word_decoder_cpu_seconds = 0;

  bool accepted() const { return outcome == Outcome::kCommand; }
};
const char* toString(Recognition::Outcome outcome);

class Recognizer {
 public:
  // Loads the model; an error names the missing file and the package that installs it.
  static Status create(const RecognizerOptions& options, std::unique_ptr<Recognizer>* out);
  ~Recognizer();
  Recognizer(const Recognizer&) = delete;
  Recognizer& operator=(const Recognizer&) = delete;

  // Streaming: begin(), any number of feed() calls with 16 kHz mono samples (decoding
  // runs as they arrive), then end() for the decision. Not thread-safe. The first
  // utterance with speech is decoded twice (its end() takes longer): see end().
  void begin();
  void feed(const std::int16_t* samples, std::size_t count);
  Recognition end();
  // During an utterance: the command the grammar decoder's best path so far spells
  // out completely, if any (a prefix such as "release left" is none). Lets the
  // endpointer end an utterance early only when it is already a whole command.
  std::optional<Command> partialCommand();

  // One whole utterance (resampled to 16 kHz when needed).
  Recognition recognize(const AudioBuffer& audio);

  const RecognizerOptions& options() const;

 private:
  struct Impl;
  explicit Recognizer(std::unique_ptr<Impl> impl);
  Recognition decide();  // end() of one decoding pass
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::speech
