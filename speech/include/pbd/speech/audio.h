// pbd/speech/audio.h -- mono 16-bit audio buffers, WAV files, resampling, noise.
//
// The recognizer's acoustic model (pocketsphinx-en-us) was trained on 16 kHz, mono,
// 16-bit speech; everything that reaches it is converted to that format here first.
// WAV reading accepts what a user is likely to hand us (PCM 8/16/24/32-bit, IEEE
// float 32/64-bit, any channel count, any rate from 8 kHz up) and converts it;
// anything else is refused with a message that names the file and says why.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pbd/core/status.h"

namespace pbd::speech {

// The format the recognizer needs.
inline constexpr int kRecognizerSampleRate = 16000;

struct AudioBuffer {
  int sample_rate = kRecognizerSampleRate;  // Hz
  std::vector<std::int16_t> samples;        // mono

  double durationSeconds() const {
    return sample_rate > 0 ? static_cast<double>(samples.size()) / sample_rate : 0.0;
  }
};

// What a WAV file held before conversion (for messages and `pbd listen --json`).
struct WavInfo {
  int sample_rate = 0;
  int channels = 0;
  int bits_per_sample = 0;
  bool is_float = false;
  std::size_t frames = 0;
};

// Reads a RIFF/WAVE file and converts it to mono 16-bit at its own rate (channels are
// averaged). Refuses (with a message naming `path` and the reason) a file that is not
// RIFF/WAVE, whose header is cut short, that uses a compressed encoding (ADPCM,
// mu-law, MP3...), has no samples, or has a rate below 8 kHz (too narrow-band for the
// 16 kHz model). A data chunk shorter than its declared size is read up to its end:
// writers that stream (sox or arecord to a pipe) leave a placeholder size there.
Status readWav(const std::string& path, AudioBuffer* out, WavInfo* info = nullptr);
// As readWav, then resampled to 16 kHz when needed: what the recognizer takes.
Status readWavForRecognition(const std::string& path, AudioBuffer* out, WavInfo* info = nullptr);

// Writes a 16-bit PCM mono WAV file.
Status writeWav(const std::string& path, const AudioBuffer& audio);

// Band-limited resampling (windowed sinc) to `target_rate`; returns `audio` itself
// when the rate already matches.
AudioBuffer resample(const AudioBuffer& audio, int target_rate);

// Active speech level (dB relative to full scale 32768, RMS) over the 10 ms frames
// whose energy is within 40 dB of the loudest one: the level used for SNR, so that
// silence around an utterance does not dilute it. -inf (a very low number) when silent.
double activeLevelDbfs(const AudioBuffer& audio);

// Adds white Gaussian noise so that activeLevel(speech) - level(noise) = `snr_db`.
// Deterministic for a given `seed`.
void addNoiseAtSnr(AudioBuffer* audio, double snr_db, std::uint32_t seed);
// Adds white Gaussian noise of RMS `level_dbfs` (e.g. -66 dBFS, ~16 LSB): a noise
// floor like a real microphone's, for audio with exact digital silence (eSpeak NG).
void addNoiseFloor(AudioBuffer* audio, double level_dbfs, std::uint32_t seed);

// Sample index one past the last 10 ms frame whose energy is within `range_db` of
// the loudest frame: where the speech ends (0 when the buffer is silent).
std::size_t speechEndSample(const AudioBuffer& audio, double range_db = 40.0);

}  // namespace pbd::speech
