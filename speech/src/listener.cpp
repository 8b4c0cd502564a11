#include "pbd/speech/listener.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "pbd/speech/audio_device.h"

namespace pbd::speech {
namespace {

constexpr std::size_t kFrame = kRecognizerSampleRate / 100;  // 10 ms

double frameDb(const std::int16_t* frame) {
  double sum = 0;
  for (std::size_t i = 0; i < kFrame; ++i) sum += static_cast<double>(frame[i]) * frame[i];
  // Floor at 1 LSB^2: exact digital silence would otherwise be -inf dB.
  return 10.0 * std::log10(std::max(1.0, sum / kFrame));
}

}  // namespace

bool ListenerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(onset_db > 0)) return fail("ListenerOptions::onset_db must be > 0");
  if (!(offset_db > 0 && offset_db <= onset_db)) return fail("ListenerOptions::offset_db must be in (0, onset_db]");
  if (onset_frames < 1) return fail("ListenerOptions::onset_frames must be >= 1");
  if (!(hangover_seconds >= 0.01)) return fail("ListenerOptions::hangover_seconds must be >= 0.01");
  if (!(incomplete_hangover_seconds >= hangover_seconds))
    return fail("ListenerOptions::incomplete_hangover_seconds must be >= hangover_seconds");
  if (!(preroll_seconds >= 0)) return fail("ListenerOptions::preroll_seconds must be >= 0");
  if (!(max_utterance_seconds > hangover_seconds)) return fail("ListenerOptions::max_utterance_seconds is too small");
  return true;
}

SpeechListener::SpeechListener(Recognizer& recognizer, ListenerOptions options, Callback callback)
    : recognizer_(recognizer), options_(options), callback_(std::move(callback)) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument(error);
}

double SpeechListener::streamSeconds() const {
  return static_cast<double>(samples_fed_) / kRecognizerSampleRate;
}

void SpeechListener::feed(const std::int16_t* samples, std::size_t count) {
  samples_fed_ += count;
  std::size_t i = 0;
  if (!pending_.empty()) {
    while (i < count && pending_.size() < kFrame) pending_.push_back(samples[i++]);
    if (pending_.size() < kFrame) return;
    step(pending_.data());
    pending_.clear();
  }
  for (; i + kFrame <= count; i += kFrame) step(samples + i);
  pending_.assign(samples + i, samples + count);
}

void SpeechListener::step(const std::int16_t* frame) {
  processFrame(frame);
  if (frame_callback_) frame_callback_(frames_seen_ / 100.0, in_speech_);
}

void SpeechListener::processFrame(const std::int16_t* frame) {
  const std::size_t index = frames_seen_++;
  const double db = frameDb(frame);
  if (!noise_initialized_) {
    noise_db_ = db;
    noise_initialized_ = true;
  }

  if (!in_speech_) {
    // Noise floor: follows drops at once-ish and rises slowly, so a loud onset is not
    // absorbed into it before it counts as speech.
    noise_db_ += (db < noise_db_ ? 0.3 : 0.02) * (db - noise_db_);
    preroll_.emplace_back(frame, frame + kFrame);
    const std::size_t max_preroll =
        static_cast<std::size_t>(std::lround(options_.preroll_seconds * 100)) + static_cast<std::size_t>(options_.onset_frames);
    while (preroll_.size() > max_preroll) {
      if (options_.hear_background) recognizer_.hearBackground(preroll_.front().data(), kFrame);
      preroll_.pop_front();
    }
    loud_run_ = db > noise_db_ + options_.onset_db ? loud_run_ + 1 : 0;
    if (loud_run_ >= options_.onset_frames) {
      in_speech_ = true;
      quiet_run_ = 0;
      last_speech_frame_ = index;
      utterance_start_frame_ = index + 1 - preroll_.size();
      recognizer_.begin();
      for (const auto& f : preroll_) recognizer_.feed(f.data(), f.size());
      preroll_.clear();
    }
    return;
  }

  recognizer_.feed(frame, kFrame);
  if (db > noise_db_ + options_.offset_db) {
    quiet_run_ = 0;
    last_speech_frame_ = index;
  } else {
    ++quiet_run_;
  }
  const double length = (index + 1 - utterance_start_frame_) / 100.0;
  const int short_hangover = static_cast<int>(std::lround(options_.hangover_seconds * 100));
  const int long_hangover = static_cast<int>(std::lround(options_.incomplete_hangover_seconds * 100));
  // Grammar-aware endpointing: after a short pause, end only if what was heard so far
  // already is a whole command; otherwise wait longer for the rest of it.
  bool end = length >= options_.max_utterance_seconds || quiet_run_ >= long_hangover;
  if (!end && quiet_run_ >= short_hangover && !complete_checked_) {
    complete_checked_ = true;
    end = recognizer_.partialComplete();
  }
  if (quiet_run_ == 0) complete_checked_ = false;
  if (end) endUtterance((index + 1) / 100.0);
}

void SpeechListener::endUtterance(double end_seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  Utterance u;
  u.recognition = recognizer_.end();
  u.decide_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  u.start_seconds = utterance_start_frame_ / 100.0;
  u.speech_end_seconds = (last_speech_frame_ + 1) / 100.0;
  u.end_seconds = end_seconds;
  in_speech_ = false;
  complete_checked_ = false;
  loud_run_ = 0;
  quiet_run_ = 0;
  if (callback_) callback_(u);
}

void SpeechListener::finish() {
  if (!pending_.empty()) {
    pending_.resize(kFrame, 0);
    processFrame(pending_.data());
    pending_.clear();
  }
  if (in_speech_) endUtterance(frames_seen_ / 100.0);
}

Status SpeechListener::listenWav(const std::string& path) {
  AudioBuffer audio;
  Status status = readWavForRecognition(path, &audio);
  if (!status.ok()) return status;
  for (std::size_t i = 0; i < audio.samples.size(); i += kFrame)
    feed(audio.samples.data() + i, std::min(kFrame, audio.samples.size() - i));
  finish();
  return Status::Ok();
}

Status SpeechListener::listenRaw(const std::string& path) {
  FILE* f = path == "-" ? stdin : std::fopen(path.c_str(), "rb");
  if (!f) return Status::Error("cannot open raw audio stream '" + path + "'");
  std::int16_t buffer[kFrame];
  std::size_t n;
  // Raw streams are taken as 16 kHz mono S16_LE (there is no header to check): the
  // host byte order is little endian on every machine pbd targets.
  while ((n = std::fread(buffer, sizeof(std::int16_t), kFrame, f)) > 0) feed(buffer, n);
  const bool failed = std::ferror(f) != 0;
  if (f != stdin) std::fclose(f);
  finish();
  if (failed) return Status::Error("error while reading raw audio stream '" + path + "'");
  return Status::Ok();
}

Status SpeechListener::listenMicrophone(const std::string& device, const std::atomic<bool>& stop) {
  std::unique_ptr<Microphone> mic;
  Status status = Microphone::open(device, &mic);
  if (!status.ok()) return status;
  std::int16_t buffer[kFrame * 2];  // 20 ms reads
  while (!stop.load()) {
    status = mic->read(buffer, kFrame * 2);
    if (!status.ok()) {
      finish();
      return status;
    }
    feed(buffer, kFrame * 2);
  }
  finish();
  return Status::Ok();
}

}  // namespace pbd::speech
