// Helpers of the speech tests: eSpeak NG speech at 16 kHz with a noise floor, streams
// of several utterances.
#pragma once

#include <gtest/gtest.h>

#include <cctype>
#include <string>
#include <string_view>
#include <vector>

#include "pbd/speech/audio.h"
#include "pbd/speech/synthesizer.h"

namespace pbd::speech::fixture {

// eSpeak's silence is exact digital zero: every test signal gets a microphone-like
// noise floor (-66 dBFS RMS, ~16 LSB) as real input would have (../shared/NOTES.md).
// Lower-case text: command phrases are upper case, eSpeak and the grammar want words.
inline std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

inline constexpr double kNoiseFloorDbfs = -66.0;

// 16 kHz `spoken` audio with `lead`/`tail` seconds of silence around it, optional white
// noise at `snr_db` (negative: none), and the noise floor.
inline AudioBuffer padded(const AudioBuffer& spoken, double snr_db, double lead, double tail, std::uint32_t seed) {
  AudioBuffer out;
  out.samples.assign(static_cast<std::size_t>(lead * kRecognizerSampleRate), 0);
  out.samples.insert(out.samples.end(), spoken.samples.begin(), spoken.samples.end());
  out.samples.resize(out.samples.size() + static_cast<std::size_t>(tail * kRecognizerSampleRate), 0);
  if (snr_db >= 0) addNoiseAtSnr(&out, snr_db, seed);
  addNoiseFloor(&out, kNoiseFloorDbfs, seed + 1000);
  return out;
}

// `text` spoken with eSpeak NG `voice` at `rate_wpm`, resampled to 16 kHz, then
// padded() as above. Fails the test (and returns empty audio) when synthesis fails.
inline AudioBuffer spokenAudio(const std::string& text, const std::string& voice = "en-us", int rate_wpm = 175,
                               double snr_db = -1, double lead = 0.4, double tail = 0.6, std::uint32_t seed = 1) {
  SynthesizerOptions options;
  options.voice = voice;
  options.rate_wpm = rate_wpm;
  AudioBuffer raw;
  const Status status = synthesize(text, options, &raw);
  EXPECT_TRUE(status.ok()) << status.message();
  if (!status.ok()) return {};
  return padded(resample(raw, kRecognizerSampleRate), snr_db, lead, tail, seed);
}

// Concatenates utterances (16 kHz).
inline AudioBuffer concat(const std::vector<AudioBuffer>& parts) {
  AudioBuffer out;
  for (const auto& p : parts) out.samples.insert(out.samples.end(), p.samples.begin(), p.samples.end());
  return out;
}

}  // namespace pbd::speech::fixture
