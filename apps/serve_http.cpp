// The HTTP server of `pbd serve` (serve_http.h), on cpp-httplib.
#include "serve_http.h"

// Eigen (through serve_api.h) before httplib: httplib pulls in <resolv.h>, whose
// `_res` macro breaks Eigen's product kernels, which name a parameter _res.
#include "serve_api.h"
#include "serve_guard.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <httplib.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <thread>

namespace pbd::serve {

namespace fs = std::filesystem;

bool HttpServerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (bind.empty()) return fail("bind address is empty");
  if (port < 0 || port > 65535) return fail("port " + std::to_string(port) + " is not in 0..65535");
  if (!isLoopbackAddress(bind) && token.empty())
    return fail("binding to " + bind + " (not loopback) exposes the robot to the network: give a --token");
  if (gui_dir.empty()) return fail("no GUI folder given");
  std::error_code ec;
  if (!fs::is_directory(gui_dir, ec)) return fail("GUI folder " + gui_dir + " does not exist");
  if (threads < 2) return fail("threads must be at least 2");
  if (max_body_bytes < 1024) return fail("max_body_bytes must be at least 1024");
  if (!(idle_timeout >= 0.1 && idle_timeout <= 3600)) return fail("idle_timeout must be in [0.1, 3600] s");
  if (max_idle_connections < 1) return fail("max_idle_connections must be at least 1");
  RequestGuardOptions guard;
  guard.bind = bind;
  guard.allowed_hosts = allowed_hosts;
  return guard.IsValid(error);
}

bool isLoopbackAddress(const std::string& a) {
  return a == "localhost" || a == "::1" || a.rfind("127.", 0) == 0;
}

Status resolveGuiPath(const std::string& root, const std::string& url_path, std::string* file) {
  if (url_path.empty() || url_path[0] != '/') return Status::Error("path '" + url_path + "' is not absolute");
  if (url_path.find('\\') != std::string::npos || url_path.find('\0') != std::string::npos)
    return Status::Error("path '" + url_path + "' contains a backslash or NUL");
  std::string rel = url_path.substr(1);
  if (rel.empty() || rel.back() == '/') rel += "index.html";
  // Segment check first: "..", "." and empty segments are refused outright.
  std::size_t start = 0;
  while (start <= rel.size()) {
    const std::size_t end = rel.find('/', start);
    const std::string seg = rel.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (seg.empty() || seg == "." || seg == "..")
      return Status::Error("path '" + url_path + "' has a '" + seg + "' segment (only files of the GUI folder are served)");
    if (end == std::string::npos) break;
    start = end + 1;
  }
  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec) return Status::Error("GUI folder " + root + ": " + ec.message());
  const fs::path full = fs::weakly_canonical(base / rel, ec);
  if (ec) return Status::Error("path '" + url_path + "': " + ec.message());
  // Symbolic links could still lead out: compare the resolved path with the root.
  auto mismatch = std::mismatch(base.begin(), base.end(), full.begin(), full.end());
  if (mismatch.first != base.end()) return Status::Error("path '" + url_path + "' leads outside the GUI folder");
  if (!fs::is_regular_file(full, ec)) return Status::Error("path '" + url_path + "': no such file");
  *file = full.string();
  return Status::Ok();
}

namespace {

const char* contentType(const std::string& file) {
  const std::string ext = fs::path(file).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

std::string errorJson(const std::string& message) {
  std::string out = "{\"error\":\"";
  for (char c : message) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out + "\"}";
}

using Clock = std::chrono::steady_clock;

// A connected socket as httplib's request parser reads and writes it: first the bytes the
// watcher already read (`prefix`: the request's head, perhaps more), then the socket. It
// never reads ahead (one recv per call, at most what was asked), so nothing of a following
// request is consumed; unread() is what is left of the prefix when the request is done.
// Reading stops at `deadline`: a body sent a byte at a time holds a worker that long at most.
class SocketStream final : public httplib::Stream {
 public:
  SocketStream(int fd, std::string prefix, Clock::time_point deadline, int read_timeout_ms, int write_timeout_ms)
      : fd_(fd),
        prefix_(std::move(prefix)),
        deadline_(deadline),
        read_timeout_ms_(read_timeout_ms),
        write_timeout_ms_(write_timeout_ms) {}
  bool is_readable() const override {
    if (used_ < prefix_.size()) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline_ - Clock::now()).count();
    return left > 0 && wait(POLLIN, static_cast<int>(std::min<long long>(left, read_timeout_ms_)));
  }
  bool is_writable() const override { return wait(POLLOUT, write_timeout_ms_); }
  std::string unread() const { return prefix_.substr(used_); }
  ssize_t read(char* ptr, std::size_t size) override {
    if (used_ < prefix_.size()) {
      const std::size_t n = std::min(size, prefix_.size() - used_);
      std::memcpy(ptr, prefix_.data() + used_, n);
      used_ += n;
      return static_cast<ssize_t>(n);
    }
    while (true) {
      const ssize_t n = recv(fd_, ptr, size, MSG_DONTWAIT);
      if (n >= 0) return n;
      if (errno == EINTR) continue;
      if ((errno != EAGAIN && errno != EWOULDBLOCK) || !is_readable()) return -1;
    }
  }
  ssize_t write(const char* ptr, std::size_t size) override {
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = send(fd_, ptr + done, size - done, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        if (!is_writable()) return -1;
      } else {
        return -1;
      }
    }
    return static_cast<ssize_t>(done);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { address(true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { address(false, ip, port); }
  int socket() const override { return fd_; }

 private:
  bool wait(short events, int timeout_ms) const {
    pollfd p{fd_, events, 0};
    int n;
    do n = poll(&p, 1, timeout_ms);
    while (n < 0 && errno == EINTR);
    return n > 0 && (p.revents & events);
  }
  void address(bool remote, std::string& ip, int& port) const {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    ip.clear();
    port = -1;
    if ((remote ? getpeername(fd_, reinterpret_cast<sockaddr*>(&a), &len)
                : getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len)) != 0)
      return;
    char text[INET6_ADDRSTRLEN] = {};
    if (a.ss_family == AF_INET) {
      const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
      inet_ntop(AF_INET, &v4->sin_addr, text, sizeof text);
      port = ntohs(v4->sin_port);
    } else if (a.ss_family == AF_INET6) {
      const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
      inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof text);
      port = ntohs(v6->sin6_port);
    }
    ip = text;
  }
  int fd_;
  std::string prefix_;
  std::size_t used_ = 0;
  Clock::time_point deadline_;
  int read_timeout_ms_;
  int write_timeout_ms_;
};

void closeConnection(int fd) {
  shutdown(fd, SHUT_RDWR);
  close(fd);
}

// Longest request head (request line and headers) gathered; a longer one closes its
// connection. httplib refuses lines over 8 KiB (CPPHTTPLIB_HEADER_MAX_LENGTH) anyway.
constexpr std::size_t kMaxHeadBytes = 16 * 1024;

bool headComplete(const std::string& bytes) { return bytes.find("\r\n\r\n") != std::string::npos; }

// Connections without a whole request head to read: opened and silent, sending their head
// a few bytes at a time (slowloris), or idle between keep-alive requests. One thread polls
// them all and reads what arrives; a connection whose head is complete is handed to the
// workers with it, so a worker never waits for a head. One that has waited `idle_timeout`
// without completing a head is closed (trickled bytes do not extend the wait), as is one
// whose peer closed or whose head exceeds kMaxHeadBytes; when `capacity` are waiting the
// one waiting longest is closed to make room.
class WaitingRoom {
 public:
  using Ready = std::function<void(int fd, std::string head)>;
  WaitingRoom(double idle_timeout, std::size_t capacity, Ready ready)
      : idle_timeout_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(idle_timeout))),
        capacity_(capacity),
        ready_(std::move(ready)) {
    // Non-blocking: a wake-up written while the pipe is full is not needed (one is pending).
    if (pipe2(wake_, O_NONBLOCK | O_CLOEXEC) != 0) throw std::runtime_error("pbd serve: pipe: " + std::string(std::strerror(errno)));
    thread_ = std::thread([this] { watch(); });
  }
  ~WaitingRoom() { stop(); }

  // Takes `fd` over, with what was already read of its next request: it is handed to
  // `ready` or closed.
  void park(int fd, std::string head = {}) {
    if (headComplete(head)) return ready_(fd, std::move(head));  // a pipelined request
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!stopping_) {
        if (waiting_.size() >= capacity_) {
          closeConnection(waiting_.front().fd);
          waiting_.erase(waiting_.begin());
        }
        waiting_.push_back({fd, Clock::now(), std::move(head)});
        fd = -1;
        wake();
      }
    }
    if (fd >= 0) closeConnection(fd);
  }
  // Closes every waiting connection (and, from then on, every parked one); idempotent.
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_ && !thread_.joinable()) return;
      stopping_ = true;
      wake();
    }
    if (thread_.joinable()) thread_.join();
    std::lock_guard<std::mutex> lock(mutex_);
    for (const Waiting& w : waiting_) closeConnection(w.fd);
    waiting_.clear();
    if (wake_[0] >= 0) close(wake_[0]), close(wake_[1]);
    wake_[0] = wake_[1] = -1;
  }

 private:
  struct Waiting {
    int fd;
    Clock::time_point since;
    std::string head;  // read so far
  };
  enum class Gathered { kComplete, kPartial, kGone };
  // Reads what `w`'s socket has (it polled readable) onto its head.
  static Gathered gather(Waiting& w) {
    char buf[4096];
    const std::size_t room = std::min(sizeof buf, kMaxHeadBytes + 1 - w.head.size());
    ssize_t n;
    do n = recv(w.fd, buf, room, MSG_DONTWAIT);
    while (n < 0 && errno == EINTR);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return Gathered::kPartial;
    if (n <= 0) return Gathered::kGone;  // the peer closed, or the connection failed
    w.head.append(buf, static_cast<std::size_t>(n));
    if (headComplete(w.head)) return Gathered::kComplete;
    return w.head.size() > kMaxHeadBytes ? Gathered::kGone : Gathered::kPartial;
  }
  // With mutex_ held (stop() closes the pipe under it).
  void wake() {
    const char c = 0;
    if (wake_[1] >= 0) (void)!::write(wake_[1], &c, 1);
  }
  void watch() {
    std::vector<pollfd> polled;
    while (true) {
      polled.assign(1, pollfd{wake_[0], POLLIN, 0});
      Clock::time_point first_expiry = Clock::time_point::max();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (stopping_) return;
        for (const Waiting& w : waiting_) {
          polled.push_back({w.fd, POLLIN, 0});
          first_expiry = std::min(first_expiry, w.since + idle_timeout_);
        }
      }
      int timeout_ms = 1000;
      if (first_expiry != Clock::time_point::max())
        timeout_ms = static_cast<int>(std::clamp<long long>(
            std::chrono::duration_cast<std::chrono::milliseconds>(first_expiry - Clock::now()).count() + 1, 0, 1000));
      if (poll(polled.data(), polled.size(), timeout_ms) < 0 && errno != EINTR) return;
      if (polled[0].revents & POLLIN) {
        char drain[256];
        while (read(wake_[0], drain, sizeof drain) == static_cast<ssize_t>(sizeof drain)) {
        }
      }
      std::vector<Waiting> complete;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        std::vector<int> readable;
        for (std::size_t i = 1; i < polled.size(); ++i)
          if (polled[i].revents) readable.push_back(polled[i].fd);
        const Clock::time_point now = Clock::now();
        // Each fd was still waiting when polled unless evicted since (then it is not in
        // the list any more, and is not touched).
        std::vector<Waiting> kept;
        for (Waiting& w : waiting_) {
          const bool polled_readable = std::find(readable.begin(), readable.end(), w.fd) != readable.end();
          const Gathered g = polled_readable ? gather(w) : Gathered::kPartial;
          if (g == Gathered::kComplete)
            complete.push_back(std::move(w));
          else if (g == Gathered::kGone || now - w.since >= idle_timeout_)
            closeConnection(w.fd);
          else
            kept.push_back(std::move(w));
        }
        waiting_.swap(kept);
      }
      for (Waiting& w : complete) ready_(w.fd, std::move(w.head));
    }
  }

  const Clock::duration idle_timeout_;
  const std::size_t capacity_;
  const Ready ready_;
  int wake_[2] = {-1, -1};
  std::mutex mutex_;
  std::vector<Waiting> waiting_;  // oldest first
  bool stopping_ = false;
  std::thread thread_;
};

// httplib's accept loop hands each accepted connection to the task queue it makes with
// `new_task_queue`, and shuts that queue down and deletes it when the loop ends. The workers
// must outlive the loop: the waiting room's thread hands connections to them until
// HttpServer::stop() has stopped it, and the loop can also end by itself (an accept error).
// So the queue httplib gets is this handle on the workers, which ConnectionServer owns and
// stops (stopWorkers()), after the loop and the waiting room. Before, the workers were
// httplib's own pool and the waiting room kept a pointer to it that outlived the loop
// (docs/reliability.md, "Sanitizers": ThreadSanitizer's report of the pool's destruction).
class WorkersHandle final : public httplib::TaskQueue {
 public:
  explicit WorkersHandle(httplib::ThreadPool& workers) : workers_(workers) {}
  void enqueue(std::function<void()> fn) override { workers_.enqueue(std::move(fn)); }
  void shutdown() override {}  // ConnectionServer::stopWorkers() does it, after the loop
 private:
  httplib::ThreadPool& workers_;
};

// Set by the logger (called on the worker after each answer is written): the connection
// must not carry another request, because the answer said "Connection: close" or the
// request's body was refused unread (the guard, the token, the size limit answer before
// reading it) and would be parsed as the next request.
thread_local bool t_close_after_answer = false;

// httplib's server, but a worker thread only ever serves a connection with a request to
// read: httplib's own loop waits up to its keep-alive timeout on each connection in the
// worker, so 32 connections opened and left silent would stall every other client.
class ConnectionServer final : public httplib::Server {
 public:
  ConnectionServer(const HttpServerOptions& options)
      : idle_timeout_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.idle_timeout))),
        workers_(static_cast<std::size_t>(options.threads)),
        room_(options.idle_timeout, static_cast<std::size_t>(options.max_idle_connections),
              [this](int fd, std::string head) { serveWhenReady(fd, std::move(head)); }) {
    set_logger([](const httplib::Request& req, const httplib::Response& res) {
      const bool body_announced = !req.get_header_value("Content-Length").empty() &&
                                  req.get_header_value("Content-Length") != "0";
      t_close_after_answer = res.get_header_value("Connection") == "close" || (body_announced && req.body.empty());
    });
    // What the Keep-Alive header of each answer announces.
    set_keep_alive_timeout(static_cast<time_t>(std::ceil(options.idle_timeout)));
    // Answers are written in two sends (head, body): without TCP_NODELAY the body waits
    // for the client to acknowledge the head, up to its delayed-ACK time (40 ms on Linux).
    set_tcp_nodelay(true);
    new_task_queue = [this] { return new WorkersHandle(workers_); };
  }
  ~ConnectionServer() override {
    room_.stop();
    stopWorkers();
  }
  // Once bound: a longer accept queue than httplib's 5, so a burst of connections waits
  // in the kernel rather than in SYN retries (Linux takes a second listen() as an update).
  void deepenBacklog() { ::listen(svr_sock_, 1024); }
  // Before httplib's stop(): no connection is handed to the workers after this.
  void stopWaiting() { room_.stop(); }
  // After httplib's accept loop has ended (and stopWaiting()): lets the workers finish the
  // requests they serve and joins them; idempotent. Not from a worker.
  void stopWorkers() {
    std::call_once(workers_stopped_, [this] { workers_.shutdown(); });
  }

 private:
  // A new connection waits for its request head in the waiting room, never in a worker.
  bool process_and_close_socket(socket_t fd) override {
    room_.park(fd);
    return true;
  }
  void serveWhenReady(int fd, std::string head) {
    workers_.enqueue([this, fd, head = std::move(head)]() mutable { serve(fd, std::move(head)); });
  }
  // One request (its head read by the waiting room; its body, if any, read here before
  // the idle timeout), then back to the waiting room unless the request or the answer
  // ends the connection.
  bool serve(int fd, std::string head) {
    SocketStream stream(fd, std::move(head), Clock::now() + idle_timeout_, 5000, 5000);
    bool connection_closed = false;
    t_close_after_answer = false;
    const bool ok = process_request(stream, false, connection_closed, [&](httplib::Request& req) {
      stream.get_remote_ip_and_port(req.remote_addr, req.remote_port);
      stream.get_local_ip_and_port(req.local_addr, req.local_port);
    });
    if (ok && !connection_closed && !t_close_after_answer && svr_sock_ != INVALID_SOCKET)
      room_.park(fd, stream.unread());
    else
      closeConnection(fd);
    return ok;
  }

  const Clock::duration idle_timeout_;
  // Before room_, whose thread hands connections to them from its start.
  httplib::ThreadPool workers_;
  std::once_flag workers_stopped_;
  WaitingRoom room_;
};

}  // namespace

struct HttpServer::Impl {
  ServeApi& api;
  HttpServerOptions options;
  ConnectionServer server;
  std::thread thread;
  int port = 0;

  std::unique_ptr<RequestGuard> guard;

  Impl(ServeApi& a, HttpServerOptions o) : api(a), options(std::move(o)), server(options) {}

  bool authorized(const httplib::Request& req) const {
    if (options.token.empty()) return true;
    if (tokenMatches(req.get_header_value("Authorization"), "Bearer " + options.token)) return true;
    return req.has_param("token") && tokenMatches(req.get_param_value("token"), options.token);
  }

  static std::optional<std::string> header(const httplib::Request& req, const char* name) {
    if (!req.has_header(name)) return std::nullopt;
    return req.get_header_value(name);
  }

  // The cross-site guard, before any route (and before a body is read): refused requests
  // get 403 naming the reason and reach neither the API nor the files.
  httplib::Server::HandlerResponse screen(const httplib::Request& req, httplib::Response& res) const {
    const GuardDecision d = guard->check(
        {req.method, req.path, header(req, "Host"), header(req, "Origin"), req.get_header_value("Content-Type")});
    if (!d.allowed()) {
      res.status = 403;
      res.set_content(errorJson(d.message), "application/json");
      return httplib::Server::HandlerResponse::Handled;
    }
    // A body announced larger than the limit is refused before it is read: httplib would
    // read (and drop) all of it first, holding a worker thread for as long as the client
    // keeps sending. The connection is closed, since the unread body follows on it.
    if (req.has_header("Transfer-Encoding")) {
      // A chunked body has no length to check before reading it; the API's clients (the
      // page's fetch(), curl, scripts) send Content-Length.
      res.status = 411;
      res.set_header("Connection", "close");
      res.set_content(errorJson("chunked request bodies are not accepted: send Content-Length"), "application/json");
      return httplib::Server::HandlerResponse::Handled;
    }
    const std::string length = req.get_header_value("Content-Length");
    const bool digits = !length.empty() && length.size() <= 18 &&
                        std::all_of(length.begin(), length.end(), [](unsigned char c) { return std::isdigit(c); });
    if (!length.empty() && (!digits || std::stoull(length) > options.max_body_bytes)) {
      res.status = 413;
      res.set_header("Connection", "close");
      res.set_content(errorJson("request body of " + length + " bytes is larger than the limit of " +
                                std::to_string(options.max_body_bytes) + " bytes"),
                      "application/json");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  }

  void routes() {
    RequestGuardOptions go;
    go.bind = options.bind;
    go.allowed_hosts = options.allowed_hosts;
    guard = std::make_unique<RequestGuard>(go);
    server.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) { return screen(req, res); });
    server.set_payload_max_length(options.max_body_bytes);
    server.Get("/api/events", [this](const httplib::Request& req, httplib::Response& res) {
      if (!authorized(req)) {
        res.status = 401;
        res.set_content(errorJson("missing or wrong token"), "application/json");
        return;
      }
      res.set_header("Cache-Control", "no-cache");
      auto seq = std::make_shared<std::uint64_t>(api.lastSeq());
      auto first = std::make_shared<bool>(true);
      res.set_chunked_content_provider("text/event-stream", [this, seq, first](std::size_t, httplib::DataSink& sink) {
        if (api.closed()) return false;
        std::string out;
        if (*first) {
          // The picture as it is now, then every change after it.
          *first = false;
          out = "event: state\ndata: " + api.stateJson() + "\n\n";
        } else {
          const auto events = api.nextEvents(*seq, std::chrono::milliseconds(1000));
          if (api.closed()) return false;
          for (const ServeEvent& e : events) {
            out += "id: " + std::to_string(e.seq) + "\nevent: " + e.type + "\ndata: " + e.data + "\n\n";
            *seq = e.seq;
          }
          if (events.empty()) out = ": keep-alive\n\n";
        }
        return sink.write(out.data(), out.size());
      });
    });
    auto api_handler = [this](const httplib::Request& req, httplib::Response& res) {
      if (!authorized(req)) {
        res.status = 401;
        res.set_content(errorJson("missing or wrong token (Authorization: Bearer <token> or ?token=)"),
                        "application/json");
        return;
      }
      const ApiReply reply =
          api.handle({req.method, req.path, req.body, req.has_param("client") ? req.get_param_value("client") : ""});
      res.status = reply.status;
      res.set_content(reply.body, "application/json");
    };
    server.Get(R"(/api/.*)", api_handler);
    server.Post(R"(/api/.*)", api_handler);
    server.Put(R"(/api/.*)", api_handler);
    server.Delete(R"(/api/.*)", api_handler);
    server.Get(R"(/.*)", [this](const httplib::Request& req, httplib::Response& res) {
      std::string file;
      if (Status s = resolveGuiPath(options.gui_dir, req.path, &file); !s) {
        res.status = s.message().find("no such file") != std::string::npos ? 404 : 403;
        res.set_content(s.message() + "\n", "text/plain; charset=utf-8");
        return;
      }
      std::ifstream in(file, std::ios::binary);
      std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      res.set_header("Cache-Control", "no-cache");
      res.set_content(content, contentType(file));
    });
  }
};

HttpServer::HttpServer(ServeApi& api, HttpServerOptions options)
    : impl_(std::make_unique<Impl>(api, std::move(options))) {}

HttpServer::~HttpServer() { stop(); }

Status HttpServer::start() {
  std::string why;
  if (!impl_->options.IsValid(&why)) return Status::Error(why);
  impl_->routes();
  const auto& o = impl_->options;
  if (o.port == 0) {
    impl_->port = impl_->server.bind_to_any_port(o.bind.c_str());
    if (impl_->port <= 0) return Status::Error("cannot listen on " + o.bind + " (any port)");
  } else {
    if (!impl_->server.bind_to_port(o.bind.c_str(), o.port))
      return Status::Error("cannot listen on " + o.bind + ":" + std::to_string(o.port) +
                           " (in use by another program, or not an address of this machine)");
    impl_->port = o.port;
  }
  impl_->server.deepenBacklog();
  impl_->thread = std::thread([this] { impl_->server.listen_after_bind(); });
  return Status::Ok();
}

int HttpServer::port() const { return impl_->port; }

void HttpServer::stop() {
  if (!impl_) return;
  impl_->api.close();
  impl_->server.stopWaiting();
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->server.stopWorkers();
}

}  // namespace pbd::serve
