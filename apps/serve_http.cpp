// The HTTP server of `pbd serve` (serve_http.h), on cpp-httplib.
#include "serve_http.h"

// Eigen (through serve_api.h) before httplib: httplib pulls in <resolv.h>, whose
// `_res` macro breaks Eigen's product kernels, which name a parameter _res.
#include "serve_api.h"
#include "serve_guard.h"

#include <httplib.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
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

}  // namespace

struct HttpServer::Impl {
  ServeApi& api;
  HttpServerOptions options;
  httplib::Server server;
  std::thread thread;
  int port = 0;

  std::unique_ptr<RequestGuard> guard;

  Impl(ServeApi& a, HttpServerOptions o) : api(a), options(std::move(o)) {}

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
    const int threads = options.threads;
    server.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<std::size_t>(threads)); };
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
      const ApiReply reply = api.handle({req.method, req.path, req.body});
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
  impl_->thread = std::thread([this] { impl_->server.listen_after_bind(); });
  return Status::Ok();
}

int HttpServer::port() const { return impl_->port; }

void HttpServer::stop() {
  if (!impl_) return;
  impl_->api.close();
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace pbd::serve
