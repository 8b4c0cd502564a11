// pbd/speech/listener.h -- from an audio stream to commands.
//
// A SpeechListener cuts a continuous 16 kHz stream (a microphone, a WAV file, a raw
// stream) into utterances with an energy endpointer, decodes each one while it is
// being spoken (the recognizer is fed frame by frame, so little work is left when it
// ends) and hands every decision to a callback. `pbd serve --speech` wires the
// callback to Session::handle; rejected utterances are reported, never acted upon.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "pbd/core/status.h"
#include "pbd/speech/recognizer.h"

namespace pbd::speech {

struct ListenerOptions {
  // Endpointer on 10 ms frames: speech starts when `onset_frames` consecutive frames
  // are `onset_db` above the tracked noise floor, and continues while frames stay
  // `offset_db` above it (hysteresis: weak consonants inside a word do not end it;
  // 3 dB is still ~6 standard deviations above the frame energy of white noise).
  // Defaults 12 dB, 3 frames, 3 dB.
  double onset_db = 12.0;
  int onset_frames = 3;
  double offset_db = 3.0;
  // Silence that ends an utterance whose best decoding so far is a whole command,
  // seconds. It bounds the latency from the end of speech to the command from below.
  // Default 0.2 s.
  double hangover_seconds = 0.2;
  // Silence that ends any other utterance (a pause inside a command: "release left
  // ... arm", or speech that is no command). Default 0.6 s.
  double incomplete_hangover_seconds = 0.6;
  // Audio before the onset handed to the recognizer too (the onset is detected on
  // the first loud frames, after a word's quieter start). Default 0.25 s.
  double preroll_seconds = 0.25;
  // An utterance is ended (and decided) after this long in any case. Default 6 s.
  double max_utterance_seconds = 6.0;
  // Hand the audio between utterances (what leaves the pre-roll unheard) to the
  // recognizer's front end (Recognizer::hearBackground()), so that its noise estimate
  // follows the room while nobody speaks, as a microphone that has been open for a while.
  // Default on (speech/README.md, "The room before the first word").
  bool hear_background = true;

  bool IsValid(std::string* error) const;
};

struct Utterance {
  Recognition recognition;
  // Stream times (seconds from the first sample fed): the first sample handed to the
  // recognizer, the end of the last frame judged speech, and the point at which the
  // endpointer ended the utterance (speech_end + a hangover, or the end of the stream).
  double start_seconds = 0;
  double speech_end_seconds = 0;
  double end_seconds = 0;
  // Wall-clock seconds spent deciding after the endpoint (the recognizer's end()).
  double decide_seconds = 0;
};

class SpeechListener {
 public:
  using Callback = std::function<void(const Utterance&)>;
  // `recognizer` must outlive the listener. Throws std::invalid_argument for
  // invalid options.
  SpeechListener(Recognizer& recognizer, ListenerOptions options, Callback callback);

  // Feeds 16 kHz mono samples; the callback runs (on this thread) for every utterance
  // that ends within them.
  void feed(const std::int16_t* samples, std::size_t count);
  // Ends the utterance in progress, if any (end of the stream).
  void finish();

  // Reads a WAV file (resampled to 16 kHz when needed) and feeds it all, then finish().
  Status listenWav(const std::string& path);
  // Feeds a raw stream of 16 kHz mono 16-bit little-endian samples ("-" = stdin)
  // until its end, then finish().
  Status listenRaw(const std::string& path);
  // Captures from the ALSA device until `stop` becomes true.
  Status listenMicrophone(const std::string& device, const std::atomic<bool>& stop);

  // Called after every 10 ms frame with the stream time at its end and whether an
  // utterance is in progress (between utterances the recognizer may be reconfigured:
  // Recognizer::expectAnswer). VoiceSessionDriver times its questions out with it.
  void setFrameCallback(std::function<void(double stream_seconds, bool in_utterance)> callback) {
    frame_callback_ = std::move(callback);
  }

  // Seconds of audio fed so far.
  double streamSeconds() const;

 private:
  void step(const std::int16_t* frame);  // processFrame, then the frame callback
  void processFrame(const std::int16_t* frame);
  void endUtterance(double end_seconds);

  Recognizer& recognizer_;
  ListenerOptions options_;
  Callback callback_;
  std::function<void(double, bool)> frame_callback_;
  std::vector<std::int16_t> pending_;         // samples of an incomplete frame
  std::deque<std::vector<std::int16_t>> preroll_;  // recent non-speech frames
  std::size_t frames_seen_ = 0;
  std::size_t samples_fed_ = 0;
  double noise_db_ = 0;
  bool noise_initialized_ = false;
  bool in_speech_ = false;
  int loud_run_ = 0;
  int quiet_run_ = 0;
  bool complete_checked_ = false;  // the short hangover's check was done for this pause
  std::size_t utterance_start_frame_ = 0;
  std::size_t last_speech_frame_ = 0;
};

}  // namespace pbd::speech
