// Cross-site protection of `pbd serve` (serve_guard.h).
#include "serve_guard.h"

#include "pbd/core/option_check.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <cctype>
#include <stdexcept>

namespace pbd::serve {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

bool isIpv4(const std::string& s, in_addr* out = nullptr) {
  in_addr a{};
  const bool ok = inet_pton(AF_INET, s.c_str(), &a) == 1;
  if (ok && out) *out = a;
  return ok;
}
bool isIpv6(const std::string& s) {
  in6_addr a{};
  return inet_pton(AF_INET6, s.c_str(), &a) == 1;
}

// Every interface address of this machine (what a client of a 0.0.0.0 or :: bind may name).
std::vector<std::string> interfaceAddresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (ifaddrs* i = list; i; i = i->ifa_next) {
    if (!i->ifa_addr) continue;
    char text[INET6_ADDRSTRLEN] = {};
    const int family = i->ifa_addr->sa_family;
    const void* addr = nullptr;
    if (family == AF_INET) addr = &reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr;
    if (family == AF_INET6) addr = &reinterpret_cast<const sockaddr_in6*>(i->ifa_addr)->sin6_addr;
    if (addr && inet_ntop(family, addr, text, sizeof(text))) out.push_back(lower(text));
  }
  freeifaddrs(list);
  return out;
}

// The host part of a Host header ("name", "name:port", "[v6]", "[v6]:port"), lower case,
// brackets removed; nullopt when it is not of that form.
std::optional<std::string> hostName(const std::string& header) {
  const std::string h = lower(trim(header));
  if (h.empty()) return std::nullopt;
  auto validPort = [](const std::string& p) {
    return !p.empty() && p.size() <= 5 && std::all_of(p.begin(), p.end(), [](unsigned char c) { return std::isdigit(c); });
  };
  if (h[0] == '[') {
    const auto close = h.find(']');
    if (close == std::string::npos) return std::nullopt;
    const std::string rest = h.substr(close + 1);
    if (!rest.empty() && (rest[0] != ':' || !validPort(rest.substr(1)))) return std::nullopt;
    return h.substr(1, close - 1);
  }
  const auto colon = h.find(':');
  if (colon == std::string::npos) return h;
  if (h.find(':', colon + 1) != std::string::npos || !validPort(h.substr(colon + 1))) return std::nullopt;
  return h.substr(0, colon);
}

bool isWildcard(const std::string& bind) { return bind == "0.0.0.0" || bind == "::" || bind == "[::]"; }

bool isLoopbackLiteral(const std::string& host) {
  in_addr a{};
  if (isIpv4(host, &a)) return (ntohl(a.s_addr) >> 24) == 127;
  return host == "::1";
}

}  // namespace

const char* toString(GuardOutcome outcome) {
  switch (outcome) {
    case GuardOutcome::kAllowed: return "allowed";
    case GuardOutcome::kNoHost: return "no_host";
    case GuardOutcome::kForeignHost: return "foreign_host";
    case GuardOutcome::kForeignOrigin: return "foreign_origin";
    case GuardOutcome::kNotJson: return "not_json";
  }
  return "unknown";
}

bool RequestGuardOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) { return optionInvalid(error, m); };
  if (bind.empty()) return fail("bind address is empty");
  for (const std::string& h : allowed_hosts) {
    if (h.empty()) return fail("an allowed host is empty");
    const bool bad_char = std::any_of(h.begin(), h.end(), [](unsigned char c) {
      return std::isspace(c) || c == '/' || c == '@' || c == '[' || c == ']' || c < 0x20;
    });
    if (bad_char || (h.find(':') != std::string::npos && !isIpv6(h)))
      return fail("allowed host '" + h + "' is not a host name or address (give it without scheme, port or path)");
  }
  return true;
}

RequestGuard::RequestGuard(RequestGuardOptions options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("RequestGuardOptions: " + why);
  hosts_ = {"localhost", "127.0.0.1", "::1"};
  std::string bind = lower(options.bind);
  if (bind.size() > 2 && bind.front() == '[' && bind.back() == ']') bind = bind.substr(1, bind.size() - 2);
  if (isWildcard(options.bind)) {
    for (const std::string& a : interfaceAddresses()) hosts_.insert(a);
  } else {
    hosts_.insert(bind);
  }
  for (const std::string& h : options.allowed_hosts) hosts_.insert(lower(h));
}

bool RequestGuard::knownHost(const std::string& host_header) const {
  const auto name = hostName(host_header);
  return name && (hosts_.count(*name) || isLoopbackLiteral(*name));
}

GuardDecision RequestGuard::check(const GuardRequest& r) const {
  auto refuse = [](GuardOutcome o, std::string m) { return GuardDecision{o, std::move(m)}; };
  if (!r.host || trim(*r.host).empty())
    return refuse(GuardOutcome::kNoHost, "refused: the request has no Host header");
  if (!knownHost(*r.host))
    return refuse(GuardOutcome::kForeignHost,
                  "refused: Host '" + *r.host +
                      "' is not this server's name or address (DNS rebinding?); serve it with --allow-host");
  const bool api = r.path.rfind("/api/", 0) == 0;
  if (!api) return {};
  if (r.origin) {
    const std::string origin = lower(trim(*r.origin));
    const std::string host = lower(trim(*r.host));
    if (origin != "http://" + host && origin != "https://" + host)
      return refuse(GuardOutcome::kForeignOrigin, "refused: a page of another origin ('" + *r.origin +
                                                      "') may not use this robot's API (cross-site request)");
  }
  if (r.method != "GET" && r.method != "HEAD") {
    const std::string type = lower(trim(r.content_type.substr(0, r.content_type.find(';'))));
    if (type != "application/json")
      return refuse(GuardOutcome::kNotJson, "refused: " + r.method + " " + r.path + " needs Content-Type application/json" +
                                                (type.empty() ? " (none given)" : " (got '" + r.content_type + "')"));
  }
  return {};
}

bool tokenMatches(const std::string& given, const std::string& token) {
  // Every byte of the token is compared, whatever `given` holds; the result is only read at the end.
  // volatile: the compiler may not turn the loop into an early exit.
  volatile unsigned char diff = given.size() == token.size() ? 0 : 1;
  for (std::size_t i = 0; i < token.size(); ++i) {
    const unsigned char g = i < given.size() ? static_cast<unsigned char>(given[i]) : 0;
    diff = static_cast<unsigned char>(diff | (g ^ static_cast<unsigned char>(token[i])));
  }
  return diff == 0;
}

}  // namespace pbd::serve
