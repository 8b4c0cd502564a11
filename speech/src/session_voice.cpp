#include "pbd/speech/session_voice.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace pbd::speech {

Response ConfirmationDialog::reply(const Confirmation::Decision& d) {
  Response r;
  r.command = d.command;
  switch (d.kind) {
    case Confirmation::Decision::Kind::kCarryOut: r.outcome = Response::Outcome::kDone; break;
    case Confirmation::Decision::Kind::kAsk:
      r.outcome = Response::Outcome::kAsked;
      r.sentence = questionFor(d.command);
      break;
    case Confirmation::Decision::Kind::kCancel: r.outcome = Response::Outcome::kNoChange; break;
    case Confirmation::Decision::Kind::kNoQuestion: r.outcome = Response::Outcome::kRefused; break;
  }
  return r;
}

Response ConfirmationDialog::command(Command command, bool uncertain) {
  return reply(confirmation_.spoken(command, uncertain));
}
Response ConfirmationDialog::answer(Answer answer) { return reply(confirmation_.answer(answer)); }
Response ConfirmationDialog::expire() { return reply(confirmation_.expire()); }

bool VoiceDialogOptions::IsValid(std::string* error) const {
  if (!listener.IsValid(error)) return false;
  if (!(answer_timeout_seconds > 0) || !std::isfinite(answer_timeout_seconds)) {
    if (error) *error = "VoiceDialogOptions::answer_timeout_seconds must be positive";
    return false;
  }
  return true;
}

namespace {
const VoiceDialogOptions& checked(const VoiceDialogOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  return options;
}
}  // namespace

VoiceSessionDriver::VoiceSessionDriver(SpokenDialog& dialog, Recognizer& recognizer, VoiceDialogOptions options,
                                       Observer observer)
    : dialog_(dialog),
      recognizer_(recognizer),
      options_(checked(options)),
      observer_(std::move(observer)),
      listener_(recognizer, options_.listener, [this](const Utterance& u) { onUtterance(u); }) {
  listener_.setFrameCallback([this](double t, bool in_utterance) { onFrame(t, in_utterance); });
  recognizer_.expectAnswer(false);
}

VoiceSessionDriver::VoiceSessionDriver(Session& session, Recognizer& recognizer, ListenerOptions options,
                                       Observer observer)
    : own_dialog_(std::in_place, session),
      dialog_(*own_dialog_),
      recognizer_(recognizer),
      options_(checked(VoiceDialogOptions{std::move(options)})),
      observer_(std::move(observer)),
      listener_(recognizer, options_.listener, [this](const Utterance& u) { onUtterance(u); }) {
  listener_.setFrameCallback([this](double t, bool in_utterance) { onFrame(t, in_utterance); });
  recognizer_.expectAnswer(false);
}

void VoiceSessionDriver::expireQuestion() {
  VoiceEvent event;
  event.expired = true;
  event.response = dialog_.expire();
  recognizer_.expectAnswer(false);
  if (observer_) observer_(event);
}

// After every turn: listen for an answer exactly while a question is pending, and give
// a new question its deadline.
void VoiceSessionDriver::afterTurn(double end_seconds) {
  const bool pending = dialog_.questionPending();
  if (pending && !recognizer_.answerExpected()) question_deadline_ = end_seconds + options_.answer_timeout_seconds;
  recognizer_.expectAnswer(pending);
}

void VoiceSessionDriver::onFrame(double stream_seconds, bool in_utterance) {
  // An answer that began before the deadline is still heard out.
  if (!in_utterance && recognizer_.answerExpected() && stream_seconds > question_deadline_) expireQuestion();
}

void VoiceSessionDriver::onUtterance(const Utterance& u) {
  ++utterances_;
  VoiceEvent event;
  event.utterance = u;
  const Recognition& r = u.recognition;
  if (r.outcome == Recognition::Outcome::kAnswer && r.answer) {
    ++commands_;
    event.response = dialog_.answer(*r.answer);
    recognizer_.expectAnswer(false);  // a new question (none here) would set it again
  } else if (r.accepted() && r.command) {
    ++commands_;
    // A command instead of an answer replaces the question (Confirmation::spoken).
    recognizer_.expectAnswer(false);
    event.response = dialog_.command(*r.command, r.uncertain);
  }
  afterTurn(u.end_seconds);
  if (observer_) observer_(event);
}

void VoiceSessionDriver::feed(const std::int16_t* samples, std::size_t count) { listener_.feed(samples, count); }

void VoiceSessionDriver::finish() {
  listener_.finish();
  if (recognizer_.answerExpected()) expireQuestion();
}

Status VoiceSessionDriver::listenWav(const std::string& path) {
  Status s = listener_.listenWav(path);
  if (recognizer_.answerExpected()) expireQuestion();
  return s;
}

Status VoiceSessionDriver::listenRaw(const std::string& path) {
  Status s = listener_.listenRaw(path);
  if (recognizer_.answerExpected()) expireQuestion();
  return s;
}

Status VoiceSessionDriver::listenMicrophone(const std::string& device, const std::atomic<bool>& stop) {
  Status s = listener_.listenMicrophone(device, stop);
  if (recognizer_.answerExpected()) expireQuestion();
  return s;
}

}  // namespace pbd::speech
