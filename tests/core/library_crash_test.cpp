// Crash safety of the action library: a writer process (library_writer_main.cpp)
// mutates a library and is killed with SIGKILL at random moments; after every kill
// the library must open, pass integrity_check and validation, and hold exactly what
// the writer was told was committed (the one call in flight may or may not be there).
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "core/library_test_support.h"
#include "pbd/core/action_library.h"
#include "pbd/core/json_exchange.h"
#include "util/test_util.h"

namespace pbd {
namespace {

struct Op {
  std::string kind;  // insert, save, rename, duplicate, remove
  std::int64_t id = 0;
  std::optional<Action> intended;
};

// Runs the writer, kills it once it reported `after_done` commits plus `delay`, and
// returns its complete output lines and whether SIGKILL is what ended it.
struct RunResult {
  std::vector<std::string> lines;
  bool killed = false;
  std::string exit_description;
};

RunResult runAndKill(const std::string& library, unsigned seed, int after_done, std::chrono::microseconds delay) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    const std::string seed_s = std::to_string(seed);
    ::execl(PBD_LIBRARY_WRITER_PATH, PBD_LIBRARY_WRITER_PATH, library.c_str(), seed_s.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  RunResult r;
  std::string buffer;
  int done = 0;
  auto consume = [&](bool blocking_until_eof) {
    char chunk[65536];
    for (;;) {
      pollfd p{fds[0], POLLIN, 0};
      const int ready = ::poll(&p, 1, blocking_until_eof ? 10000 : 0);
      if (ready <= 0) return false;
      const ssize_t n = ::read(fds[0], chunk, sizeof chunk);
      if (n <= 0) return true;  // EOF
      buffer.append(chunk, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = buffer.find('\n')) != std::string::npos) {
        r.lines.push_back(buffer.substr(0, nl));
        if (r.lines.back().rfind("DONE ", 0) == 0) ++done;
        buffer.erase(0, nl + 1);
      }
      if (!blocking_until_eof) return false;
    }
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (done < after_done && std::chrono::steady_clock::now() < deadline) {
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 10) > 0) {
      consume(false);
      if (p.revents & POLLHUP) break;  // the writer exited on its own
    }
  }
  if (delay.count() > 0) std::this_thread::sleep_for(delay);
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  consume(true);  // what the writer wrote before it died is still in the pipe
  ::close(fds[0]);
  r.killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
  r.exit_description = WIFEXITED(status) ? "exited with " + std::to_string(WEXITSTATUS(status))
                                         : "signal " + std::to_string(WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  // A trailing partial line (killed mid-write) is dropped: a partial BEGIN means the
  // call had not started; a partial DONE leaves the call "in flight", which the
  // check accepts either way.
  return r;
}

Action parseOne(const std::string& json) {
  auto actions = importActionsJson(json, "writer output");
  if (actions.size() != 1) throw std::runtime_error("writer reported " + std::to_string(actions.size()) + " actions");
  return actions.front();
}

// Applies the writer's lines to the model of committed actions; returns the op in
// flight at the kill, if any.
std::optional<Op> applyLines(const std::vector<std::string>& lines, std::map<std::int64_t, Action>& model) {
  std::optional<Op> pending;
  for (const auto& line : lines) {
    std::istringstream in(line);
    std::string tag, kind;
    std::int64_t id = 0;
    in >> tag >> kind >> id;
    if (tag == "BEGIN") {
      Op op;
      op.kind = kind;
      op.id = id;
      std::string rest;
      std::getline(in, rest);
      if (kind != "remove") op.intended = parseOne(rest);
      // A rename changes the name only: the stored poses keep their exact bits, while
      // the writer's report went through one more matrix -> quaternion conversion
      // (equal to ~1e-16, not bit for bit). Expect the model's contents, renamed.
      if (kind == "rename" && model.count(id)) {
        const std::string name = op.intended->name;
        Action reported = *op.intended;
        reported.name = model.at(id).name;
        if (const std::string d = test::differenceBetween(model.at(id), reported, 1e-12); !d.empty())
          throw std::runtime_error("the writer's action " + std::to_string(id) + " is not the committed one: " + d);
        op.intended = model.at(id);
        op.intended->name = name;
      }
      pending = std::move(op);
    } else if (tag == "DONE") {
      if (!pending || pending->kind != kind) throw std::runtime_error("DONE without BEGIN: " + line);
      if (kind == "remove") {
        model.erase(id);
      } else {
        Action a = *pending->intended;
        a.id = (kind == "insert" || kind == "duplicate") ? id : pending->id;
        model[a.id] = std::move(a);
      }
      pending.reset();
    }
  }
  return pending;
}

// Checks the library against the model and the op in flight; on success the model
// becomes what the library holds. Returns a description of the first problem.
std::string checkLibrary(const std::string& path, std::map<std::int64_t, Action>& model, const std::optional<Op>& pending) {
  if (!std::filesystem::exists(path)) return model.empty() ? "" : "the library file vanished";
  std::map<std::int64_t, Action> stored;
  try {
    auto lib = ActionLibrary::open(path);  // inspects: integrity_check, tables, version
    for (auto& a : lib.loadAll()) {         // validates every action
      const Status s = validateAction(a);
      if (!s.ok()) return "stored action " + std::to_string(a.id) + " invalid: " + s.message();
      stored[a.id] = std::move(a);
    }
  } catch (const std::exception& e) {
    return std::string("cannot reopen the library: ") + e.what();
  }
  const bool pending_changes = pending && (pending->kind == "save" || pending->kind == "rename" || pending->kind == "remove");
  for (const auto& [id, expected] : model) {
    auto it = stored.find(id);
    if (pending_changes && pending->id == id) {
      if (it == stored.end()) {
        if (pending->kind != "remove") return "action " + std::to_string(id) + " lost during a " + pending->kind;
        continue;
      }
      const std::string as_before = test::differenceBetween(expected, it->second);
      const std::string as_after =
          pending->intended ? test::differenceBetween(*pending->intended, it->second) : std::string("removed");
      if (!as_before.empty() && !as_after.empty())
        return "action " + std::to_string(id) + " after an interrupted " + pending->kind +
               " is neither the old nor the new version: " + as_before + " / " + as_after;
      continue;
    }
    if (it == stored.end()) return "committed action " + std::to_string(id) + " ('" + expected.name + "') is missing";
    const std::string diff = test::differenceBetween(expected, it->second);
    if (!diff.empty()) return "committed action " + std::to_string(id) + " differs: " + diff;
  }
  const std::int64_t max_id = model.empty() ? 0 : model.rbegin()->first;
  int extras = 0;
  for (const auto& [id, a] : stored) {
    if (model.count(id)) continue;
    ++extras;
    const bool may_add = pending && (pending->kind == "insert" || pending->kind == "duplicate");
    if (!may_add || extras > 1) return "unexpected action " + std::to_string(id) + " ('" + a.name + "')";
    if (id <= max_id) return "new action reused id " + std::to_string(id);
    const std::string diff = test::differenceBetween(*pending->intended, a);
    if (!diff.empty()) return "interrupted " + pending->kind + " stored a different action: " + diff;
  }
  model = std::move(stored);
  return "";
}

TEST(LibraryCrash, SurvivesSigkillAtRandomPoints) {
  unsigned seed = 20261214;
  if (const char* s = std::getenv("PBD_CRASH_SEED")) seed = static_cast<unsigned>(std::strtoul(s, nullptr, 10));
  constexpr int kRuns = 260;
  constexpr int kRequiredKills = 200;
  test::TempDir dir;
  const std::string path = dir.file("crash.db");
  std::mt19937 rng(seed);
  std::map<std::int64_t, Action> model;
  int kills = 0, in_flight_kills = 0, commits = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int run = 0; run < kRuns; ++run) {
    const int after_done = std::uniform_int_distribution<int>(0, 4)(rng);
    const auto delay = std::chrono::microseconds(std::uniform_int_distribution<int>(0, 6000)(rng));
    const RunResult r = runAndKill(path, seed * 1000u + static_cast<unsigned>(run), after_done, delay);
    ASSERT_TRUE(r.killed) << "run " << run << ": the writer " << r.exit_description << " before it was killed (seed "
                          << seed << ")";
    ++kills;
    std::optional<Op> pending;
    try {
      pending = applyLines(r.lines, model);
    } catch (const std::exception& e) {
      FAIL() << "run " << run << ": bad writer output: " << e.what();
    }
    if (pending) ++in_flight_kills;
    for (const auto& l : r.lines) commits += l.rfind("DONE ", 0) == 0;
    const std::string problem = checkLibrary(path, model, pending);
    ASSERT_EQ(problem, "") << "run " << run << " (seed " << seed << ", killed after " << after_done
                           << " commits + " << delay.count() << " us)";
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed > 50.0) break;  // keep the suite's time bounded on a slow disk
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("crash test: %d kill points (%d with a call in flight), %d commits checked, %zu actions at the end, %.1f s\n",
              kills, in_flight_kills, commits, model.size(), elapsed);
  EXPECT_GE(kills, kRequiredKills);
  EXPECT_GT(in_flight_kills, kills / 4) << "too few kills landed inside a call: the timing does not exercise crashes";
}

}  // namespace
}  // namespace pbd
