// `pbd serve --speech` end to end: the real binary on a loopback port, a WAV of two
// spoken commands played into it, the session's state read back through the HTTP API
// and the spoken answers read back from the output WAV.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "speech/speech_test_util.h"
#include "util/test_util.h"
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include <httplib.h>

namespace pbd::speech {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using json = nlohmann::json;

// Generous: the machine that runs the tests may be busy with builds.
constexpr auto kStartTimeout = std::chrono::seconds(120);
constexpr auto kStateTimeout = std::chrono::seconds(180);

// A `pbd serve` child process: stdout on a pipe (read line by line), stderr to a file.
class ServeProcess {
 public:
  ServeProcess(const std::vector<std::string>& args, const std::string& stderr_path) {
    int fds[2];
    if (pipe(fds) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(fds[1], STDOUT_FILENO);
      if (FILE* err = std::fopen(stderr_path.c_str(), "w")) dup2(fileno(err), STDERR_FILENO);
      close(fds[0]);
      close(fds[1]);
      const std::string binary = std::string(PBD_BINARY_DIR) + "/bin/pbd";
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(binary.c_str()));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(binary.c_str(), argv.data());
      _exit(127);
    }
    close(fds[1]);
    out_fd_ = fds[0];
  }
  ~ServeProcess() {
    stop();
    if (out_fd_ >= 0) close(out_fd_);
  }

  bool started() const { return pid_ > 0; }

  // The next stdout line, or "" when none came within `timeout` (or the pipe closed).
  std::string readLine(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return "";
      pollfd p{out_fd_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char buf[4096];
      const ssize_t n = read(out_fd_, buf, sizeof buf);
      if (n <= 0) return "";
      buffer_.append(buf, static_cast<std::size_t>(n));
    }
  }

  // Everything until the pipe closes (the process ended) or `timeout`.
  std::string readAll(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      pollfd p{out_fd_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char buf[4096];
      const ssize_t n = read(out_fd_, buf, sizeof buf);
      if (n <= 0) break;
      buffer_.append(buf, static_cast<std::size_t>(n));
    }
    std::string all;
    all.swap(buffer_);
    return all;
  }

  // SIGTERM, then waits; the exit code (-1 when killed by a signal).
  int stop() {
    if (pid_ <= 0) return exit_code_;
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return exit_code_;
  }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string buffer_;
  int exit_code_ = -1;
};

std::string readText(const std::string& path) { return test::readFileIfAny(path); }

// A GUI folder that passes `pbd serve`'s check without building the real GUI: this
// test uses the API only.
std::string fakeGuiDir(const test::TempDir& dir) {
  std::filesystem::create_directories(dir.file("gui/vendor/three"));
  test::writeFile(dir.file("gui/vendor/three/three.module.js"), "// not used\n");
  test::writeFile(dir.file("gui/index.html"), "<!doctype html>\n");
  return dir.file("gui");
}

// The first command is the first utterance the server's recognizer hears: it was
// rejected (silence LLR -3.601 against -3.6) while Pocketsphinx's cepstral mean was
// still the model's initial one; the recognizer now decodes its first utterance again
// with the mean that utterance set (Recognizer::end()), and accepts it.
TEST(ServeSpeech, SpokenCommandsFromAWavDriveTheServedSessionAndTheAnswersAreSpoken) {
  test::TempDir dir;
  const std::string input = dir.file("commands.wav");
  const std::string output = dir.file("answers.wav");
  const std::string err = dir.file("serve.stderr");
  // Two commands with a second of silence between them (the endpointer ends each).
  const AudioBuffer spoken = fixture::concat({fixture::spokenAudio("create new action", "en-us", 175, -1, 0.5, 1.0, 1),
                                              fixture::spokenAudio("release right arm", "en-us", 175, -1, 0.5, 1.0, 2)});
  ASSERT_FALSE(spoken.samples.empty());
  ASSERT_TRUE(writeWav(input, spoken).ok());

  ServeProcess serve({"serve", "--json", "--port", "0", "--db", dir.file("actions.db"), "--gui-dir", fakeGuiDir(dir),
                      "--speech", "--speech-input", input, "--speech-output", output},
                     err);
  ASSERT_TRUE(serve.started());
  const std::string first = serve.readLine(kStartTimeout);
  ASSERT_FALSE(first.empty()) << "pbd serve printed no address; stderr:\n" << readText(err);
  const json hello = json::parse(first);
  const int port = hello.at("port").get<int>();
  ASSERT_GT(port, 0);
  EXPECT_EQ(hello.at("speech").at("input"), input);
  EXPECT_EQ(hello.at("speech").at("output"), output);

  // One JSON line per utterance: both were heard as the commands said, and answered.
  std::vector<json> heard;
  for (int i = 0; i < 2; ++i) {
    const std::string line = serve.readLine(kStateTimeout);
    ASSERT_FALSE(line.empty()) << "utterance " << i << " not reported; stderr:\n" << readText(err);
    heard.push_back(json::parse(line).at("speech"));
  }
  EXPECT_EQ(heard[0].at("command"), "create_new_action") << heard[0].dump();
  EXPECT_EQ(heard[1].at("command"), "release_right_arm") << heard[1].dump();
  for (const auto& h : heard) {
    EXPECT_EQ(h.at("outcome"), "command") << h.dump();
    EXPECT_TRUE(h.at("sentence").is_string()) << h.dump();
  }

  // The session behind the HTTP API did them: a new (current) action, the right arm
  // released and the left one still stiff. Polled: the state is read over the socket.
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(30, 0);
  json state;
  bool done = false;
  const auto deadline = std::chrono::steady_clock::now() + kStateTimeout;
  while (!done && std::chrono::steady_clock::now() < deadline) {
    auto res = client.Get("/api/state");
    if (res && res->status == 200) {
      state = json::parse(res->body);
      done = state.at("actions").size() == 1 && state.at("robot").at("stiff").at("right") == false;
    }
    if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  ASSERT_TRUE(done) << "state: " << state.dump() << "\nstderr:\n" << readText(err);
  EXPECT_EQ(state.at("current_index"), 0);
  EXPECT_EQ(state.at("robot").at("stiff").at("left"), true);

  // Stopping waits for the input to be read to its end and the answers written.
  EXPECT_EQ(serve.stop(), 0) << readText(err);
  AudioBuffer answers;
  ASSERT_TRUE(readWav(output, &answers).ok()) << readText(err);
  EXPECT_EQ(answers.sample_rate, kRecognizerSampleRate);
  // Two sentences of eSpeak speech: well over a second, and not silence.
  EXPECT_GT(answers.samples.size(), static_cast<std::size_t>(kRecognizerSampleRate));
  double energy = 0;
  for (std::int16_t s : answers.samples) energy += static_cast<double>(s) * s;
  const double rms = std::sqrt(energy / static_cast<double>(std::max<std::size_t>(1, answers.samples.size())));
  EXPECT_GT(rms, 300.0) << "the answers WAV is (nearly) silent";
  // They are exactly the two sentences the session answered, in that order, spoken with
  // the default voice (eSpeak NG is deterministic) and the default 0.3 s gap between them.
  std::size_t expected = static_cast<std::size_t>(0.3 * kRecognizerSampleRate);
  for (const auto& h : heard) {
    AudioBuffer sentence;
    ASSERT_TRUE(synthesize(h.at("sentence").get<std::string>(), {}, &sentence).ok());
    expected += resample(sentence, kRecognizerSampleRate).samples.size();
  }
  // (To a sample: the gap's length is rounded from 0.3 s.)
  EXPECT_NEAR(static_cast<double>(answers.samples.size()), static_cast<double>(expected), 2.0);
  EXPECT_THAT(readText(err), Not(HasSubstr("speaking failed")));
}

TEST(ServeSpeech, HelpListsTheSpeechFlags) {
  test::TempDir dir;
  ServeProcess help({"serve", "--help"}, dir.file("err.txt"));
  const std::string out = help.readAll(kStartTimeout);
  EXPECT_EQ(help.stop(), 0);
  for (const char* flag : {"--speech ", "--speech-input", "--speech-raw", "--speech-device", "--speech-output",
                           "--speech-playback-device", "--voice", "--rate", "--speech-model"})
    EXPECT_THAT(out, HasSubstr(flag));
}

TEST(ServeSpeech, RefusesToStartWithoutItsModelOrInput) {
  test::TempDir dir;
  const std::string gui = fakeGuiDir(dir);
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"serve", "--json", "--port", "0", "--db", dir.file("a.db"), "--gui-dir", gui,
                                     "--speech"};
    args.insert(args.end(), extra.begin(), extra.end());
    ServeProcess p(args, dir.file("err.txt"));
    // A refused start prints no address and exits with an error.
    EXPECT_EQ(p.readLine(kStartTimeout), "");
    const int code = p.stop();
    EXPECT_NE(code, 0);
    return readText(dir.file("err.txt"));
  };
  EXPECT_THAT(run({"--speech-model", "/nonexistent/model", "--speech-input", dir.file("none.wav")}),
              HasSubstr("pocketsphinx-en-us"));
  EXPECT_THAT(run({"--speech-input", dir.file("none.wav")}), HasSubstr("none.wav"));
  test::writeFile(dir.file("notes.wav"), "not audio");
  EXPECT_THAT(run({"--speech-input", dir.file("notes.wav")}), HasSubstr("not a RIFF/WAVE file"));
  EXPECT_THAT(run({"--speech-input", dir.file("notes.wav"), "--voice", "xx-nope"}), HasSubstr("xx-nope"));
  // Nothing was stored: a refused start leaves no library behind.
  EXPECT_FALSE(std::filesystem::exists(dir.file("a.db")));
}

}  // namespace
}  // namespace pbd::speech
