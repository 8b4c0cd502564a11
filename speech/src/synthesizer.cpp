#include "pbd/speech/synthesizer.h"

#include <espeak-ng/speak_lib.h>

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "pbd/speech/audio_device.h"

namespace pbd::speech {
namespace {

// eSpeak NG keeps one global synthesizer; this lock serializes every use of it.
std::mutex& espeakMutex() {
  static std::mutex m;
  return m;
}
// The buffer the synthesis callback appends to (only touched under espeakMutex()).
std::vector<std::int16_t>* g_sink = nullptr;
bool g_initialized = false;
std::string g_data_path;
int g_sample_rate = 0;

int onSynth(short* wav, int count, espeak_EVENT* /*events*/) {
  if (wav && count > 0 && g_sink) g_sink->insert(g_sink->end(), wav, wav + count);
  return 0;  // 0: continue
}

Status ensureInitialized(const std::string& data_path) {
  if (g_initialized && data_path == g_data_path) return Status::Ok();
  if (g_initialized) espeak_Terminate();
  g_initialized = false;
  // espeakINITIALIZE_DONT_EXIT: without it eSpeak calls exit() when its data is missing.
  const int rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, data_path.empty() ? nullptr : data_path.c_str(),
                                     espeakINITIALIZE_DONT_EXIT);
  if (rate <= 0)
    return Status::Error("text to speech: eSpeak NG could not load its data" +
                         (data_path.empty() ? std::string(" from the default location")
                                            : " from '" + data_path + "'") +
                         "; it is installed by the Debian package espeak-ng-data (apt-get install espeak-ng-data)");
  espeak_SetSynthCallback(onSynth);
  g_initialized = true;
  g_data_path = data_path;
  g_sample_rate = rate;
  return Status::Ok();
}

// Selects `voice` ("en-us", "en-gb+m3", "gmw/en"). espeak_SetVoiceByName matches
// voice names and file identifiers, but not every language tag ("en-gb" is the
// language of the voice named "English_(Great_Britain)"): fall back to the voice for
// that language, keeping the "+variant".
bool selectVoice(const std::string& voice) {
  if (espeak_SetVoiceByName(voice.c_str()) == EE_OK) return true;
  const auto plus = voice.find('+');
  const std::string language = voice.substr(0, plus);
  espeak_VOICE wanted{};
  wanted.languages = language.c_str();
  if (espeak_SetVoiceByProperties(&wanted) != EE_OK) return false;
  const espeak_VOICE* chosen = espeak_GetCurrentVoice();
  // SetVoiceByProperties picks the closest voice, possibly of another language.
  if (!chosen || !chosen->languages) return false;
  const char* chosen_language = chosen->languages;
  if (static_cast<unsigned char>(*chosen_language) < 32) ++chosen_language;  // the priority byte
  if (std::string(chosen_language).rfind(language, 0) != 0) return false;
  if (plus == std::string::npos) return true;
  const std::string with_variant = std::string(chosen->identifier) + voice.substr(plus);
  return espeak_SetVoiceByName(with_variant.c_str()) == EE_OK;
}

}  // namespace

bool SynthesizerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (voice.empty()) return fail("SynthesizerOptions::voice is empty");
  if (rate_wpm < espeakRATE_MINIMUM || rate_wpm > espeakRATE_MAXIMUM)
    return fail("SynthesizerOptions::rate_wpm " + std::to_string(rate_wpm) + " is outside 80..450");
  if (pitch < 0 || pitch > 100) return fail("SynthesizerOptions::pitch must be in 0..100");
  if (volume < 0 || volume > 200) return fail("SynthesizerOptions::volume must be in 0..200");
  return true;
}

Status synthesize(const std::string& text, const SynthesizerOptions& options, AudioBuffer* out) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error(error);
  std::lock_guard<std::mutex> lock(espeakMutex());
  Status status = ensureInitialized(options.data_path);
  if (!status.ok()) return status;
  if (!selectVoice(options.voice))
    return Status::Error("text to speech: unknown eSpeak NG voice '" + options.voice +
                         "' (`espeak-ng --voices=en` lists the installed ones; e.g. en-us, en-gb, en-us+f3)");
  espeak_SetParameter(espeakRATE, options.rate_wpm, 0);
  espeak_SetParameter(espeakPITCH, options.pitch, 0);
  espeak_SetParameter(espeakVOLUME, options.volume, 0);
  std::vector<std::int16_t> samples;
  g_sink = &samples;
  const espeak_ERROR rc = espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr,
                                       nullptr);
  espeak_Synchronize();
  g_sink = nullptr;
  if (rc != EE_OK) return Status::Error("text to speech: eSpeak NG failed to synthesize \"" + text + "\"");
  out->sample_rate = g_sample_rate;
  out->samples = std::move(samples);
  return Status::Ok();
}

struct SpeakerVoice::Impl {
  SynthesizerOptions synth;
  VoiceOutput output;
  mutable std::mutex mutex;
  std::condition_variable cv;
  std::deque<std::string> queue;
  bool busy = false;
  bool quit = false;
  std::string last_error;
  AudioBuffer written;  // everything written to the WAV file so far
  std::thread player;

  void setError(const std::string& e) {
    std::lock_guard<std::mutex> lock(mutex);
    last_error = e;
  }

  // Synthesizes and delivers one sentence (called without `mutex` held).
  void deliver(const std::string& sentence) {
    AudioBuffer audio;
    Status status = synthesize(sentence, synth, &audio);
    if (!status.ok()) return setError(status.message());
    if (output.wav_path.empty()) {
      status = playAudio(audio, output.device);
      if (!status.ok()) setError(status.message());
      return;
    }
    const AudioBuffer pcm = resample(audio, kRecognizerSampleRate);
    if (!written.samples.empty())
      written.samples.insert(written.samples.end(), static_cast<std::size_t>(output.gap_seconds * kRecognizerSampleRate),
                             0);
    written.samples.insert(written.samples.end(), pcm.samples.begin(), pcm.samples.end());
    status = writeWav(output.wav_path, written);
    if (!status.ok()) setError(status.message());
  }

  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      cv.wait(lock, [&] { return quit || !queue.empty(); });
      if (queue.empty()) return;  // quit, and everything was played
      std::string sentence = std::move(queue.front());
      queue.pop_front();
      busy = true;
      lock.unlock();
      deliver(sentence);
      lock.lock();
      busy = false;
      cv.notify_all();
    }
  }
};

SpeakerVoice::SpeakerVoice(SynthesizerOptions synth, VoiceOutput output) : impl_(std::make_unique<Impl>()) {
  impl_->synth = std::move(synth);
  impl_->output = std::move(output);
  impl_->written.sample_rate = kRecognizerSampleRate;
  if (impl_->output.wav_path.empty()) impl_->player = std::thread([this] { impl_->run(); });
}

SpeakerVoice::~SpeakerVoice() {
  if (impl_->player.joinable()) {
    {
      std::lock_guard<std::mutex> lock(impl_->mutex);
      impl_->quit = true;
    }
    impl_->cv.notify_all();
    impl_->player.join();
  }
}

void SpeakerVoice::say(const std::string& sentence) {
  if (sentence.empty()) return;
  if (!impl_->player.joinable()) {
    // WAV output: synchronous, so the file is complete when say() returns.
    impl_->deliver(sentence);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->queue.push_back(sentence);
  }
  impl_->cv.notify_all();
}

void SpeakerVoice::flush() {
  if (!impl_->player.joinable()) return;
  std::unique_lock<std::mutex> lock(impl_->mutex);
  impl_->cv.wait(lock, [&] { return impl_->queue.empty() && !impl_->busy; });
}

std::string SpeakerVoice::lastError() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->last_error;
}

}  // namespace pbd::speech
