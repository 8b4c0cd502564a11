// WAV reading (formats, conversion, refusals), resampling, noise at a given SNR.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "pbd/speech/audio.h"
#include "util/test_util.h"

namespace pbd::speech {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;

void put16(std::string* s, std::uint16_t v) {
  s->push_back(static_cast<char>(v & 0xff));
  s->push_back(static_cast<char>(v >> 8));
}
void put32(std::string* s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

// A WAV file with an arbitrary header and data, written byte by byte.
std::string wavBytes(int format, int channels, int rate, int bits, const std::string& data, bool extra_chunk = false) {
  std::string s = "RIFF";
  put32(&s, 0);  // patched below
  s += "WAVE";
  if (extra_chunk) {  // a LIST chunk of odd size before fmt: must be skipped (with its pad byte)
    s += "LIST";
    put32(&s, 3);
    s += "abc";
    s.push_back('\0');
  }
  s += "fmt ";
  put32(&s, 16);
  put16(&s, static_cast<std::uint16_t>(format));
  put16(&s, static_cast<std::uint16_t>(channels));
  put32(&s, static_cast<std::uint32_t>(rate));
  put32(&s, static_cast<std::uint32_t>(rate * channels * bits / 8));
  put16(&s, static_cast<std::uint16_t>(channels * bits / 8));
  put16(&s, static_cast<std::uint16_t>(bits));
  s += "data";
  put32(&s, static_cast<std::uint32_t>(data.size()));
  s += data;
  const std::uint32_t riff = static_cast<std::uint32_t>(s.size() - 8);
  for (int i = 0; i < 4; ++i) s[4 + i] = static_cast<char>((riff >> (8 * i)) & 0xff);
  return s;
}

double rms(const AudioBuffer& a) {
  double sum = 0;
  for (auto v : a.samples) sum += static_cast<double>(v) * v;
  return std::sqrt(sum / a.samples.size());
}

AudioBuffer sine(int rate, double freq, double seconds, double amplitude) {
  AudioBuffer a;
  a.sample_rate = rate;
  const auto n = static_cast<std::size_t>(seconds * rate);
  for (std::size_t i = 0; i < n; ++i)
    a.samples.push_back(static_cast<std::int16_t>(std::lround(amplitude * std::sin(2 * kPi * freq * i / rate))));
  return a;
}

// Amplitude of `freq` in `a` (a single-bin DFT).
double toneAmplitude(const AudioBuffer& a, double freq) {
  double re = 0, im = 0;
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    re += a.samples[i] * std::cos(2 * kPi * freq * i / a.sample_rate);
    im += a.samples[i] * std::sin(2 * kPi * freq * i / a.sample_rate);
  }
  return 2 * std::hypot(re, im) / a.samples.size();
}

TEST(Wav, RoundTripsSixteenBitMono) {
  test::TempDir dir;
  AudioBuffer a = sine(16000, 440, 0.5, 8000);
  ASSERT_THAT(writeWav(dir.file("a.wav"), a), IsOk());
  AudioBuffer b;
  WavInfo info;
  ASSERT_THAT(readWav(dir.file("a.wav"), &b, &info), IsOk());
  EXPECT_EQ(b.sample_rate, 16000);
  EXPECT_EQ(b.samples, a.samples);
  EXPECT_EQ(info.channels, 1);
  EXPECT_EQ(info.bits_per_sample, 16);
  EXPECT_EQ(info.frames, a.samples.size());
}

TEST(Wav, ConvertsStereoEightTwentyFourBitAndFloat) {
  test::TempDir dir;
  // Stereo 16-bit: (1000, 3000) averages to 2000.
  std::string d16;
  for (int i = 0; i < 100; ++i) {
    put16(&d16, 1000);
    put16(&d16, 3000);
  }
  test::writeFile(dir.file("s16.wav"), wavBytes(1, 2, 22050, 16, d16, /*extra_chunk=*/true));
  AudioBuffer a;
  ASSERT_THAT(readWav(dir.file("s16.wav"), &a), IsOk());
  EXPECT_EQ(a.sample_rate, 22050);
  ASSERT_EQ(a.samples.size(), 100u);
  EXPECT_EQ(a.samples[0], 2000);

  // 8-bit unsigned: 192 is +0.5 of full scale.
  test::writeFile(dir.file("u8.wav"), wavBytes(1, 1, 8000, 8, std::string(50, static_cast<char>(192))));
  ASSERT_THAT(readWav(dir.file("u8.wav"), &a), IsOk());
  EXPECT_EQ(a.samples[0], 16384);

  // 24-bit: 0x400000 is +0.5.
  std::string d24;
  for (int i = 0; i < 10; ++i) d24 += std::string("\x00\x00\x40", 3);
  test::writeFile(dir.file("s24.wav"), wavBytes(1, 1, 48000, 24, d24));
  ASSERT_THAT(readWav(dir.file("s24.wav"), &a), IsOk());
  EXPECT_EQ(a.samples[0], 16384);

  // 32-bit float: -0.25.
  std::string df;
  const float f = -0.25f;
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  for (int i = 0; i < 10; ++i) put32(&df, u);
  test::writeFile(dir.file("f32.wav"), wavBytes(3, 1, 44100, 32, df));
  WavInfo info;
  ASSERT_THAT(readWav(dir.file("f32.wav"), &a, &info), IsOk());
  EXPECT_TRUE(info.is_float);
  EXPECT_EQ(a.samples[0], -8192);
}

TEST(Wav, RefusesWhatItCannotReadWithAClearMessage) {
  test::TempDir dir;
  AudioBuffer a;
  EXPECT_THAT(readWav(dir.file("missing.wav"), &a), IsErrorWith(HasSubstr("cannot open")));

  test::writeFile(dir.file("text.wav"), "hello, this is not audio at all");
  EXPECT_THAT(readWav(dir.file("text.wav"), &a), IsErrorWith(HasSubstr("not a RIFF/WAVE file")));

  test::writeFile(dir.file("ulaw.wav"), wavBytes(7, 1, 8000, 8, std::string(100, 'x')));
  EXPECT_THAT(readWav(dir.file("ulaw.wav"), &a), IsErrorWith(AllOf(HasSubstr("mu-law"), HasSubstr("sox"))));

  test::writeFile(dir.file("low.wav"), wavBytes(1, 1, 4000, 16, std::string(100, '\0')));
  EXPECT_THAT(readWav(dir.file("low.wav"), &a), IsErrorWith(HasSubstr("4000 Hz is too low")));

  test::writeFile(dir.file("empty.wav"), wavBytes(1, 1, 16000, 16, ""));
  EXPECT_THAT(readWav(dir.file("empty.wav"), &a), IsErrorWith(HasSubstr("no samples")));

  test::writeFile(dir.file("b12.wav"), wavBytes(1, 1, 16000, 12, std::string(100, '\0')));
  EXPECT_THAT(readWav(dir.file("b12.wav"), &a), IsErrorWith(HasSubstr("12 bits")));

  // Found by tests/fuzz/fuzz_wav (UBSan): a rate field above INT_MAX turned negative and
  // the resampler converted a negative length. The fuzzer's header: 0xffffe540 Hz.
  test::writeFile(dir.file("huge_rate.wav"),
                  wavBytes(1, 2, static_cast<int>(0xffffe540u), 16, std::string(256, '\x11')));
  EXPECT_THAT(readWav(dir.file("huge_rate.wav"), &a), IsErrorWith(HasSubstr("is not an audio rate (at most 768000 Hz)")));
  EXPECT_THAT(readWavForRecognition(dir.file("huge_rate.wav"), &a), IsErrorWith(HasSubstr("not an audio rate")));

  const std::string full = wavBytes(1, 1, 16000, 16, std::string(100, '\0'));
  test::writeFile(dir.file("cut.wav"), full.substr(0, 20));
  EXPECT_THAT(readWav(dir.file("cut.wav"), &a), IsErrorWith(HasSubstr("truncated")));
}

TEST(Wav, ReadsAStreamedFileWhoseDataSizeIsAPlaceholder) {
  test::TempDir dir;
  std::string bytes = wavBytes(1, 1, 16000, 16, std::string(200, '\0'));
  // arecord/sox writing to a pipe leave 0xFFFFFFFF-like sizes behind.
  for (int i = 0; i < 4; ++i) bytes[40 + i] = '\xff';
  test::writeFile(dir.file("streamed.wav"), bytes);
  AudioBuffer a;
  ASSERT_THAT(readWav(dir.file("streamed.wav"), &a), IsOk());
  EXPECT_EQ(a.samples.size(), 100u);
}

TEST(Resample, KeepsATonesFrequencyAndLevel) {
  const AudioBuffer in = sine(44100, 1000, 1.0, 10000);
  const AudioBuffer out = resample(in, 16000);
  EXPECT_EQ(out.sample_rate, 16000);
  EXPECT_NEAR(static_cast<double>(out.samples.size()), 16000, 1);
  EXPECT_NEAR(toneAmplitude(out, 1000), 10000, 150);
  // Upsampling too.
  const AudioBuffer up = resample(sine(8000, 500, 1.0, 10000), 16000);
  EXPECT_NEAR(toneAmplitude(up, 500), 10000, 150);
}

TEST(Resample, RemovesWhatTheNewRateCannotCarry) {
  // 10 kHz is above 16 kHz's Nyquist frequency: it must not alias down to 6 kHz.
  const AudioBuffer out = resample(sine(48000, 10000, 1.0, 10000), 16000);
  EXPECT_LT(rms(out), 100);
  EXPECT_LT(toneAmplitude(out, 6000), 100);
}

TEST(ReadWavForRecognition, ResamplesToSixteenKilohertz) {
  test::TempDir dir;
  ASSERT_THAT(writeWav(dir.file("a.wav"), sine(44100, 300, 0.5, 5000)), IsOk());
  AudioBuffer a;
  WavInfo info;
  ASSERT_THAT(readWavForRecognition(dir.file("a.wav"), &a, &info), IsOk());
  EXPECT_EQ(info.sample_rate, 44100);
  EXPECT_EQ(a.sample_rate, 16000);
  EXPECT_NEAR(static_cast<double>(a.samples.size()), 8000, 1);
}

TEST(Noise, IsAddedAtTheRequestedSnrOfTheActiveSpeech) {
  // 0.5 s of tone between 0.5 s silences: the SNR refers to the tone's level, not the
  // whole buffer's.
  AudioBuffer a;
  a.samples.assign(8000, 0);
  const AudioBuffer tone = sine(16000, 700, 0.5, 8000);
  a.samples.insert(a.samples.end(), tone.samples.begin(), tone.samples.end());
  a.samples.resize(24000, 0);
  const double level = activeLevelDbfs(a);
  EXPECT_NEAR(level, 20 * std::log10(8000 / std::sqrt(2.0) / 32768), 0.1);
  AudioBuffer noisy = a;
  addNoiseAtSnr(&noisy, 20.0, 42);
  AudioBuffer head;
  head.samples.assign(noisy.samples.begin(), noisy.samples.begin() + 8000);
  const double noise_db = 20 * std::log10(rms(head) / 32768);
  EXPECT_NEAR(level - noise_db, 20.0, 0.3);
  EXPECT_EQ(speechEndSample(a), 16000u);
}

}  // namespace
}  // namespace pbd::speech
