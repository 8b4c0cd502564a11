// Faults under `pbd serve` (the JSON API on the real stack: simulated PR2, SQLite library):
// the library's disk full, and its file deleted or made read-only, mid-session; 10,000
// connections opened and left idle (the HTTP server). SQLite's default VFS is wrapped (sqlite.org/vfs.html)
// so that, while `g_disk_full` is set, every write fails with SQLITE_FULL, as on a full disk;
// the session must refuse the edit with a message naming the cause, keep what the library
// holds, and go on once space is back, the file passing `PRAGMA integrity_check`.
#include <netinet/in.h>
#include <poll.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "pbd/core/action_library.h"
#include "serve_api.h"
#include "serve_http.h"
#include "serve_stack.h"
#include "util/test_util.h"

// After Eigen (through serve_api.h): httplib's <resolv.h> defines `_res`.
#include <httplib.h>

namespace pbd::serve {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

std::atomic<bool> g_disk_full{false};
sqlite3_vfs* g_real_vfs = nullptr;

// A file of the wrapping VFS: the real file follows this struct in the same allocation.
struct FullFile {
  sqlite3_file base;
  sqlite3_file* real;
};
sqlite3_io_methods g_methods;

sqlite3_file* realOf(sqlite3_file* f) { return reinterpret_cast<FullFile*>(f)->real; }
int fullWrite(sqlite3_file* f, const void* data, int n, sqlite3_int64 offset) {
  if (g_disk_full) return SQLITE_FULL;
  return realOf(f)->pMethods->xWrite(realOf(f), data, n, offset);
}
int fullTruncate(sqlite3_file* f, sqlite3_int64 size) {
  if (g_disk_full) return SQLITE_FULL;
  return realOf(f)->pMethods->xTruncate(realOf(f), size);
}
int fullOpen(sqlite3_vfs* vfs, const char* name, sqlite3_file* file, int flags, int* out_flags) {
  auto* f = reinterpret_cast<FullFile*>(file);
  f->real = reinterpret_cast<sqlite3_file*>(f + 1);
  const int rc = g_real_vfs->xOpen(g_real_vfs, name, f->real, flags, out_flags);
  (void)vfs;
  if (rc != SQLITE_OK || !f->real->pMethods) {
    f->base.pMethods = nullptr;
    return rc;
  }
  // Every method passes through but the two that grow or shrink the file.
  static const bool once = [&] {
    const sqlite3_io_methods& r = *f->real->pMethods;
    g_methods = r;
    g_methods.xClose = [](sqlite3_file* x) { return realOf(x)->pMethods->xClose(realOf(x)); };
    g_methods.xRead = [](sqlite3_file* x, void* d, int n, sqlite3_int64 o) { return realOf(x)->pMethods->xRead(realOf(x), d, n, o); };
    g_methods.xWrite = fullWrite;
    g_methods.xTruncate = fullTruncate;
    g_methods.xSync = [](sqlite3_file* x, int fl) { return realOf(x)->pMethods->xSync(realOf(x), fl); };
    g_methods.xFileSize = [](sqlite3_file* x, sqlite3_int64* s) { return realOf(x)->pMethods->xFileSize(realOf(x), s); };
    g_methods.xLock = [](sqlite3_file* x, int l) { return realOf(x)->pMethods->xLock(realOf(x), l); };
    g_methods.xUnlock = [](sqlite3_file* x, int l) { return realOf(x)->pMethods->xUnlock(realOf(x), l); };
    g_methods.xCheckReservedLock = [](sqlite3_file* x, int* o) { return realOf(x)->pMethods->xCheckReservedLock(realOf(x), o); };
    g_methods.xFileControl = [](sqlite3_file* x, int op, void* a) { return realOf(x)->pMethods->xFileControl(realOf(x), op, a); };
    g_methods.xSectorSize = [](sqlite3_file* x) { return realOf(x)->pMethods->xSectorSize(realOf(x)); };
    g_methods.xDeviceCharacteristics = [](sqlite3_file* x) { return realOf(x)->pMethods->xDeviceCharacteristics(realOf(x)); };
    g_methods.xShmMap = [](sqlite3_file* x, int r, int s, int e, void volatile** p) { return realOf(x)->pMethods->xShmMap(realOf(x), r, s, e, p); };
    g_methods.xShmLock = [](sqlite3_file* x, int o, int n, int fl) { return realOf(x)->pMethods->xShmLock(realOf(x), o, n, fl); };
    g_methods.xShmBarrier = [](sqlite3_file* x) { realOf(x)->pMethods->xShmBarrier(realOf(x)); };
    g_methods.xShmUnmap = [](sqlite3_file* x, int d) { return realOf(x)->pMethods->xShmUnmap(realOf(x), d); };
    g_methods.xFetch = [](sqlite3_file* x, sqlite3_int64 o, int n, void** p) { return realOf(x)->pMethods->xFetch(realOf(x), o, n, p); };
    g_methods.xUnfetch = [](sqlite3_file* x, sqlite3_int64 o, void* p) { return realOf(x)->pMethods->xUnfetch(realOf(x), o, p); };
    return true;
  }();
  (void)once;
  f->base.pMethods = &g_methods;
  return rc;
}

// Makes the wrapper SQLite's default VFS (ActionLibrary opens with the default).
void installFullDiskVfs() {
  static sqlite3_vfs vfs;
  static const bool done = [] {
    g_real_vfs = sqlite3_vfs_find(nullptr);
    vfs = *g_real_vfs;
    vfs.zName = "pbd-test-full-disk";
    vfs.szOsFile = static_cast<int>(sizeof(FullFile)) + g_real_vfs->szOsFile;
    vfs.xOpen = fullOpen;
    return sqlite3_vfs_register(&vfs, 1) == SQLITE_OK;
  }();
  ASSERT_TRUE(done);
}


class ServeFaultsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    installFullDiskVfs();
    ServeStackOptions o;
    o.library_path = path;
    o.real_time_factor = 0.0;
    o.gripper_motion_time = 0.0;
    ASSERT_THAT(ServeStack::create(o, &stack), IsOk());
  }
  void TearDown() override { g_disk_full = false; }
  ApiReply post(const std::string& p, const json& body) { return stack->api().handle({"POST", p, body.dump()}); }
  ApiReply command(const std::string& id) { return post("/api/command", {{"command", id}}); }
  // SAVE POSE keeps no second copy of the last pose: move the released right arm to a new one.
  void moveRightArm() {
    ASSERT_EQ(command("release_right_arm").status, 200);
    const ApiReply moved =
        post("/api/arm/joints", {{"arm", "right"}, {"joints", {-0.5, 0.3, -1.0, -1.2, 0.5, -0.8, 0.2}}});
    ASSERT_EQ(moved.status, 200) << moved.body;
  }

  test::TempDir dir;
  std::string path = dir.file("actions.db");
  std::unique_ptr<ServeStack> stack;
};

TEST_F(ServeFaultsTest, DiskFullRefusesTheChangeAndKeepsTheLibrary) {
  ASSERT_EQ(command("create_new_action").status, 200);
  ASSERT_EQ(command("record_object_poses").status, 200);
  ASSERT_EQ(command("save_pose").status, 200);
  const json before = json::parse(stack->api().stateJson())["current_action"];
  ASSERT_EQ(before["steps"].size(), 1u);
  moveRightArm();

  g_disk_full = true;
  const ApiReply edit = post("/api/edit", {{"kind", "set_gripper"}, {"step", 0}, {"arm", "right"}, {"gripper", "closed"}});
  EXPECT_EQ(edit.status, 409) << edit.body;
  EXPECT_THAT(edit.body, HasSubstr("the library could not store it"));
  EXPECT_THAT(edit.body, HasSubstr("full"));
  const ApiReply save = command("save_pose");
  EXPECT_EQ(save.status, 409) << save.body;
  const ApiReply create = command("create_new_action");
  EXPECT_EQ(create.status, 409) << create.body;
  // Memory agrees with the library: the refused changes are not shown.
  const json during = json::parse(stack->api().stateJson());
  EXPECT_EQ(during["current_action"].dump(), before.dump());
  EXPECT_EQ(during["actions"].size(), 1u);

  g_disk_full = false;
  const ApiReply again = post("/api/edit", {{"kind", "set_gripper"}, {"step", 0}, {"arm", "right"}, {"gripper", "closed"}});
  EXPECT_EQ(again.status, 200) << again.body;
  stack.reset();  // closes the library
  EXPECT_EQ(libraryIntegrity(path), "ok");
  ActionLibrary library = ActionLibrary::open(path);
  ASSERT_EQ(library.list().size(), 1u);
  const auto stored = library.load(library.list()[0].id);
  ASSERT_TRUE(stored);
  ASSERT_EQ(stored->steps.size(), 1u);
  EXPECT_EQ(stored->steps[0].arm(Arm::kRight).gripper, GripperState::kClosed);
}

TEST_F(ServeFaultsTest, DeletedLibraryRefusesChangesInsteadOfLosingThem) {
  ASSERT_EQ(command("create_new_action").status, 200);
  ASSERT_EQ(command("save_pose").status, 200);
  const std::string moved = dir.file("moved.db");
  // As `rm` would (a rename keeps the file to check afterwards; the path is gone either way).
  for (const char* suffix : {"", "-wal", "-shm"})
    std::filesystem::rename(path + suffix, moved + suffix);
  moveRightArm();
  const ApiReply save = command("save_pose");
  EXPECT_EQ(save.status, 409) << save.body;
  EXPECT_THAT(save.body, HasSubstr("deleted while open"));
  EXPECT_EQ(json::parse(stack->api().stateJson())["current_action"]["steps"].size(), 1u);
  stack.reset();
  EXPECT_FALSE(std::filesystem::exists(path)) << "nothing may recreate the file behind the user's back";
  EXPECT_EQ(libraryIntegrity(moved), "ok");
  ActionLibrary library = ActionLibrary::open(moved);
  ASSERT_EQ(library.list().size(), 1u);
  EXPECT_EQ(library.load(library.list()[0].id)->steps.size(), 1u);
}

TEST_F(ServeFaultsTest, LibraryMadeReadOnlyWhileServingKeepsStoring) {
  // Permissions are checked when a file is opened (open(2)); the server's connection
  // keeps its write access, so edits go on being stored, and are there afterwards.
  ASSERT_EQ(command("create_new_action").status, 200);
  std::filesystem::permissions(path, std::filesystem::perms::owner_read | std::filesystem::perms::group_read);
  EXPECT_EQ(command("save_pose").status, 200);
  stack.reset();
  EXPECT_EQ(libraryIntegrity(path), "ok");
  std::filesystem::permissions(path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  ActionLibrary library = ActionLibrary::open(path);
  ASSERT_EQ(library.list().size(), 1u);
  EXPECT_EQ(library.load(library.list()[0].id)->steps.size(), 1u);
}

// A TCP connection to the server on loopback `port` (-1 when it fails).
int connectLoopback(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

// Descriptors open in this process now.
std::size_t openDescriptors() {
  std::size_t n = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) (void)entry, ++n;
  return n;
}

// 10,000 connections opened and never used must not keep the server from answering: they
// wait in the server's watcher, not in its 32 workers (httplib alone gives each one a
// worker for its 5 s keep-alive wait, in arrival order: a request behind 10,000 silent
// connections would wait about 10,000 / 32 * 5 s = 26 minutes), and at most
// max_idle_connections of them are kept open.
TEST_F(ServeFaultsTest, TenThousandIdleConnectionsDoNotStarveARequest) {
  constexpr int kIdle = 10000;
  // Both ends live in this process: this test's 10,000 and the server's at most 1,024.
  rlimit limit{};
  ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &limit), 0);
  const rlim_t needed = kIdle + 2048;
  if (limit.rlim_max != RLIM_INFINITY && limit.rlim_max < needed)
    GTEST_SKIP() << "needs " << needed << " file descriptors, the hard limit is " << limit.rlim_max;
  const rlimit before = limit;
  if (limit.rlim_cur != RLIM_INFINITY && limit.rlim_cur < needed) limit.rlim_cur = needed;
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &limit), 0);

  std::filesystem::create_directories(dir.path() / "gui");
  std::ofstream(dir.path() / "gui" / "index.html") << "<html>pbd</html>";
  HttpServerOptions ho;
  ho.port = 0;
  ho.gui_dir = (dir.path() / "gui").string();
  HttpServer server(stack->api(), ho);
  ASSERT_THAT(server.start(), IsOk());
  const std::size_t descriptors_before = openDescriptors();

  std::vector<int> idle;
  idle.reserve(kIdle);
  for (int i = 0; i < kIdle; ++i) {
    const int fd = connectLoopback(server.port());
    ASSERT_GE(fd, 0) << "connection " << i << ": " << std::strerror(errno);
    idle.push_back(fd);
  }

  // A normal client, with every one of them still open on this side.
  httplib::Client client("127.0.0.1", server.port());
  client.set_connection_timeout(5, 0);
  client.set_read_timeout(5, 0);
  const auto t0 = std::chrono::steady_clock::now();
  const httplib::Result state = client.Get("/api/state");
  const double state_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(state) << httplib::to_string(state.error());
  EXPECT_EQ(state->status, 200);
  EXPECT_LT(state_s, 2.0) << "GET /api/state behind 10,000 idle connections";
  RecordProperty("state_seconds", std::to_string(state_s));
  const httplib::Result created = client.Post("/api/command", R"({"command": "create_new_action"})", "application/json");
  ASSERT_TRUE(created) << httplib::to_string(created.error());
  EXPECT_EQ(created->status, 200) << created->body;

  // The server closed the connections idle longest (the first ones) to stay within its cap.
  const std::size_t server_side = openDescriptors() - descriptors_before - kIdle;
  EXPECT_LE(server_side, static_cast<std::size_t>(ho.max_idle_connections) + 64);
  pollfd first{idle.front(), POLLIN, 0};
  ASSERT_EQ(poll(&first, 1, 2000), 1);
  char byte = 0;
  EXPECT_EQ(recv(idle.front(), &byte, 1, 0), 0) << "the oldest idle connection is still open";

  for (int fd : idle) close(fd);
  server.stop();
  setrlimit(RLIMIT_NOFILE, &before);
  stack.reset();
  EXPECT_EQ(libraryIntegrity(path), "ok");
  EXPECT_EQ(ActionLibrary::open(path).list().size(), 1u);
}

// Slowloris: connections sending their request head a byte at a time, more of them than
// the server has workers (httplib alone gives each a worker, whose 5 s read timeout every
// byte restarts: 200 of them would hold all 32 workers for as long as they keep sending).
// Their heads are gathered in the server's watcher, so a normal request is answered at
// once; and each is closed idle_timeout after it connected, however it keeps trickling.
TEST_F(ServeFaultsTest, ByteAtATimeConnectionsDoNotStarveARequestAndAreClosed) {
  constexpr int kSlow = 200;
  constexpr double kIdleTimeout = 2.0;
  std::filesystem::create_directories(dir.path() / "gui");
  std::ofstream(dir.path() / "gui" / "index.html") << "<html>pbd</html>";
  HttpServerOptions ho;
  ho.port = 0;
  ho.gui_dir = (dir.path() / "gui").string();
  ho.idle_timeout = kIdleTimeout;
  HttpServer server(stack->api(), ho);
  ASSERT_THAT(server.start(), IsOk());
  const std::string head = "GET /api/state HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(server.port()) +
                           "\r\nX-Padding: " + std::string(200, 'x');  // never ends: no blank line
  std::vector<int> slow;
  const auto opened = std::chrono::steady_clock::now();
  for (int i = 0; i < kSlow; ++i) {
    const int fd = connectLoopback(server.port());
    ASSERT_GE(fd, 0) << "connection " << i << ": " << std::strerror(errno);
    slow.push_back(fd);
  }
  // One byte on each, every 50 ms, until every one is closed or 3 x idle_timeout passed.
  std::vector<double> closed_after(kSlow, -1);
  double state_s = -1;
  int state_status = 0;
  std::thread normal([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the trickle is under way
    httplib::Client client("127.0.0.1", server.port());
    client.set_read_timeout(5, 0);
    const auto t0 = std::chrono::steady_clock::now();
    const httplib::Result state = client.Get("/api/state");
    state_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state_status = state ? state->status : -1;
  });
  for (std::size_t sent = 0; sent < head.size(); ++sent) {
    const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - opened).count();
    if (now > 3 * kIdleTimeout) break;
    int open = 0;
    for (int i = 0; i < kSlow; ++i) {
      if (closed_after[i] >= 0) continue;
      char byte;
      const bool gone = recv(slow[i], &byte, 1, MSG_DONTWAIT) == 0 ||
                        send(slow[i], &head[sent], 1, MSG_NOSIGNAL | MSG_DONTWAIT) < 0;
      if (gone) closed_after[i] = now;
      open += gone ? 0 : 1;
    }
    if (open == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  normal.join();
  for (int fd : slow) close(fd);
  EXPECT_EQ(state_status, 200);
  EXPECT_LT(state_s, 1.0) << "GET /api/state beside " << kSlow << " byte-at-a-time connections";
  RecordProperty("state_seconds", std::to_string(state_s));
  int closed = 0;
  for (double t : closed_after) {
    if (t < 0) continue;
    ++closed;
    EXPECT_GE(t, kIdleTimeout - 0.1) << "closed before its idle timeout";
    EXPECT_LE(t, kIdleTimeout + 1.5) << "closed long after its idle timeout";
  }
  EXPECT_EQ(closed, kSlow) << "connections still open after " << 3 * kIdleTimeout << " s of trickling";
  server.stop();
}

// A request refused before its body is read (here by the Host check) leaves that body on
// the connection; the server closes it rather than parse the body as the next request
// (which answered the browser's next fetch on that connection with a 400).
TEST_F(ServeFaultsTest, ConnectionOfARequestRefusedUnreadIsClosed) {
  std::filesystem::create_directories(dir.path() / "gui");
  std::ofstream(dir.path() / "gui" / "index.html") << "<html>pbd</html>";
  HttpServerOptions ho;
  ho.port = 0;
  ho.gui_dir = (dir.path() / "gui").string();
  HttpServer server(stack->api(), ho);
  ASSERT_THAT(server.start(), IsOk());
  const std::string port = std::to_string(server.port());
  const std::string body = R"({"command": "create_new_action"})";
  const std::string requests = "POST /api/command HTTP/1.1\r\nHost: evil.example:" + port +
                               "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
                               "\r\n\r\n" + body + "GET /api/state HTTP/1.1\r\nHost: 127.0.0.1:" + port + "\r\n\r\n";
  const int fd = connectLoopback(server.port());
  ASSERT_GE(fd, 0) << std::strerror(errno);
  ASSERT_EQ(send(fd, requests.data(), requests.size(), MSG_NOSIGNAL), static_cast<ssize_t>(requests.size()));
  std::string answers;
  char buf[4096];
  for (pollfd p{fd, POLLIN, 0}; poll(&p, 1, 3000) == 1;) {
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    answers.append(buf, static_cast<std::size_t>(n));
  }
  close(fd);
  EXPECT_EQ(answers.rfind("HTTP/1.1 403", 0), 0u) << answers.substr(0, 200);
  EXPECT_THAT(answers, Not(HasSubstr("HTTP/1.1 400"))) << answers;
  server.stop();
  EXPECT_TRUE(json::parse(stack->api().stateJson())["actions"].empty());
}

TEST(ServeHttpIdleOptions, BadIdleLimitsAreNamed) {
  test::TempDir dir;
  HttpServerOptions o;
  o.gui_dir = dir.path().string();
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.idle_timeout = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("idle_timeout must be in [0.1, 3600] s"));
  o.idle_timeout = 10.0;
  o.max_idle_connections = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("max_idle_connections must be at least 1"));
}

}  // namespace
}  // namespace pbd::serve
