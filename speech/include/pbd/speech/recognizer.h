// pbd/speech/recognizer.h -- spoken command recognition restricted to the command set.
//
// Two Pocketsphinx decoders hear every utterance:
// - the grammar decoder, restricted by a JSGF grammar built from core's command list
//   (grammar.h), gives the best command and its acoustic score;
// - a phone-loop decoder (Pocketsphinx's "allphone" search with the model's phone
//   bigram) gives the best unconstrained phone sequence: a reference score for "any
//   speech at all".
// Other rejection features were measured and dropped (a general-English word decoder,
// a garbage loop of frequent words, a triphone phone loop, an N-best margin, phone
// agreement, duration per phone): speech/README.md has their numbers.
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
#include "pbd/core/confirmation.h"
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
  // The same for YES or NO while a question is pending (Recognizer::expectAnswer). Not
  // the one-word threshold: that one is strict so that other speech is not taken for UNDO
  // at any time, while an answer is only heard in the seconds after a question about a
  // command already heard. On the built voices' tuning speaker (flite slt) at 20 dB SNR,
  // "yes" after "execute action" scored -0.5 to -2.5: the one-word -1.8 rejected 4 of 8
  // (speech/README.md). Default -3.4 (min_utterance_llr's).
  double min_answer_llr = -3.4;
  // Each word of the best command: below this the utterance is low confidence (one
  // word of it was not said). Default -3.4: chosen on the tuning split of
  // `pbd bench speech` (speech/README.md, "Rejection calibrated on voices built from
  // real speakers"): of the thresholds that keep >= 98% of the built voices' tuning
  // commands (flite slt, rms), the one with the fewest non-commands accepted over all
  // tuning non-commands (eSpeak NG en-us, en-gb and flite slt, rms; the first list and
  // the first random-word list), then the most eSpeak tuning commands kept, then the
  // most lenient. The earlier -5.2, chosen
  // on eSpeak commands, let 16 of those 480 non-commands through, -3.4 lets 2; eSpeak
  // NG's formant speech fits the model worse than a person's and loses commands to it
  // (en-gb most).
  double min_word_llr = -3.4;
  // Each silence of the best path: below this the grammar path has explained speech
  // as silence (out of grammar). Default -3.6.
  double min_silence_llr = -3.6;
  // Utterances shorter than this (s) are "no speech" (a click, a cough). Default 0.2.
  double min_speech_seconds = 0.2;
  // A command accepted with a margin (Recognition::margin) below this is uncertain: the
  // dialog asks it back (core/confirmation.h). 0 = never uncertain. Chosen on the eSpeak
  // tuning split of `pbd bench speech` at 175 wpm (speech/README.md): 7 of its 74
  // accepted commands lie below 0.5 and are asked back. Default 0.5.
  double min_certain_margin = 0.5;

  bool IsValid(std::string* error) const;
};

struct Recognition {
  enum class Outcome {
    kCommand,        // `command` is set
    kOutOfGrammar,   // the grammar cannot explain the utterance
    kLowConfidence,  // it nearly can, but some word of the best command fits badly
    kNoSpeech,       // nothing (or too little) was heard
    kAnswer,         // YES or NO (only while an answer is expected): `answer` is set
  };
  Outcome outcome = Outcome::kNoSpeech;
  std::optional<Command> command;  // only for kCommand
  std::optional<Answer> answer;    // only for kAnswer
  // For kCommand and kAnswer: how far the ratios lie above their rejection thresholds,
  // the smallest of (utterance_llr - its threshold, worst_word_llr - min_word_llr,
  // silence_llr - min_silence_llr), per frame (natural log); and whether it is below
  // RecognizerOptions::min_certain_margin.
  double margin = 0;
  bool uncertain = false;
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
  // Between utterances: audio the endpointer took for no speech (the room). Only the
  // front ends hear it: their noise estimate (sphinxbase's spectral subtraction,
  // -remove_noise, fe_noise.c) follows the room as a microphone that has been open for
  // a while would, instead of learning it from the few frames of pre-roll before each
  // utterance. Nothing is decoded and the cepstral mean is not touched. Ignored during
  // an utterance.
  void hearBackground(const std::int16_t* samples, std::size_t count);
  // During an utterance: whether the grammar decoder's best path so far spells out a
  // whole command (a prefix such as "release left" is none) or, while an answer is
  // expected, YES or NO. Lets the endpointer end an utterance early only then.
  bool partialComplete();

  // Whether YES and NO are in the grammar (besides the commands): on while the dialog
  // waits for the answer to a question (core/confirmation.h), off otherwise, so that
  // a stray "no" is never heard when nothing was asked. Between utterances only (an
  // utterance in progress is decoded with the grammar it began with). Default off.
  void expectAnswer(bool expect);
  bool answerExpected() const;

  // Forgets the channel: the cepstral mean and the front end's noise estimate go back to
  // what create() left, and the next utterance with speech is decoded twice again (see
  // end()), as on a new recognizer. Between utterances those carry over (a person at one
  // microphone); a caller that wants each recording decided on its own, whatever was
  // heard before, calls this first. Ends an utterance in progress without a decision.
  // The grammar (expectAnswer()) is kept.
  void reset();

  // What the channel carries from utterance to utterance (both decoders' cepstral means,
  // and whether the first utterance was heard), to start later utterances from the same
  // point: setChannel() is reset() and then the saved means. `pbd bench speech` saves it
  // after one utterance of a voice and condition and starts each of their trials from
  // it, so no trial depends on which trials ran before it or on which thread.
  struct Channel;
  std::shared_ptr<const Channel> channel() const;
  void setChannel(const Channel& channel);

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
