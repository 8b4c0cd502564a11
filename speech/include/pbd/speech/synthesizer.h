// pbd/speech/synthesizer.h -- text to speech with eSpeak NG, and the robot's Voice.
//
// The robot answers aloud (paper Sec. III-B: "Created action 3.", "Starting
// execution."). eSpeak NG is a formant synthesizer: small, offline, in Debian, and
// deterministic, which also makes it the source of the recognition tests' speech.
#pragma once

#include <memory>
#include <string>

#include "pbd/core/robot.h"
#include "pbd/core/status.h"
#include "pbd/speech/audio.h"

namespace pbd::speech {

struct SynthesizerOptions {
  // An eSpeak NG voice name, optionally with a variant: "en-us", "en-gb", "en-us+f3".
  // Default "en-us". `espeak-ng --voices=en` lists them.
  std::string voice = "en-us";
  // Speaking rate in words per minute, 80..450. Default 175 (eSpeak's normal rate).
  int rate_wpm = 175;
  // Base pitch 0..100. Default 50.
  int pitch = 50;
  // Amplitude 0..200. Default 100.
  int volume = 100;
  // The eSpeak NG data directory; empty: the library's default (package espeak-ng-data).
  std::string data_path;

  bool IsValid(std::string* error) const;
};

// Synthesizes `text` (UTF-8) at eSpeak's own rate (22050 Hz), mono 16-bit. eSpeak NG
// has one global state: calls are serialized by a process-wide lock. Errors name the
// voice or the data path and the package to install.
Status synthesize(const std::string& text, const SynthesizerOptions& options, AudioBuffer* out);

// Where a SpeakerVoice's speech goes.
struct VoiceOutput {
  // Empty: play on the ALSA device `device`. Otherwise append every sentence to this
  // WAV file (16 kHz mono, rewritten after each sentence), with `gap_seconds` of
  // silence between sentences.
  std::string wav_path;
  // The ALSA playback device. Default "default".
  std::string device = "default";
  double gap_seconds = 0.3;
};

// The robot's voice (core/robot.h): synthesizes each answer and plays it (on a
// background thread, so say() returns at once and the session is never held up by the
// sound card) or writes it to a WAV file (synchronously). Failures are not thrown
// (the session must go on without sound); lastError() tells.
class SpeakerVoice : public Voice {
 public:
  SpeakerVoice(SynthesizerOptions synth, VoiceOutput output);
  ~SpeakerVoice() override;
  SpeakerVoice(const SpeakerVoice&) = delete;
  SpeakerVoice& operator=(const SpeakerVoice&) = delete;

  void say(const std::string& sentence) override;
  // Blocks until everything said so far has been played or written.
  void flush();
  // The last failure (empty when none).
  std::string lastError() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::speech
