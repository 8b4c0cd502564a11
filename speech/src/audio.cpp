#include "pbd/speech/audio.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

namespace pbd::speech {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFullScale = 32768.0;
constexpr int kMinSampleRate = 8000;
// The highest PCM rate in use (DXD, 768 kHz); the header's 32-bit field allows any value,
// and one above INT_MAX would turn negative as AudioBuffer::sample_rate.
constexpr std::uint32_t kMaxSampleRate = 768000;

std::uint32_t readLe32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
std::uint16_t readLe16(const unsigned char* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
void putLe32(std::string* s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void putLe16(std::string* s, std::uint16_t v) {
  s->push_back(static_cast<char>(v & 0xff));
  s->push_back(static_cast<char>((v >> 8) & 0xff));
}

std::int16_t clampToInt16(double v) {
  const double r = std::round(v);
  if (r > 32767.0) return 32767;
  if (r < -32768.0) return -32768;
  return static_cast<std::int16_t>(r);
}

// One sample of the given encoding as a value in [-1, 1).
double decodeSample(const unsigned char* p, int bits, bool is_float) {
  if (is_float) {
    if (bits == 32) {
      std::uint32_t u = readLe32(p);
      float f;
      std::memcpy(&f, &u, sizeof f);
      return static_cast<double>(f);
    }
    std::uint64_t u = static_cast<std::uint64_t>(readLe32(p)) | (static_cast<std::uint64_t>(readLe32(p + 4)) << 32);
    double d;
    std::memcpy(&d, &u, sizeof d);
    return d;
  }
  switch (bits) {
    case 8:  // WAV's 8-bit PCM is unsigned, centred on 128.
      return (static_cast<int>(p[0]) - 128) / 128.0;
    case 16:
      return static_cast<std::int16_t>(readLe16(p)) / 32768.0;
    case 24: {
      std::int32_t v = static_cast<std::int32_t>(p[0] | (p[1] << 8) | (p[2] << 16));
      if (v & 0x800000) v -= 0x1000000;
      return v / 8388608.0;
    }
    default:  // 32
      return static_cast<std::int32_t>(readLe32(p)) / 2147483648.0;
  }
}

// Mean energy (of samples in LSB units) of each 10 ms frame.
std::vector<double> frameEnergies(const AudioBuffer& audio) {
  const std::size_t frame = static_cast<std::size_t>(std::max(1, audio.sample_rate / 100));
  std::vector<double> energies;
  for (std::size_t start = 0; start < audio.samples.size(); start += frame) {
    const std::size_t end = std::min(audio.samples.size(), start + frame);
    double sum = 0;
    for (std::size_t i = start; i < end; ++i) sum += static_cast<double>(audio.samples[i]) * audio.samples[i];
    energies.push_back(sum / static_cast<double>(end - start));
  }
  return energies;
}

void addGaussianNoise(AudioBuffer* audio, double rms, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, rms);
  for (auto& s : audio->samples) s = clampToInt16(s + gauss(rng));
}

}  // namespace

Status readWav(const std::string& path, AudioBuffer* out, WavInfo* info) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error("cannot open WAV file '" + path + "'");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  const std::string where = "WAV file '" + path + "': ";
  if (size < 12 || std::memcmp(data, "RIFF", 4) != 0 || std::memcmp(data + 8, "WAVE", 4) != 0)
    return Status::Error(where + "not a RIFF/WAVE file (expected a .wav file, 16 kHz mono 16-bit PCM preferred)");

  bool have_fmt = false;
  int format = 0, channels = 0, bits = 0, block_align = 0;
  std::uint32_t rate = 0;
  const unsigned char* pcm = nullptr;
  std::size_t pcm_bytes = 0;
  std::size_t pos = 12;
  while (pos + 8 <= size) {
    const std::uint32_t chunk_size = readLe32(data + pos + 4);
    const unsigned char* body = data + pos + 8;
    const std::size_t available = size - (pos + 8);
    if (std::memcmp(data + pos, "fmt ", 4) == 0) {
      if (chunk_size < 16 || available < 16) return Status::Error(where + "truncated 'fmt ' chunk");
      format = readLe16(body);
      channels = readLe16(body + 2);
      rate = readLe32(body + 4);
      block_align = readLe16(body + 12);
      bits = readLe16(body + 14);
      // WAVE_FORMAT_EXTENSIBLE: the real format tag is the first two bytes of the sub-format GUID.
      if (format == 0xFFFE) {
        if (chunk_size < 40 || available < 40) return Status::Error(where + "truncated WAVE_FORMAT_EXTENSIBLE header");
        format = readLe16(body + 24);
      }
      have_fmt = true;
    } else if (std::memcmp(data + pos, "data", 4) == 0) {
      if (!have_fmt) return Status::Error(where + "'data' chunk before the 'fmt ' chunk");
      pcm = body;
      // Streaming writers leave a placeholder size: read what is there.
      pcm_bytes = std::min<std::size_t>(chunk_size, available);
      break;
    }
    if (chunk_size > available) break;
    pos += 8 + chunk_size + (chunk_size & 1u);  // chunks are padded to even sizes
  }
  if (!have_fmt) return Status::Error(where + "no 'fmt ' chunk (file is truncated or not a WAV file)");
  if (!pcm) return Status::Error(where + "no 'data' chunk (file is truncated)");

  const bool is_float = format == 3;
  if (format != 1 && format != 3) {
    std::ostringstream m;
    m << where << "unsupported encoding (format tag " << format
      << (format == 2 ? ", MS ADPCM" : format == 6 ? ", A-law" : format == 7 ? ", mu-law" : format == 0x55 ? ", MP3" : "")
      << "); convert it to PCM first, e.g. `sox in.wav -r 16000 -c 1 -b 16 out.wav`";
    return Status::Error(m.str());
  }
  if ((!is_float && bits != 8 && bits != 16 && bits != 24 && bits != 32) || (is_float && bits != 32 && bits != 64))
    return Status::Error(where + "unsupported sample size of " + std::to_string(bits) + " bits" +
                         (is_float ? " for float samples (expected 32 or 64)" : " (expected 8, 16, 24 or 32)"));
  if (channels < 1) return Status::Error(where + "declares 0 channels");
  if (block_align != channels * bits / 8)
    return Status::Error(where + "inconsistent header (block align " + std::to_string(block_align) + " for " +
                         std::to_string(channels) + " channel(s) of " + std::to_string(bits) + " bits)");
  if (rate < static_cast<std::uint32_t>(kMinSampleRate))
    return Status::Error(where + "sample rate " + std::to_string(rate) +
                         " Hz is too low: the recognizer needs at least 8000 Hz (16000 Hz preferred)");
  if (rate > kMaxSampleRate)
    return Status::Error(where + "sample rate " + std::to_string(rate) + " Hz is not an audio rate (at most " +
                         std::to_string(kMaxSampleRate) + " Hz)");
  const std::size_t frames = pcm_bytes / static_cast<std::size_t>(block_align);
  if (frames == 0) return Status::Error(where + "contains no samples");

  const int bytes_per_sample = bits / 8;
  AudioBuffer result;
  result.sample_rate = static_cast<int>(rate);
  result.samples.resize(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    double sum = 0;
    const unsigned char* frame = pcm + f * static_cast<std::size_t>(block_align);
    for (int c = 0; c < channels; ++c) sum += decodeSample(frame + c * bytes_per_sample, bits, is_float);
    result.samples[f] = clampToInt16(sum / channels * kFullScale);
  }
  if (info) *info = WavInfo{static_cast<int>(rate), channels, bits, is_float, frames};
  *out = std::move(result);
  return Status::Ok();
}

Status readWavForRecognition(const std::string& path, AudioBuffer* out, WavInfo* info) {
  AudioBuffer raw;
  Status status = readWav(path, &raw, info);
  if (!status.ok()) return status;
  *out = resample(raw, kRecognizerSampleRate);
  return Status::Ok();
}

Status writeWav(const std::string& path, const AudioBuffer& audio) {
  std::string bytes;
  const std::uint32_t data_bytes = static_cast<std::uint32_t>(audio.samples.size() * 2);
  bytes.reserve(44 + data_bytes);
  bytes += "RIFF";
  putLe32(&bytes, 36 + data_bytes);
  bytes += "WAVEfmt ";
  putLe32(&bytes, 16);
  putLe16(&bytes, 1);  // PCM
  putLe16(&bytes, 1);  // mono
  putLe32(&bytes, static_cast<std::uint32_t>(audio.sample_rate));
  putLe32(&bytes, static_cast<std::uint32_t>(audio.sample_rate) * 2);
  putLe16(&bytes, 2);
  putLe16(&bytes, 16);
  bytes += "data";
  putLe32(&bytes, data_bytes);
  for (std::int16_t s : audio.samples) putLe16(&bytes, static_cast<std::uint16_t>(s));
  std::ofstream outf(path, std::ios::binary | std::ios::trunc);
  if (!outf) return Status::Error("cannot write WAV file '" + path + "'");
  outf.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!outf) return Status::Error("error while writing WAV file '" + path + "'");
  return Status::Ok();
}

AudioBuffer resample(const AudioBuffer& audio, int target_rate) {
  if (audio.sample_rate == target_rate || audio.samples.empty()) {
    AudioBuffer same = audio;
    same.sample_rate = target_rate;
    return same;
  }
  // Windowed-sinc interpolation (J. O. Smith, "Digital Audio Resampling", CCRMA):
  // y(t) = sum_k x[k] * 2 fc sinc(2 fc (t - k)) * w(t - k), with the cutoff fc (in
  // cycles per input sample) at 0.45 of the lower of the two rates so that nothing
  // above the output's Nyquist frequency aliases, and a Blackman window over
  // +-kHalfTaps zero crossings of the filter.
  constexpr int kHalfTaps = 16;
  const double ratio = static_cast<double>(target_rate) / audio.sample_rate;
  const double fc = 0.45 * std::min(1.0, ratio);
  const double half_width = kHalfTaps / (2.0 * fc);  // in input samples
  const std::size_t n_in = audio.samples.size();
  const std::size_t n_out = static_cast<std::size_t>(std::floor(n_in * ratio));
  AudioBuffer out;
  out.sample_rate = target_rate;
  out.samples.resize(n_out);
  for (std::size_t n = 0; n < n_out; ++n) {
    const double t = n / ratio;
    const long first = static_cast<long>(std::ceil(t - half_width));
    const long last = static_cast<long>(std::floor(t + half_width));
    double acc = 0, norm = 0;
    for (long k = std::max(0L, first); k <= std::min<long>(last, static_cast<long>(n_in) - 1); ++k) {
      const double x = t - static_cast<double>(k);
      const double arg = 2.0 * fc * x;
      const double sinc = std::abs(arg) < 1e-12 ? 1.0 : std::sin(kPi * arg) / (kPi * arg);
      const double w = 0.42 + 0.5 * std::cos(kPi * x / half_width) + 0.08 * std::cos(2.0 * kPi * x / half_width);
      const double h = sinc * w;
      acc += h * audio.samples[static_cast<std::size_t>(k)];
      norm += h;
    }
    // Normalizing by the tap sum keeps unity DC gain, also at the buffer's edges.
    out.samples[n] = clampToInt16(norm != 0 ? acc / norm : 0.0);
  }
  return out;
}

double activeLevelDbfs(const AudioBuffer& audio) {
  const std::vector<double> energies = frameEnergies(audio);
  if (energies.empty()) return -200.0;
  const double peak = *std::max_element(energies.begin(), energies.end());
  if (peak <= 0) return -200.0;
  double sum = 0;
  int count = 0;
  for (double e : energies)
    if (e >= peak * 1e-4) {  // within 40 dB of the loudest frame
      sum += e;
      ++count;
    }
  return 10.0 * std::log10(sum / count / (kFullScale * kFullScale));
}

void addNoiseAtSnr(AudioBuffer* audio, double snr_db, std::uint32_t seed) {
  const double level = activeLevelDbfs(*audio);
  if (level <= -199.0) return;
  addGaussianNoise(audio, kFullScale * std::pow(10.0, (level - snr_db) / 20.0), seed);
}

void addNoiseFloor(AudioBuffer* audio, double level_dbfs, std::uint32_t seed) {
  addGaussianNoise(audio, kFullScale * std::pow(10.0, level_dbfs / 20.0), seed);
}

std::size_t speechEndSample(const AudioBuffer& audio, double range_db) {
  const std::vector<double> energies = frameEnergies(audio);
  if (energies.empty()) return 0;
  const double peak = *std::max_element(energies.begin(), energies.end());
  if (peak <= 0) return 0;
  const double floor = peak * std::pow(10.0, -range_db / 10.0);
  const std::size_t frame = static_cast<std::size_t>(std::max(1, audio.sample_rate / 100));
  for (std::size_t i = energies.size(); i-- > 0;)
    if (energies[i] >= floor) return std::min(audio.samples.size(), (i + 1) * frame);
  return 0;
}

}  // namespace pbd::speech
