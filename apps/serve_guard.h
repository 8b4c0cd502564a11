// apps/serve_guard.h -- cross-site protection of `pbd serve`: which HTTP requests may reach the robot.
//
// Any web page the user has open can send requests to 127.0.0.1: a form or a fetch()
// with Content-Type text/plain needs no CORS preflight (Fetch standard, "CORS-safelisted
// request-header"), and a page on a name the attacker controls can re-point that name at
// 127.0.0.1 (DNS rebinding) and then send and read same-origin requests. The guard refuses
// both before a request reaches the API, in this order (the first failed check names the
// reason):
//   1. Host: the request's Host header must name this server: "localhost", a loopback
//      address (127.0.0.0/8, ::1), the bound address, an address of this machine when
//      bound to every interface (0.0.0.0, ::), or a name given with --allow-host. A
//      rebinding page's requests carry its own name and are refused (every request, files
//      included).
//   2. Origin (/api/*): when present, it must be "http://" or "https://" followed by the
//      Host header itself (a page of this server); any other origin, and the opaque "null"
//      origin of sandboxed frames and files, is refused. Browsers send Origin on every POST
//      and on cross-origin fetch()/EventSource GETs (Fetch standard, "append a request
//      Origin header"), so a stranger's page can neither change nor read the robot's state.
//   3. Content-Type (POST /api/*): must be application/json (parameters such as charset
//      allowed). That type is not CORS-safelisted, so a cross-origin page cannot send it
//      without a preflight, which this server never answers with permission.
// A refused request gets 403 and {"error": "<reason>"}, and changes nothing. The token
// (--token) is checked after these, in constant time (tokenMatches).
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

namespace pbd::serve {

struct RequestGuardOptions {
  // The address the server is bound to (HttpServerOptions::bind).
  std::string bind = "127.0.0.1";
  // More names (or addresses) the Host header may give, e.g. the machine's DNS name when
  // serving the lab's network, without port. Each non-empty, without '/', ':' (except an
  // IPv6 address), whitespace or '@'. Default none.
  std::vector<std::string> allowed_hosts;
  bool IsValid(std::string* error) const;
};

// The parts of an HTTP request the guard reads.
struct GuardRequest {
  std::string method;                 // "GET", "POST", ...
  std::string path;                   // "/api/state"
  std::optional<std::string> host;    // the Host header; nullopt when absent
  std::optional<std::string> origin;  // the Origin header; nullopt when absent
  std::string content_type;           // the Content-Type header ("" when absent)
};

enum class GuardOutcome {
  kAllowed,
  kNoHost,         // no Host header (HTTP/1.1 requires one, RFC 9112 Sec. 3.2)
  kForeignHost,    // Host names another server (DNS rebinding)
  kForeignOrigin,  // a page of another origin sent it
  kNotJson,        // a POST whose body is not declared application/json
};
const char* toString(GuardOutcome outcome);

struct GuardDecision {
  GuardOutcome outcome = GuardOutcome::kAllowed;
  std::string message;  // why it was refused, naming the header and its value; empty when allowed
  bool allowed() const { return outcome == GuardOutcome::kAllowed; }
};

class RequestGuard {
 public:
  // Throws std::invalid_argument for invalid options. Reads this machine's interface
  // addresses once when bound to every interface.
  explicit RequestGuard(RequestGuardOptions options);
  GuardDecision check(const GuardRequest& request) const;
  // The host names and addresses accepted in a Host header (lower case, IPv6 without brackets).
  const std::set<std::string>& hosts() const { return hosts_; }

 private:
  bool knownHost(const std::string& host_header) const;
  std::set<std::string> hosts_;
};

// `given` == `token`, in time that depends on the token's length only, not on how much of
// `given` matches (a byte-by-byte early exit would let a client find the token one byte at
// a time by timing).
bool tokenMatches(const std::string& given, const std::string& token);

}  // namespace pbd::serve
