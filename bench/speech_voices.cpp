#include "speech_voices.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "pbd/speech/synthesizer.h"

extern char** environ;

namespace pbd::bench {
namespace {

namespace fs = std::filesystem;

// Runs `argv` (searched on PATH) with stdin from `stdin_path` (or /dev/null) and its
// output thrown away; true when it exited with status 0.
bool runProgram(const std::vector<std::string>& argv, const std::string& stdin_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, stdin_path.empty() ? "/dev/null" : stdin_path.c_str(), O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return false;
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

bool onPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && ::access((fs::path(d) / program).c_str(), X_OK) == 0) return true;
  return false;
}

// A temporary file that is removed with this object.
class TempFile {
 public:
  explicit TempFile(const std::string& suffix) {
    std::string tmpl = (fs::temp_directory_path() / "pbd-bench-voice-XXXXXX").string() + suffix;
    const int fd = mkstemps(tmpl.data(), static_cast<int>(suffix.size()));
    if (fd >= 0) {
      ::close(fd);
      path_ = tmpl;
    }
  }
  ~TempFile() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

Status speakExternal(const BenchVoice& voice, const std::string& text, int rate_wpm, speech::AudioBuffer* out) {
  const bool flite = voice.engine == BenchVoice::Engine::kFlite;
  const std::string program = flite ? "flite" : "text2wave";
  const std::string package = flite ? "flite" : "festival";
  if (!onPath(program))
    return Status::Error("speech bench: voice " + voice.label() + " needs the program '" + program +
                         "' (apt-get install " + package + ")");
  TempFile wav(".wav"), txt(".txt");
  if (wav.path().empty() || txt.path().empty())
    return Status::Error("speech bench: cannot create a temporary file in " + fs::temp_directory_path().string());
  std::vector<std::string> argv;
  if (flite) {
    std::ostringstream stretch;
    stretch << std::setprecision(4) << 175.0 / rate_wpm;
    argv = {"flite", "-voice", voice.name, "--setf", "duration_stretch=" + stretch.str(), "-t", text, "-o", wav.path()};
  } else {
    std::ofstream(txt.path()) << text << "\n";
    argv = {"text2wave", "-eval", "(voice_" + voice.name + ")", "-o", wav.path(), txt.path()};
  }
  if (!runProgram(argv, "") || fs::file_size(wav.path()) == 0)
    return Status::Error("speech bench: " + program + " could not speak with voice '" + voice.name +
                         "' (is the voice installed? flite -lv lists flite's; festival's come in festvox-* packages)");
  return speech::readWavForRecognition(wav.path(), out);
}

// Writes all of `data` to `fd`; false on an error.
bool writeAll(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// eSpeak NG in a child process of its own: the same text, voice and rate give the same
// samples whatever was synthesized before. In one process they do not: eSpeak keeps state
// from sentence to sentence (the same "release left arm", en-us, 175 wpm, came out as
// 22066 samples first and 22502, 22503, 22504 after other sentences, differing from the
// 65th sample on, 2026-12-25; reseeding the C library's rand() changed nothing), so a
// trial's audio depended on the trials synthesized before it, and on the order two
// listening threads took turns. The child inherits this process's eSpeak state, which
// this file never advances, and reports the samples (or the error) through a pipe.
// Fork cost: a few ms per sentence; the bench synthesizes each sentence once per run.
Status speakEspeakIsolated(const std::string& voice, const std::string& text, int rate_wpm,
                           speech::AudioBuffer* out) {
  int fds[2];
  if (::pipe(fds) != 0) return Status::Error("speech bench: cannot create a pipe for eSpeak NG");
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return Status::Error("speech bench: cannot start a process for eSpeak NG");
  }
  if (pid == 0) {
    ::close(fds[0]);
    speech::SynthesizerOptions synth;
    synth.voice = voice;
    synth.rate_wpm = rate_wpm;
    speech::AudioBuffer spoken;
    const Status s = speech::synthesize(text, synth, &spoken);
    // The reply: status (0 ok), then the message or the rate and the samples.
    const std::int32_t ok = s.ok() ? 0 : 1;
    const std::string& payload = s.ok() ? std::string() : s.message();
    bool written = writeAll(fds[1], &ok, sizeof ok);
    if (s.ok()) {
      const std::int32_t rate = spoken.sample_rate;
      const std::uint64_t n = spoken.samples.size();
      written = written && writeAll(fds[1], &rate, sizeof rate) && writeAll(fds[1], &n, sizeof n) &&
                writeAll(fds[1], spoken.samples.data(), n * sizeof(std::int16_t));
    } else {
      written = written && writeAll(fds[1], payload.data(), payload.size());
    }
    ::close(fds[1]);
    ::_exit(written ? 0 : 1);
  }
  ::close(fds[1]);
  std::string reply;
  char buf[1 << 16];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    reply.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::int32_t ok = 1;
  if (reply.size() < sizeof ok || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return Status::Error("speech bench: the eSpeak NG process for \"" + text + "\" (voice " + voice + ") failed");
  std::memcpy(&ok, reply.data(), sizeof ok);
  if (ok != 0) return Status::Error(reply.substr(sizeof ok));
  std::int32_t rate = 0;
  std::uint64_t n = 0;
  const std::size_t header = sizeof ok + sizeof rate + sizeof n;
  if (reply.size() < header) return Status::Error("speech bench: a short reply from the eSpeak NG process");
  std::memcpy(&rate, reply.data() + sizeof ok, sizeof rate);
  std::memcpy(&n, reply.data() + sizeof ok + sizeof rate, sizeof n);
  if (reply.size() != header + n * sizeof(std::int16_t))
    return Status::Error("speech bench: a short reply from the eSpeak NG process");
  speech::AudioBuffer spoken;
  spoken.sample_rate = rate;
  spoken.samples.resize(n);
  std::memcpy(spoken.samples.data(), reply.data() + header, n * sizeof(std::int16_t));
  *out = speech::resample(spoken, speech::kRecognizerSampleRate);
  return Status::Ok();
}

}  // namespace

BenchVoice BenchVoice::parse(const std::string& label) {
  BenchVoice v;
  v.name = label;
  for (auto [prefix, engine] : {std::pair{"flite:", Engine::kFlite}, std::pair{"festival:", Engine::kFestival}}) {
    const std::string p = prefix;
    if (label.rfind(p, 0) == 0) {
      v.engine = engine;
      v.name = label.substr(p.size());
    }
  }
  return v;
}

std::string BenchVoice::label() const {
  switch (engine) {
    case Engine::kFlite: return "flite:" + name;
    case Engine::kFestival: return "festival:" + name;
    case Engine::kEspeak: break;
  }
  return name;
}

Status speakWith(const BenchVoice& voice, const std::string& text, int rate_wpm, speech::AudioBuffer* out) {
  if (voice.engine != BenchVoice::Engine::kEspeak) return speakExternal(voice, text, rate_wpm, out);
  return speakEspeakIsolated(voice.name, text, rate_wpm, out);
}

Status readRecordings(const std::string& dir, std::vector<Recording>* out) {
  out->clear();
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    return Status::Error("speech bench: recordings folder '" + dir +
                         "' not found (the default real recordings are in packages pocketsphinx-testdata and "
                         "alsa-utils: apt-get install pocketsphinx-testdata alsa-utils)");
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir, ec)) {
    const std::string ext = entry.path().extension().string();
    if (entry.is_regular_file() && (ext == ".wav" || ext == ".raw")) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  fs::path folder = fs::path(dir).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();  // "dir/" names its last folder too
  folder = folder.filename();
  for (const fs::path& f : files) {
    Recording r;
    r.name = (folder / fs::relative(f, dir)).string();
    if (f.extension() == ".wav") {
      if (Status s = speech::readWavForRecognition(f.string(), &r.audio); !s.ok()) return s;
    } else {
      // Raw files there are 16 kHz mono S16_LE (pocketsphinx's own tests read them so).
      std::ifstream in(f, std::ios::binary);
      std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      r.audio.samples.resize(bytes.size() / 2);
      std::copy_n(bytes.data(), r.audio.samples.size() * 2, reinterpret_cast<char*>(r.audio.samples.data()));
    }
    out->push_back(std::move(r));
  }
  if (out->empty()) return Status::Error("speech bench: no .wav or .raw recordings under '" + dir + "'");
  return Status::Ok();
}

}  // namespace pbd::bench
