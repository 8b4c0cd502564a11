// Cross-site protection of `pbd serve` (apps/serve_guard.h): the guard's rules alone, and
// each attack a stranger's web page can make, against the real HTTP server on loopback (a page of
// another origin posting text/plain, a DNS-rebinding Host, a form post, a cross-origin read),
// checking the 403, its reason, and that the library and the state did not change.
#include <Eigen/Core>  // before httplib: see apps/serve_http.cpp

#include "serve_api.h"
#include "serve_guard.h"
#include "serve_http.h"
#include "serve_stack.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <httplib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "util/test_util.h"

namespace pbd::serve {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

GuardRequest post(const std::string& host, std::optional<std::string> origin, const std::string& type) {
  return {"POST", "/api/command", host, std::move(origin), type};
}

TEST(RequestGuard, LoopbackServerAcceptsItsOwnPageOnly) {
  const RequestGuard guard({});
  EXPECT_TRUE(guard.check(post("127.0.0.1:8080", "http://127.0.0.1:8080", "application/json")).allowed());
  EXPECT_TRUE(guard.check(post("localhost:8080", "http://localhost:8080", "application/json; charset=utf-8")).allowed());
  EXPECT_TRUE(guard.check(post("[::1]:8080", std::nullopt, "Application/JSON")).allowed());
  EXPECT_TRUE(guard.check(post("127.0.0.2", std::nullopt, "application/json")).allowed());  // 127.0.0.0/8
  // A script without a browser (curl) sends no Origin: allowed with the JSON type.
  EXPECT_TRUE(guard.check(post("127.0.0.1:8080", std::nullopt, "application/json")).allowed());

  const GuardDecision cross = guard.check(post("127.0.0.1:8080", "http://evil.example", "text/plain"));
  EXPECT_EQ(cross.outcome, GuardOutcome::kForeignOrigin);
  EXPECT_THAT(cross.message, HasSubstr("'http://evil.example'"));
  EXPECT_EQ(guard.check(post("127.0.0.1:8080", "null", "application/json")).outcome, GuardOutcome::kForeignOrigin);
  // Same host, another port: another origin (another local program's page).
  EXPECT_EQ(guard.check(post("127.0.0.1:8080", "http://127.0.0.1:9999", "application/json")).outcome,
            GuardOutcome::kForeignOrigin);
  const GuardDecision rebinding = guard.check(post("evil.example:8080", "http://evil.example:8080", "application/json"));
  EXPECT_EQ(rebinding.outcome, GuardOutcome::kForeignHost);
  EXPECT_THAT(rebinding.message, HasSubstr("Host 'evil.example:8080'"));
  EXPECT_EQ(guard.check(post("10.1.2.3:8080", std::nullopt, "application/json")).outcome, GuardOutcome::kForeignHost);
  EXPECT_EQ(guard.check(post("localhost.evil.example", std::nullopt, "application/json")).outcome,
            GuardOutcome::kForeignHost);
  EXPECT_EQ(guard.check(post("127.0.0.1:80:80", std::nullopt, "application/json")).outcome, GuardOutcome::kForeignHost);
  EXPECT_EQ(guard.check(post("", std::nullopt, "application/json")).outcome, GuardOutcome::kNoHost);
  EXPECT_EQ(guard.check({"POST", "/api/command", std::nullopt, std::nullopt, "application/json"}).outcome,
            GuardOutcome::kNoHost);

  for (const char* type : {"text/plain", "application/x-www-form-urlencoded", "multipart/form-data; boundary=x", "",
                           "application/jsonx", "text/json"}) {
    const GuardDecision d = guard.check(post("127.0.0.1:8080", std::nullopt, type));
    EXPECT_EQ(d.outcome, GuardOutcome::kNotJson) << type;
    EXPECT_THAT(d.message, HasSubstr("needs Content-Type application/json")) << type;
  }
}

TEST(RequestGuard, ReadsAreGuardedByHostAndOriginButNeedNoType) {
  const RequestGuard guard({});
  EXPECT_TRUE(guard.check({"GET", "/api/state", "127.0.0.1:8080", std::nullopt, ""}).allowed());
  EXPECT_EQ(guard.check({"GET", "/api/state", "127.0.0.1:8080", "http://evil.example", ""}).outcome,
            GuardOutcome::kForeignOrigin);
  EXPECT_EQ(guard.check({"GET", "/api/events", "127.0.0.1:8080", "https://evil.example", ""}).outcome,
            GuardOutcome::kForeignOrigin);
  // The GUI's files: Host checked (a rebinding page must not read them either), Origin not
  // (a module script of the page itself sends one).
  EXPECT_TRUE(guard.check({"GET", "/app.js", "127.0.0.1:8080", "http://127.0.0.1:8080", ""}).allowed());
  EXPECT_EQ(guard.check({"GET", "/", "evil.example:8080", std::nullopt, ""}).outcome, GuardOutcome::kForeignHost);
  // Other methods than GET and HEAD need the JSON type too.
  EXPECT_EQ(guard.check({"PUT", "/api/edit", "127.0.0.1:8080", std::nullopt, "text/plain"}).outcome,
            GuardOutcome::kNotJson);
}

TEST(RequestGuard, BoundAddressAllowedHostsAndOptions) {
  RequestGuardOptions o;
  o.bind = "192.0.2.7";
  o.allowed_hosts = {"PR2.Lab.example", "2001:db8::1"};
  const RequestGuard guard(o);
  EXPECT_TRUE(guard.check(post("192.0.2.7:8080", "http://192.0.2.7:8080", "application/json")).allowed());
  EXPECT_TRUE(guard.check(post("pr2.lab.example:8080", "http://PR2.lab.example:8080", "application/json")).allowed());
  EXPECT_TRUE(guard.check(post("[2001:db8::1]:8080", std::nullopt, "application/json")).allowed());
  EXPECT_EQ(guard.check(post("192.0.2.8:8080", std::nullopt, "application/json")).outcome, GuardOutcome::kForeignHost);

  std::string why;
  for (const char* bad : {"", "http://pr2", "pr2:8080", "pr2/x", "a b", "user@pr2", "[::1]"}) {
    RequestGuardOptions b;
    b.allowed_hosts = {bad};
    EXPECT_FALSE(b.IsValid(&why)) << bad;
    EXPECT_THAT(why, HasSubstr("host")) << bad;
  }
  RequestGuardOptions b;
  b.allowed_hosts = {"bad host"};
  EXPECT_THROW_WITH_MESSAGE(RequestGuard{b}, std::invalid_argument, HasSubstr("'bad host'"));
}

TEST(RequestGuard, WildcardBindAcceptsThisMachinesAddresses) {
  RequestGuardOptions o;
  o.bind = "0.0.0.0";
  const RequestGuard guard(o);
  EXPECT_TRUE(guard.hosts().count("127.0.0.1"));
  EXPECT_FALSE(guard.hosts().count("0.0.0.0"));
  EXPECT_EQ(guard.check(post("evil.example", std::nullopt, "application/json")).outcome, GuardOutcome::kForeignHost);
}

TEST(TokenMatches, ComparesWholeStrings) {
  EXPECT_TRUE(tokenMatches("s3cret", "s3cret"));
  EXPECT_FALSE(tokenMatches("s3cre", "s3cret"));
  EXPECT_FALSE(tokenMatches("s3crett", "s3cret"));
  EXPECT_FALSE(tokenMatches("s3creT", "s3cret"));
  EXPECT_FALSE(tokenMatches("", "s3cret"));
  EXPECT_FALSE(tokenMatches(std::string("s3cret\0x", 8), "s3cret"));
  EXPECT_TRUE(tokenMatches("", ""));
}

// The real server on loopback over the real stack (simulated PR2, SQLite library).
class ServeGuardHttpTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServeStackOptions so;
    so.library_path = dir.file("actions.db");
    so.real_time_factor = 0.0;
    so.gripper_motion_time = 0.0;
    ASSERT_THAT(ServeStack::create(so, &stack), IsOk());
    std::filesystem::create_directories(dir.path() / "gui");
    std::ofstream(dir.path() / "gui" / "index.html") << "<html>pbd</html>";
  }
  void TearDown() override {
    if (server) server->stop();
  }
  void serve(std::vector<std::string> allowed_hosts = {}, std::string token = "") {
    HttpServerOptions o;
    o.port = 0;
    o.gui_dir = (dir.path() / "gui").string();
    o.allowed_hosts = std::move(allowed_hosts);
    o.token = std::move(token);
    server = std::make_unique<HttpServer>(stack->api(), o);
    ASSERT_THAT(server->start(), IsOk());
    own = "127.0.0.1:" + std::to_string(server->port());
  }
  httplib::Result send(const std::string& method, const std::string& path, httplib::Headers headers,
                       const std::string& body = "", const std::string& type = "application/json") {
    httplib::Client client("127.0.0.1", server->port());
    if (method == "GET") return client.Get(path.c_str(), headers);
    return client.Post(path.c_str(), headers, body, type.c_str());
  }
  // Expects a 403 naming `reason`, and no action, no current action and the world as it was.
  void expectRefused(const httplib::Result& res, const std::string& reason) {
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 403) << res->body;
    EXPECT_THAT(json::parse(res->body)["error"].get<std::string>(), HasSubstr(reason));
    const json s = json::parse(stack->api().stateJson());
    EXPECT_TRUE(s["actions"].empty()) << s["actions"].dump();
    EXPECT_TRUE(s["current_action"].is_null());
  }

  test::TempDir dir;
  std::unique_ptr<ServeStack> stack;
  std::unique_ptr<HttpServer> server;
  std::string own;  // "127.0.0.1:<port>"
};

const char* kCreate = R"({"command": "create new action"})";

TEST_F(ServeGuardHttpTest, TextPlainFromAnotherOriginIsRefused) {
  serve();
  expectRefused(send("POST", "/api/command", {{"Origin", "http://evil.example"}}, kCreate, "text/plain"),
                "another origin ('http://evil.example')");
  // Even with the JSON type (a preflight the browser would need, and would not get).
  expectRefused(send("POST", "/api/command", {{"Origin", "http://evil.example"}}, kCreate), "another origin");
  // A form post (no Origin: an old browser or a privacy extension) is refused by its type.
  expectRefused(send("POST", "/api/command", {}, "command=create+new+action", "application/x-www-form-urlencoded"),
                "needs Content-Type application/json");
  expectRefused(send("POST", "/api/command", {}, kCreate, "text/plain"), "(got 'text/plain')");
}

TEST_F(ServeGuardHttpTest, DnsRebindingHostIsRefusedForApiAndFiles) {
  serve();
  const std::string evil = "evil.example:" + std::to_string(server->port());
  expectRefused(send("POST", "/api/command", {{"Host", evil}}, R"({"command": "record object poses"})"),
                "Host '" + evil + "' is not this server's");
  expectRefused(send("GET", "/api/state", {{"Host", evil}}), "DNS rebinding");
  expectRefused(send("GET", "/", {{"Host", evil}}), "DNS rebinding");
  auto res = send("GET", "/api/events", {{"Host", evil}});
  expectRefused(res, "DNS rebinding");
}

TEST_F(ServeGuardHttpTest, CrossOriginReadsOfStateAndEventsAreRefused) {
  serve();
  expectRefused(send("GET", "/api/state", {{"Origin", "http://evil.example"}}), "another origin");
  expectRefused(send("GET", "/api/events", {{"Origin", "http://evil.example"}}), "another origin");
  expectRefused(send("GET", "/api/reachability", {{"Origin", "null"}}), "another origin ('null')");
}

TEST_F(ServeGuardHttpTest, TheServersOwnPageAndScriptsWork) {
  serve({"pr2.lab.example"});
  auto res = send("POST", "/api/command", {{"Origin", "http://" + own}}, kCreate);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  EXPECT_THAT(res->body, HasSubstr("Created action 1."));
  const std::string port = std::to_string(server->port());
  res = send("GET", "/api/state", {{"Host", "localhost:" + port}, {"Origin", "http://localhost:" + port}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  res = send("GET", "/api/state", {{"Host", "pr2.lab.example:" + port}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  res = send("GET", "/", {});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->body, "<html>pbd</html>");
}

// A TCP connection to 127.0.0.1:port; -1 when refused.
int connectLoopback(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0) return fd;
  close(fd);
  return -1;
}

// Sends `request` as it is on a new connection; returns what the server answered.
std::string rawExchange(int port, const std::string& request) {
  const int fd = connectLoopback(port);
  if (fd < 0) return "";
  (void)!write(fd, request.data(), request.size());
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(fd, buf, sizeof(buf))) > 0;) out.append(buf, static_cast<std::size_t>(n));
  close(fd);
  return out;
}

TEST_F(ServeGuardHttpTest, RequestWithoutHostIsRefused) {
  serve();
  const std::string body = kCreate;
  const std::string reply = rawExchange(server->port(), "POST /api/command HTTP/1.0\r\nConnection: close\r\nContent-Type: application/json\r\n"
                                                        "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
  EXPECT_EQ(reply.rfind("HTTP/1.1 403", 0), 0u) << reply;
  EXPECT_THAT(reply, HasSubstr("no Host header"));
  EXPECT_TRUE(json::parse(stack->api().stateJson())["actions"].empty());
}

// Sends `headers` (announcing a large body) and then up to `send` bytes of the body, as
// long as the server takes them; returns the server's answer, read until its JSON body
// ends, for at most `wait_ms`.
std::string announceLargeBody(int port, const std::string& headers, std::size_t send, int wait_ms) {
  const int fd = connectLoopback(port);
  if (fd < 0) return "";
  (void)!write(fd, headers.data(), headers.size());
  const std::string chunk(64 * 1024, '{');
  timeval tv{0, 200000};
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
  for (std::size_t sent = 0; sent < send;) {
    const ssize_t n = ::send(fd, chunk.data(), chunk.size(), MSG_NOSIGNAL);
    if (n <= 0) break;  // the server closed the connection (or stopped reading)
    sent += static_cast<std::size_t>(n);
  }
  tv = {0, wait_ms * 1000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  std::string out;
  char buf[4096];
  for (ssize_t n; out.find("\"}") == std::string::npos && (n = read(fd, buf, sizeof(buf))) > 0;)
    out.append(buf, static_cast<std::size_t>(n));
  close(fd);
  return out;
}

TEST_F(ServeGuardHttpTest, OneGigabyteBodyIsRefusedBeforeItIsRead) {
  serve();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string reply = announceLargeBody(
      server->port(),
      "POST /api/command HTTP/1.1\r\nHost: " + own + "\r\nContent-Type: application/json\r\nContent-Length: 1073741824\r\n\r\n",
      8u << 20, 2000);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(reply.rfind("HTTP/1.1 413", 0), 0u) << reply.substr(0, 200);
  EXPECT_THAT(reply, HasSubstr("1073741824 bytes is larger than the limit of 1048576 bytes"));
  EXPECT_LT(seconds, 3.0) << "the server read the body before answering";
  const std::string chunked = announceLargeBody(
      server->port(),
      "POST /api/command HTTP/1.1\r\nHost: " + own + "\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n",
      1u << 20, 2000);
  EXPECT_EQ(chunked.rfind("HTTP/1.1 411", 0), 0u) << chunked.substr(0, 200);
  EXPECT_THAT(chunked, HasSubstr("send Content-Length"));
  // The server still answers, and nothing changed.
  auto res = send("POST", "/api/command", {}, kCreate);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(stack->api().stateJson())["actions"].size(), 1u);
}

TEST_F(ServeGuardHttpTest, TokenIsCheckedAfterTheGuard) {
  serve({}, "s3cret");
  expectRefused(send("POST", "/api/command", {{"Authorization", "Bearer s3cret"}}, kCreate, "text/plain"),
                "needs Content-Type");
  auto res = send("POST", "/api/command", {{"Authorization", "Bearer s3cre"}}, kCreate);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  res = send("POST", "/api/command", {{"Authorization", "Bearer s3cret"}}, kCreate);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
}

}  // namespace
}  // namespace pbd::serve
