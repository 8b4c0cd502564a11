// pbd_serve_load: a load test of `pbd serve` on loopback, bounded in time and stopping by itself.
//
// It starts `pbd serve` on a free port with a library of its own, demonstrates an action
// through the JSON API (one step per editor), then for --duration seconds runs
//   - --sse clients on /api/events, each reading the stream for the whole run;
//   - --editors editors sending --rate requests/s in total: alternately GET /api/state
//     (a read) and a set_relative_pose edit of the step the editor owns (a unique value
//     each time), and from editor 0 an EXECUTE ACTION every --execute-every seconds, so
//     an action executes (at real speed) for most of the run.
// Every answer is classified: 200; 409 "I am executing an action..." for an edit or a
// command sent while the action executes (the API's documented refusal of a command at
// the wrong time, refusedAsExecuting(), counted apart; any other 409 is unexpected); anything else, a transport failure included, is an
// unexpected error. Afterwards the server is stopped (SIGTERM) and the library file is
// read back with SQLite: PRAGMA integrity_check must say ok and every step must hold the
// value of its editor's last acknowledged edit (an acknowledged edit lost, or one stored
// out of order, shows as a different value). The server's RSS (VmRSS of
// /proc/PID/status) is sampled every 0.2 s; its growth over the second half of the loaded
// phase is reported, and with --max-late-growth-mb checked (memory that keeps growing once
// the server's caches and histories have filled is held by something unbounded).
//
// Exit status: 0 when there was no unexpected error, no lost edit, at least one edit
// was acknowledged, the file is intact and the late growth within its bound (when
// given); 1 otherwise; 2 for bad options.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pbd/core/action_library.h"
#include "pbd/core/format.h"
#include "pbd/core/option_check.h"
#include "pbd/core/statistics.h"

// After Eigen (through the pbd headers): httplib pulls in <resolv.h>, whose `_res` macro
// breaks Eigen's product kernels.
#include <httplib.h>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct LoadOptions {
  // The pbd program to serve with. Required.
  std::string pbd;
  // The GUI folder given to `pbd serve --gui-dir`. Required.
  std::string gui_dir;
  // Length of the loaded phase, s. Default 60.
  double duration_s = 60.0;
  // Requests per second of all editors together. Default 50.
  double rate = 50.0;
  // Event-stream clients. Default 20.
  int sse_clients = 20;
  // Editors, each owning one step of the action. Default 4.
  int editors = 4;
  // Editor 0 asks EXECUTE ACTION this often, s (refused with 409 while one executes). Default 2.
  double execute_every_s = 2.0;
  // How long the server may take to start and to stop, s. Default 60.
  double start_timeout_s = 60.0;
  // When > 0, the run fails if the server's RSS grew by more than this over the second
  // half of the loaded phase, MB (1,000 kB). Default 0: reported, not checked.
  double max_late_growth_mb = 0.0;
  // Print one JSON object instead of the table. Default false.
  bool json = false;
  // Exit 77 (ctest's skip) when the GUI folder is not built (pbd serve refuses to start
  // without gui/vendor/three, which scripts/build-gui.sh fetches). Default false.
  bool skip_without_gui = false;

  bool IsValid(std::string* error) const {
    if (pbd.empty() || !fs::exists(pbd)) return pbd::optionInvalid(error, "--pbd '" + pbd + "' is not a file");
    if (gui_dir.empty() || !fs::is_directory(gui_dir))
      return pbd::optionInvalid(error, "--gui-dir '" + gui_dir + "' is not a folder");
    if (!(duration_s > 0 && duration_s <= 3600)) return pbd::optionInvalid(error, "--duration must be in (0, 3600] s");
    if (!(rate > 0 && rate <= 1000)) return pbd::optionInvalid(error, "--rate must be in (0, 1000] requests/s");
    // The server has 32 workers and each stream holds one: leave room for the editors.
    if (sse_clients < 0 || sse_clients + editors > 28)
      return pbd::optionInvalid(error, "--sse plus --editors must be at most 28 (the server has 32 workers)");
    if (editors < 1) return pbd::optionInvalid(error, "--editors must be at least 1");
    if (!(execute_every_s > 0)) return pbd::optionInvalid(error, "--execute-every must be positive");
    if (!(start_timeout_s > 0)) return pbd::optionInvalid(error, "--start-timeout must be positive");
    if (!(max_late_growth_mb >= 0)) return pbd::optionInvalid(error, "--max-late-growth-mb must be >= 0");
    return true;
  }
};

// The served `pbd serve` child: its pid, port and a thread draining its stdout.
struct Server {
  pid_t pid = -1;
  int port = 0;
  std::thread drain;
};

// Starts `pbd serve --json` on port 0 and reads its one line (the port). False with the reason.
bool startServer(const LoadOptions& o, const std::string& library, Server* server, std::string* why) {
  int out[2];
  if (pipe(out) != 0) return (*why = "pipe: " + std::string(std::strerror(errno))), false;
  const pid_t pid = fork();
  if (pid < 0) return (*why = "fork: " + std::string(std::strerror(errno))), false;
  if (pid == 0) {
    dup2(out[1], 1);
    close(out[0]);
    close(out[1]);
    execl(o.pbd.c_str(), o.pbd.c_str(), "serve", "--db", library.c_str(), "--port", "0", "--json", "--gui-dir",
          o.gui_dir.c_str(), static_cast<char*>(nullptr));
    std::perror("pbd_serve_load: exec pbd");
    _exit(127);
  }
  close(out[1]);
  server->pid = pid;
  std::string line;
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.start_timeout_s);
  char c = 0;
  bool eof = false;
  while (Clock::now() < deadline) {
    pollfd p{out[0], POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    if (read(out[0], &c, 1) != 1) {
      eof = true;
      break;
    }
    if (c == '\n') break;
    line += c;
  }
  if (c != '\n') {
    close(out[0]);
    return (*why = eof ? "pbd serve ended before saying its port (its message is above)"
                         : "pbd serve did not say its port within " + pbd::fixed(o.start_timeout_s, 0) + " s"),
           false;
  }
  const json j = json::parse(line, nullptr, false);
  if (!j.is_object() || !j.contains("port")) return (*why = "pbd serve printed '" + line + "', not its JSON line"), false;
  server->port = j["port"].get<int>();
  // The server writes its spoken outcomes to stdout too: keep the pipe from filling.
  server->drain = std::thread([fd = out[0]] {
    char buf[4096];
    while (read(fd, buf, sizeof buf) > 0) {
    }
    close(fd);
  });
  return true;
}

// SIGTERM, then waits up to `timeout` for the exit. The exit status, or -1 (then killed).
int stopServer(Server* server, double timeout_s) {
  if (server->pid <= 0) return -1;
  kill(server->pid, SIGTERM);
  int status = 0;
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  int result = -1;
  while (Clock::now() < deadline) {
    if (waitpid(server->pid, &status, WNOHANG) == server->pid) {
      result = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (result < 0) {
    kill(server->pid, SIGKILL);
    waitpid(server->pid, &status, 0);
  }
  server->pid = -1;
  if (server->drain.joinable()) server->drain.join();
  return result;
}

// VmRSS of a process, kB (0 when unreadable).
long rssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return 0;
}

struct Answer {
  int status = 0;  // 0: no answer (transport error)
  std::string body;
  double ms = 0;
  std::string transport_error;
};

Answer call(httplib::Client& client, const std::string& method, const std::string& path, const json& body = {}) {
  Answer a;
  const auto t0 = Clock::now();
  httplib::Result r = method == "GET" ? client.Get(path.c_str())
                                      : client.Post(path.c_str(), body.dump(), "application/json");
  a.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!r) {
    a.transport_error = httplib::to_string(r.error());
    return a;
  }
  a.status = r->status;
  a.body = r->body;
  return a;
}

// The client every editor uses: keep-alive, as the page's fetch() does.
std::unique_ptr<httplib::Client> clientFor(int port) {
  auto c = std::make_unique<httplib::Client>("127.0.0.1", port);
  c->set_keep_alive(true);
  // As browsers do: a POST's head and body are two sends, and with Nagle's algorithm the
  // body waits for the server's delayed ACK of the head (40 ms on Linux).
  c->set_tcp_nodelay(true);
  c->set_connection_timeout(5, 0);
  c->set_read_timeout(10, 0);
  c->set_write_timeout(5, 0);
  return c;
}

json pose(double x, double y, double z) {
  return {{"position", {x, y, z}}, {"orientation", {{"x", 0.0}, {"y", M_SQRT1_2}, {"z", 0.0}, {"w", M_SQRT1_2}}}};
}

// Creates an action of `steps` steps above the snack box (the right arm moved by IK, as
// a demonstrator would), then holds the arm. The action's library id. The wrist at 1.05 m
// keeps the fingertips about 6 cm over the box's top (0.78 m): `pbd serve` checks motion
// against a 1 cm clearance, and at 1.0 m step 1's fingertips were 8.8 mm from the box.
bool demonstrate(httplib::Client& c, int steps, std::int64_t* id, std::string* why) {
  auto must = [&](const Answer& a, const std::string& what) {
    if (a.status == 200) return true;
    *why = what + " answered " + std::to_string(a.status) + " " + a.body + a.transport_error;
    return false;
  };
  auto command = [&](const std::string& name) { return call(c, "POST", "/api/command", {{"command", name}}); };
  if (!must(command("create_new_action"), "CREATE NEW ACTION")) return false;
  if (!must(command("record_object_poses"), "RECORD OBJECT POSES")) return false;
  if (!must(command("release_right_arm"), "RELEASE RIGHT ARM")) return false;
  for (int k = 0; k < steps; ++k) {
    const json target = pose(0.60, -0.22 + 0.03 * (k % 4), 1.05 + 0.02 * (k / 4));
    if (!must(call(c, "POST", "/api/arm/pose", {{"arm", "right"}, {"pose", target}}), "arm pose " + std::to_string(k)))
      return false;
    if (!must(command("save_pose"), "SAVE POSE " + std::to_string(k))) return false;
  }
  if (!must(command("hold_right_arm"), "HOLD RIGHT ARM")) return false;
  const Answer s = call(c, "GET", "/api/state");
  if (!must(s, "GET /api/state")) return false;
  const json state = json::parse(s.body);
  *id = state["current_action"]["id"].get<std::int64_t>();
  return true;
}

// The API's documented answer to a command or an edit while an action executes: 409 with
// the session's "I am executing an action. Say stop execution first." or the edit
// check's "...: an action is executing; say stop execution first".
bool refusedAsExecuting(const std::string& body) {
  return body.find("I am executing an action") != std::string::npos ||
         body.find("an action is executing") != std::string::npos;
}

// What one request group measured.
struct Tally {
  std::vector<double> ms;
  long ok = 0;
  long wrong_time = 0;  // 409 "I am executing an action..."
  long unexpected = 0;
};

struct Shared {
  std::mutex mutex;
  Tally reads, edits, commands;
  std::vector<std::string> unexpected_examples;
  void record(Tally& t, const Answer& a, bool may_be_wrong_time) {
    std::lock_guard<std::mutex> lock(mutex);
    t.ms.push_back(a.ms);
    if (a.status == 200) {
      ++t.ok;
    } else if (a.status == 409 && may_be_wrong_time && refusedAsExecuting(a.body)) {
      ++t.wrong_time;
    } else {
      ++t.unexpected;
      if (unexpected_examples.size() < 10)
        unexpected_examples.push_back(std::to_string(a.status) + " " + a.body + a.transport_error);
    }
  }
};

// One editor's step and what it sent: the x of the step's relative pose, per edit.
struct EditorLog {
  int step = 0;
  json base_pose;                         // the step's relative pose before the run
  std::vector<double> acked_x;            // values of the edits answered 200, in order
  std::vector<double> unknown_x;          // values of edits with no answer (may or may not be stored)
  bool unknown_after_last_ack = false;    // an unanswered edit followed the last acknowledged one
};

void runEditor(int e, const LoadOptions& o, int port, Clock::time_point start, Clock::time_point end,
               EditorLog* log, Shared* shared) {
  auto client = clientFor(port);
  const double period = o.editors / o.rate;  // s between this editor's requests
  Clock::time_point next = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period * e / o.editors));
  Clock::time_point next_execute = start;
  long n = 0;
  const double x0 = log->base_pose["position"][0].get<double>();
  while (true) {
    std::this_thread::sleep_until(next);
    if (Clock::now() >= end) break;
    next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
    if (e == 0 && Clock::now() >= next_execute) {
      next_execute += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.execute_every_s));
      shared->record(shared->commands, call(*client, "POST", "/api/command", {{"command", "execute_action"}}), true);
    } else if (n % 2 == 0) {
      shared->record(shared->reads, call(*client, "GET", "/api/state"), false);
      ++n;
    } else {
      // A value no other edit of this step has: a lost or reordered edit cannot hide.
      const double x = x0 + 1e-6 * static_cast<double>(n);
      json p = log->base_pose;
      p["position"][0] = x;
      const Answer a =
          call(*client, "POST", "/api/edit", {{"kind", "set_relative_pose"}, {"step", log->step}, {"arm", "right"}, {"pose", p}});
      shared->record(shared->edits, a, true);
      if (a.status == 200) {
        log->acked_x.push_back(x);
        log->unknown_after_last_ack = false;
      } else if (a.status == 0) {
        log->unknown_x.push_back(x);
        log->unknown_after_last_ack = true;
      }
      ++n;
    }
  }
}

// One event-stream client for the whole run. Counts events; false when the stream
// failed or ended before `stop`.
struct StreamLog {
  long events = 0;
  bool failed = false;
  std::string why;
};

void runStream(int port, const std::atomic<bool>* stop, StreamLog* log) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(10, 0);
  std::string carry;
  httplib::Result r = client.Get("/api/events", [&](const char* data, std::size_t len) {
    carry.append(data, len);
    for (std::size_t eol; (eol = carry.find('\n')) != std::string::npos; carry.erase(0, eol + 1))
      if (carry.compare(0, 7, "event: ") == 0) ++log->events;
    return !stop->load();
  });
  if (stop->load()) return;  // cancelled by us: the expected end
  log->failed = true;
  log->why = r ? "stream ended with status " + std::to_string(r->status) : httplib::to_string(r.error());
}


struct Verdict {
  std::string integrity;
  long acked = 0;
  long lost = 0;  // steps whose stored value is not their last acknowledged edit
  std::vector<std::string> lost_examples;
};

// Reads the library back (SQLite, read-only) and compares each step with its editor's log.
Verdict checkLibrary(const std::string& path, std::int64_t id, const std::vector<EditorLog>& logs) {
  Verdict v;
  v.integrity = pbd::libraryIntegrity(path);
  pbd::ActionLibrary::OpenOptions ro;
  ro.read_only = true;
  const pbd::ActionLibrary library = pbd::ActionLibrary::open(path, ro);
  const std::optional<pbd::Action> action = library.load(id);
  for (const EditorLog& log : logs) {
    v.acked += static_cast<long>(log.acked_x.size());
    if (log.acked_x.empty()) continue;
    std::ostringstream where;
    where << "step " << log.step;
    if (!action || log.step >= static_cast<int>(action->steps.size())) {
      ++v.lost;
      v.lost_examples.push_back(where.str() + ": not in the library");
      continue;
    }
    const double stored = action->steps[log.step].arm(pbd::Arm::kRight).pose.translation().x();
    bool ok = std::abs(stored - log.acked_x.back()) < 1e-9;
    if (!ok && log.unknown_after_last_ack)
      for (double x : log.unknown_x) ok = ok || std::abs(stored - x) < 1e-9;
    if (!ok) {
      ++v.lost;
      v.lost_examples.push_back(where.str() + ": stored x " + pbd::fixed(stored, 7) + ", last acknowledged " +
                                pbd::fixed(log.acked_x.back(), 7));
    }
  }
  return v;
}

json tallyJson(const Tally& t) {
  return {{"requests", t.ms.size()},  {"ok", t.ok}, {"wrong_time_409", t.wrong_time}, {"unexpected", t.unexpected},
          {"p50_ms", pbd::percentile(t.ms, 0.5)}, {"p99_ms", pbd::percentile(t.ms, 0.99)}, {"max_ms", pbd::maxValue(t.ms)}};
}

void printTable(const json& r) {
  std::cout << "pbd serve load: " << r["duration_s"] << " s, " << r["rate"] << " requests/s from " << r["editors"]
            << " editors, " << r["sse_clients"] << " event streams\n\n";
  std::cout << "| requests | sent | 200 | 409 executing (documented) | unexpected | p50 ms | p99 ms | max ms |\n"
               "|---|---|---|---|---|---|---|---|\n";
  for (const char* k : {"reads", "edits", "commands"}) {
    const json& t = r[k];
    std::cout << "| " << k << " | " << t["requests"] << " | " << t["ok"] << " | " << t["wrong_time_409"] << " | "
              << t["unexpected"] << " | " << pbd::fixed(t["p50_ms"], 1) << " | " << pbd::fixed(t["p99_ms"], 1) << " | "
              << pbd::fixed(t["max_ms"], 1) << " |\n";
  }
  std::cout << "\nexecutions started: " << r["executions_started"] << "\n"
            << "event streams: " << r["streams_failed"] << " failed, events per stream " << r["events_min"] << ".."
            << r["events_max"] << "\n"
            << "server RSS: " << r["rss_start_kb"] << " kB at start, " << r["rss_end_kb"] << " kB at end (max "
            << r["rss_max_kb"] << "); every tenth of the run:";
  for (const auto& kb : r["rss_curve_kb"]) std::cout << " " << kb;
  std::cout << "; over the second half " << r["rss_late_growth_kb"] << " kB";
  if (r.contains("max_late_growth_kb")) std::cout << " (bound " << r["max_late_growth_kb"] << ")";
  std::cout << "\n"
            << "library: integrity_check " << r["integrity"] << ", acknowledged edits " << r["acked_edits"]
            << ", steps not holding their last acknowledged edit " << r["lost_edits"] << "\n"
            << "server exit status: " << r["server_exit"] << "\n";
  for (const auto& e : r["unexpected_examples"]) std::cout << "  unexpected: " << e.get<std::string>() << "\n";
  for (const auto& e : r["lost_examples"]) std::cout << "  lost: " << e.get<std::string>() << "\n";
  std::cout << "result: " << (r["passed"].get<bool>() ? "PASS" : "FAIL") << "\n";
}

int run(const LoadOptions& o) {
  const fs::path dir = fs::temp_directory_path() / ("pbd-serve-load-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string library = (dir / "actions.db").string();
  Server server;
  std::string why;
  if (!startServer(o, library, &server, &why)) {
    std::cerr << "pbd_serve_load: " << why << "\n";
    stopServer(&server, 5);
    return 1;
  }
  auto setup = clientFor(server.port);
  std::int64_t id = 0;
  if (!demonstrate(*setup, o.editors, &id, &why)) {
    std::cerr << "pbd_serve_load: programming the action: " << why << "\n";
    stopServer(&server, o.start_timeout_s);
    return 1;
  }
  const json state = json::parse(call(*setup, "GET", "/api/state").body);
  std::vector<EditorLog> logs(o.editors);
  for (int e = 0; e < o.editors; ++e) {
    logs[e].step = e;
    logs[e].base_pose = state["current_action"]["steps"][e]["right"]["pose"];
  }

  // The event streams first (they hold a worker each), then the editors.
  std::atomic<bool> stop{false};
  std::vector<StreamLog> streams(o.sse_clients);
  std::vector<std::thread> stream_threads;
  for (int i = 0; i < o.sse_clients; ++i) stream_threads.emplace_back(runStream, server.port, &stop, &streams[i]);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));

  const long rss_start = rssKb(server.pid);
  long rss_max = rss_start;
  Shared shared;
  const Clock::time_point start = Clock::now();
  const Clock::time_point end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.duration_s));
  std::vector<std::thread> editors;
  for (int e = 0; e < o.editors; ++e) editors.emplace_back(runEditor, e, std::cref(o), server.port, start, end, &logs[e], &shared);
  // RSS every 0.2 s for the maximum, and every tenth of the run for the curve; the
  // first sample past half the run for the late growth.
  std::vector<long> rss_curve;
  long rss_half = -1;
  const Clock::time_point half = start + (end - start) / 2;
  Clock::time_point next_curve = start;
  while (Clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const long rss = rssKb(server.pid);
    rss_max = std::max(rss_max, rss);
    if (rss_half < 0 && Clock::now() >= half) rss_half = rss;
    if (Clock::now() >= next_curve) {
      rss_curve.push_back(rss);
      next_curve += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.duration_s / 10));
    }
  }
  for (auto& t : editors) t.join();
  const long rss_end = rssKb(server.pid);
  rss_max = std::max(rss_max, rss_end);
  const long rss_late_growth = rss_end - (rss_half < 0 ? rss_start : rss_half);
  stop = true;
  for (auto& t : stream_threads) t.join();
  call(*setup, "POST", "/api/command", {{"command", "stop_execution"}});
  setup.reset();
  const int exit_status = stopServer(&server, o.start_timeout_s);

  const Verdict v = checkLibrary(library, id, logs);
  long events_min = streams.empty() ? 0 : streams[0].events, events_max = 0, streams_failed = 0;
  for (const StreamLog& s : streams) {
    events_min = std::min(events_min, s.events);
    events_max = std::max(events_max, s.events);
    if (s.failed) {
      ++streams_failed;
      if (shared.unexpected_examples.size() < 10) shared.unexpected_examples.push_back("event stream: " + s.why);
    }
  }
  const long unexpected = shared.reads.unexpected + shared.edits.unexpected + shared.commands.unexpected + streams_failed;
  json r = {{"duration_s", o.duration_s},
            {"rate", o.rate},
            {"editors", o.editors},
            {"sse_clients", o.sse_clients},
            {"reads", tallyJson(shared.reads)},
            {"edits", tallyJson(shared.edits)},
            {"commands", tallyJson(shared.commands)},
            {"executions_started", shared.commands.ok},
            {"streams_failed", streams_failed},
            {"events_min", events_min},
            {"events_max", events_max},
            {"unexpected_errors", unexpected},
            {"unexpected_examples", shared.unexpected_examples},
            {"rss_start_kb", rss_start},
            {"rss_end_kb", rss_end},
            {"rss_max_kb", rss_max},
            {"rss_curve_kb", rss_curve},
            {"rss_late_growth_kb", rss_late_growth},
            {"integrity", v.integrity},
            {"acked_edits", v.acked},
            {"lost_edits", v.lost},
            {"lost_examples", v.lost_examples},
            {"server_exit", exit_status}};
  bool late_growth_ok = true;
  if (o.max_late_growth_mb > 0) {
    const long bound_kb = std::lround(o.max_late_growth_mb * 1000.0);
    r["max_late_growth_kb"] = bound_kb;
    late_growth_ok = rss_late_growth <= bound_kb;
    if (!late_growth_ok)
      std::cerr << "pbd_serve_load: the server's RSS grew by " << rss_late_growth << " kB over the second half of the run, "
                << "more than --max-late-growth-mb " << o.max_late_growth_mb << "\n";
  }
  const bool passed =
      unexpected == 0 && v.lost == 0 && v.acked > 0 && v.integrity == "ok" && exit_status == 0 && late_growth_ok;
  r["passed"] = passed;
  if (o.json)
    std::cout << r.dump(2) << "\n";
  else
    printTable(r);
  if (v.acked == 0) std::cerr << "pbd_serve_load: no edit was acknowledged, so none could be checked\n";
  std::error_code ec;
  fs::remove_all(dir, ec);
  return passed ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  LoadOptions o;
  CLI::App app{"Load test of `pbd serve` on loopback: event streams, editors and an executing action"};
  app.add_option("--pbd", o.pbd, "The pbd program")->required();
  app.add_option("--gui-dir", o.gui_dir, "GUI folder for pbd serve")->required();
  app.add_option("--duration", o.duration_s, "Seconds of load")->capture_default_str();
  app.add_option("--rate", o.rate, "Requests per second, all editors together")->capture_default_str();
  app.add_option("--sse", o.sse_clients, "Event-stream clients")->capture_default_str();
  app.add_option("--editors", o.editors, "Editors (one step each)")->capture_default_str();
  app.add_option("--execute-every", o.execute_every_s, "Seconds between EXECUTE ACTION requests")->capture_default_str();
  app.add_option("--start-timeout", o.start_timeout_s, "Seconds the server may take to start or stop")->capture_default_str();
  app.add_option("--max-late-growth-mb", o.max_late_growth_mb,
                 "Fail when the server's RSS grows by more than this over the second half of the run, MB (0: not checked)")
      ->capture_default_str();
  app.add_flag("--json", o.json, "Print the results as JSON");
  app.add_flag("--skip-without-gui", o.skip_without_gui, "Exit 77 when the GUI folder is not built");
  CLI11_PARSE(app, argc, argv);
  std::string why;
  if (!o.IsValid(&why)) {
    std::cerr << "pbd_serve_load: " << why << "\n";
    return 2;
  }
  if (o.skip_without_gui && !fs::exists(fs::path(o.gui_dir) / "vendor" / "three" / "three.module.js")) {
    std::cout << "pbd_serve_load: skipped: the GUI in " << o.gui_dir << " is not built (scripts/build-gui.sh)\n";
    return 77;
  }
  signal(SIGPIPE, SIG_IGN);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::cerr << "pbd_serve_load: " << e.what() << "\n";
    return 1;
  }
}
