// apps/serve_http.h -- the HTTP server of `pbd serve`: the API, the event stream and the GUI files.
//
// Routes: /api/events (server-sent events: "state" first, then every ServeApi event
// in order), /api/* (ServeApi::handle), everything else a file of the GUI folder
// ("/" is index.html). Connections wait for their next request in one watcher thread
// (idle_timeout, max_idle_connections), so idle ones never hold the worker threads that
// serve requests. Every request passes the cross-site guard first (serve_guard.h:
// Host, Origin, Content-Type; 403 naming the reason), then the token. The HTTP library
// (cpp-httplib) stays inside serve_http.cpp.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pbd/core/status.h"

namespace pbd::serve {

class ServeApi;

struct HttpServerOptions {
  // Address to listen on. Default 127.0.0.1 (loopback: only this machine).
  std::string bind = "127.0.0.1";
  // TCP port; 0 picks a free one (see HttpServer::port()). Default 8080.
  int port = 8080;
  // When non-empty, every /api request must carry it, as "Authorization: Bearer <token>"
  // or "?token=<token>" (EventSource cannot set headers). Required for a non-loopback
  // bind. Default empty.
  std::string token;
  // The folder whose files are served (the GUI). Required.
  std::string gui_dir;
  // Worker threads (each open event stream holds one). Default 32.
  int threads = 32;
  // More names the Host header may give besides loopback and the bound address
  // (RequestGuardOptions::allowed_hosts). Default none.
  std::vector<std::string> allowed_hosts;
  // Largest request body accepted, bytes; a larger one is refused with 413 and not
  // kept in memory. The API's bodies are a few hundred bytes. Default 1 MiB.
  std::size_t max_body_bytes = 1 << 20;
  // A connection that has sent no request yet, or sits idle between keep-alive requests,
  // waits in one watcher thread, not in a worker (a worker serves only connections with
  // a request to read), and is closed after this many seconds. Default 10.
  double idle_timeout = 10.0;
  // Idle connections kept at most; when one more goes idle, the one idle longest is
  // closed. Bounds the descriptors thousands of silent connections take. Default 1024.
  int max_idle_connections = 1024;
  bool IsValid(std::string* error) const;
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool isLoopbackAddress(const std::string& address);

// Maps a URL path to a file inside `root` (which must exist). Refused, with the
// reason, when the path is not absolute, contains a ".." or "." segment, a backslash
// or a NUL, or resolves (through symbolic links) outside `root`; a missing file is
// refused too ("no such file"). "/" and paths ending in "/" mean index.html.
Status resolveGuiPath(const std::string& root, const std::string& url_path, std::string* file);

class HttpServer {
 public:
  HttpServer(ServeApi& api, HttpServerOptions options);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving on a background thread. An error when the options are
  // invalid or the address cannot be bound (port in use, ...), saying which.
  Status start();
  // The bound port (after start()).
  int port() const;
  // Stops serving and ends every event stream; idempotent.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::serve
