#include "pbd/speech/session_voice.h"

#include <utility>

namespace pbd::speech {

VoiceSessionDriver::VoiceSessionDriver(Session& session, Recognizer& recognizer, ListenerOptions options,
                                       Observer observer)
    : session_(session),
      observer_(std::move(observer)),
      listener_(recognizer, std::move(options), [this](const Utterance& u) { onUtterance(u); }) {}

void VoiceSessionDriver::onUtterance(const Utterance& u) {
  ++utterances_;
  VoiceEvent event;
  event.utterance = u;
  if (u.recognition.accepted() && u.recognition.command) {
    ++commands_;
    event.response = session_.handle(*u.recognition.command);
  }
  if (observer_) observer_(event);
}

void VoiceSessionDriver::feed(const std::int16_t* samples, std::size_t count) { listener_.feed(samples, count); }
void VoiceSessionDriver::finish() { listener_.finish(); }
Status VoiceSessionDriver::listenWav(const std::string& path) { return listener_.listenWav(path); }
Status VoiceSessionDriver::listenRaw(const std::string& path) { return listener_.listenRaw(path); }
Status VoiceSessionDriver::listenMicrophone(const std::string& device, const std::atomic<bool>& stop) {
  return listener_.listenMicrophone(device, stop);
}

}  // namespace pbd::speech
