// pbd/speech/session_voice.h -- the hook that drives a Session by voice.
//
// The paper's user speaks the commands of Table II while holding the robot's arms
// (Alexandrova et al., RSS 2014, Sec. III); `pbd serve --speech` and tests hand an
// audio stream to a VoiceSessionDriver, which cuts it into utterances (SpeechListener),
// recognizes each (Recognizer) and hands every accepted command to Session::handle --
// the same entry point the GUI's buttons and the HTTP API use. Rejected utterances
// (out of grammar, low confidence, no speech) never reach the session: they are
// reported to the observer with the reason, and nothing changes.
//
// Threading: everything runs on the thread that feeds the audio; the session's own
// locking makes it safe to call handle() from the GUI thread at the same time.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "pbd/core/session.h"
#include "pbd/core/status.h"
#include "pbd/speech/listener.h"
#include "pbd/speech/recognizer.h"

namespace pbd::speech {

// One utterance and what became of it: `response` is set when the recognizer accepted
// a command and the session answered it (the answer may itself be a refusal, e.g.
// "Cannot execute action."); empty when the utterance was rejected.
struct VoiceEvent {
  Utterance utterance;
  std::optional<Response> response;
};

class VoiceSessionDriver {
 public:
  using Observer = std::function<void(const VoiceEvent&)>;
  // `session` and `recognizer` must outlive the driver. `observer` may be empty.
  // Throws std::invalid_argument for invalid listener options (SpeechListener).
  VoiceSessionDriver(Session& session, Recognizer& recognizer, ListenerOptions options = {}, Observer observer = {});

  // The audio inputs (SpeechListener's): 16 kHz samples, a WAV file (resampled when
  // needed; a bad file is an error naming it), a raw 16 kHz stream, the microphone.
  void feed(const std::int16_t* samples, std::size_t count);
  void finish();
  Status listenWav(const std::string& path);
  Status listenRaw(const std::string& path);
  Status listenMicrophone(const std::string& device, const std::atomic<bool>& stop);

  // Counts so far: utterances heard, commands handed to the session, utterances rejected.
  int utterances() const { return utterances_; }
  int commands() const { return commands_; }
  int rejected() const { return utterances_ - commands_; }

 private:
  void onUtterance(const Utterance& u);

  Session& session_;
  Observer observer_;
  SpeechListener listener_;
  int utterances_ = 0;
  int commands_ = 0;
};

}  // namespace pbd::speech
