#include "viewer/http_handler.hpp"

#include <boost/asio/ip/address.hpp>
#include <boost/beast/http/error.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <system_error>

namespace ulna::viewer {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace fs = std::filesystem;

std::string_view sv(beast::string_view s) { return {s.data(), s.size()}; }

std::string lower(std::string_view s) {
  std::string r(s);
  for (char& c : r) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

/// "host[:port]" or "[v6][:port]" (a Host header, or an origin after its scheme).
struct HostPort {
  std::string host;              ///< lower case; an IPv6 literal keeps its brackets
  std::optional<unsigned> port;  ///< absent: the scheme's default
  bool ip_literal = false;
};

std::optional<HostPort> parse_host(std::string_view s) {
  HostPort r;
  std::string_view rest;
  boost::system::error_code ec;
  if (!s.empty() && s.front() == '[') {
    const auto close = s.find(']');
    if (close == std::string_view::npos) return std::nullopt;
    const std::string inside(s.substr(1, close - 1));
    boost::asio::ip::make_address_v6(inside.c_str(), ec);
    if (ec) return std::nullopt;
    r.host = "[" + lower(inside) + "]";
    r.ip_literal = true;
    rest = s.substr(close + 1);
  } else {
    const auto colon = s.find(':');
    const std::string_view h = s.substr(0, colon);
    if (h.empty()) return std::nullopt;
    for (char c : h) {  // a DNS name or a dotted quad; anything else is not a host
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.' && c != '_') return std::nullopt;
    }
    r.host = lower(h);
    boost::asio::ip::make_address_v4(r.host.c_str(), ec);  // inet_pton: four decimal parts only
    r.ip_literal = !ec;
    rest = colon == std::string_view::npos ? std::string_view() : s.substr(colon);
  }
  if (!rest.empty()) {
    if (rest.front() != ':') return std::nullopt;
    r.port = parse_port(rest.substr(1));
    if (!r.port) return std::nullopt;
  }
  return r;
}

bool has_dot_segment(std::string_view path) {
  std::size_t b = 0;
  while (b <= path.size()) {
    const auto e = std::min(path.find('/', b), path.size());
    const auto seg = path.substr(b, e - b);
    if (seg == "." || seg == "..") return true;
    b = e + 1;
  }
  return false;
}

std::string content_type(const fs::path& file) {
  const std::string ext = lower(file.extension().string());
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

std::optional<std::string> read_whole_file(const fs::path& file) {
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec || size > kMaxFileSize) return std::nullopt;
  std::ifstream f(file, std::ios::binary);
  if (!f) return std::nullopt;
  std::string s;
  s.resize(static_cast<std::size_t>(size));
  f.read(s.data(), static_cast<std::streamsize>(size));
  if (f.gcount() != static_cast<std::streamsize>(size)) return std::nullopt;
  return s;
}

void set_body(Response& res, http::status status, std::string body, std::string_view type) {
  res.result(status);
  res.body() = std::move(body);
  res.set(http::field::content_type, beast::string_view(type.data(), type.size()));
}

void fail(Response& res, http::status status, std::string_view why) {
  set_body(res, status, std::string(why) + "\n", "text/plain; charset=utf-8");
}

void fail_json(Response& res, http::status status, std::string_view why) {
  set_body(res, status, "{\"error\": \"" + std::string(why) + "\"}", "application/json");
}

}  // namespace

std::optional<unsigned> parse_port(std::string_view s) noexcept {
  if (s.empty() || s.size() > 5) return std::nullopt;
  unsigned v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + static_cast<unsigned>(c - '0');
  }
  if (v > 65535) return std::nullopt;
  return v;
}

void configure_parser(RequestParser& parser) {
  parser.header_limit(static_cast<std::uint32_t>(kHeaderLimit));
  parser.body_limit(kBodyLimit);
}

std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space) {
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '%') {
      if (i + 2 >= s.size()) return std::nullopt;  // "%" or "%4" at the end
      const int hi = hex(s[i + 1]), lo = hex(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      out.push_back(static_cast<char>(hi * 16 + lo));
      i += 2;
    } else if (c == '+' && plus_is_space) {
      out.push_back(' ');
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::optional<std::map<std::string, std::string>> parse_query(std::string_view query) {
  std::map<std::string, std::string> out;
  std::size_t b = 0;
  while (b <= query.size()) {
    const auto e = std::min(query.find('&', b), query.size());
    const auto piece = query.substr(b, e - b);
    b = e + 1;
    if (piece.empty()) continue;
    const auto eq = piece.find('=');
    auto key = percent_decode(piece.substr(0, eq), true);
    auto value = percent_decode(eq == std::string_view::npos ? std::string_view() : piece.substr(eq + 1), true);
    if (!key || !value) return std::nullopt;
    if (!out.emplace(std::move(*key), std::move(*value)).second) return std::nullopt;  // repeated key
  }
  return out;
}

bool constant_time_equal(std::string_view a, std::string_view b) noexcept {
  // every byte of b is compared (a read cyclically), so the time depends on b's length only
  unsigned diff = static_cast<unsigned>(a.size() ^ b.size());
  for (std::size_t i = 0; i < b.size(); ++i) {
    const unsigned char x = a.empty() ? 0 : static_cast<unsigned char>(a[i % a.size()]);
    diff |= static_cast<unsigned>(x ^ static_cast<unsigned char>(b[i]));
  }
  return diff == 0;
}

bool host_allowed(const HttpPolicy& policy, std::string_view host) {
  const auto h = parse_host(host);
  if (!h) return false;
  if (h->ip_literal || h->host == "localhost") return true;
  for (const auto& o : policy.allowed_origins) {
    const auto scheme = o.find("://");
    if (scheme == std::string::npos) continue;
    std::string_view rest(o);
    rest.remove_prefix(scheme + 3);
    if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
    const auto a = parse_host(rest);
    if (a && a->host == h->host) return true;
  }
  return false;
}

bool origin_allowed(const HttpPolicy& policy, std::string_view origin, std::string_view host) {
  for (std::string_view o : policy.allowed_origins) {
    if (!o.empty() && o.back() == '/') o.remove_suffix(1);
    if (iequals(o, origin)) return true;
  }
  const std::string_view scheme = policy.tls ? "https://" : "http://";
  const unsigned default_port = policy.tls ? 443 : 80;
  if (origin.size() <= scheme.size() || !iequals(origin.substr(0, scheme.size()), scheme)) return false;
  const auto o = parse_host(origin.substr(scheme.size()));
  const auto h = parse_host(host);
  if (!o || !h) return false;
  if (!h->ip_literal && h->host != "localhost") return false;  // a name DNS could rebind to us
  const unsigned host_port = h->port.value_or(default_port);
  return o->host == h->host && o->port.value_or(default_port) == host_port && host_port == policy.port;
}

std::optional<fs::path> map_target_to_file(const std::string& web_dir, std::string_view path) {
  if (web_dir.empty() || path.empty() || path.front() != '/') return std::nullopt;
  // "/" the viewer, "/xr" the headset's page (docs/xr.md)
  const std::string_view name = path == "/"     ? std::string_view("index.html")
                                : path == "/xr" ? std::string_view("xr.html")
                                                : path.substr(1);
  if (name.empty() || name.front() == '.') return std::nullopt;  // also no dot files (.git, .env)
  if (name.find_first_of(std::string_view("/\\\0", 3)) != std::string_view::npos) return std::nullopt;
  std::error_code ec;
  const fs::path base = fs::canonical(web_dir, ec);
  if (ec) return std::nullopt;
  const fs::path file = fs::canonical(base / fs::path(std::string(name)), ec);  // symlinks resolved
  if (ec || file.parent_path() != base || !fs::is_regular_file(file, ec) || ec) return std::nullopt;
  return file;
}

Response error_response(beast::error_code parse_error) {
  Response res;
  res.version(11);
  res.set(http::field::server, "ulna");
  res.keep_alive(false);
  if (parse_error == http::error::header_limit || parse_error == http::error::buffer_overflow) {
    fail(res, http::status::request_header_fields_too_large, "request header too large");
  } else if (parse_error == http::error::body_limit) {
    fail(res, http::status::payload_too_large, "request body too large");
  } else {
    fail(res, http::status::bad_request, "bad request");
  }
  res.prepare_payload();
  return res;
}

namespace {

/// A request's target, split: the percent-decoded path and the query as sent.
struct Target {
  std::string path;
  std::string_view query;
};

/// The target: origin-form only ("/path?query"), a clean path; none (res says why) otherwise.
std::optional<Target> parse_target(std::string_view target, Response& res) {
  if (target.empty() || target.front() != '/' || target.find_first_of(std::string_view("\\#\0", 3)) != std::string_view::npos) {
    fail(res, http::status::bad_request, "bad request target");
    return std::nullopt;
  }
  const auto q = target.find('?');
  const std::string_view query = q == std::string_view::npos ? std::string_view() : target.substr(q + 1);
  const auto path = percent_decode(target.substr(0, q), /*plus_is_space=*/false);
  if (!path || path->find_first_of(std::string_view("\\\0", 2)) != std::string::npos) {
    fail(res, http::status::bad_request, "bad request target");
    return std::nullopt;
  }
  return Target{*path, query};
}

/// Who asks: a Host that names us by address (DNS rebinding), at most one Host and Origin.
/// False (res says why) when refused; else origin_ok says whether the Origin is absent or allowed.
bool caller_allowed(const HttpPolicy& policy, const Request& req, Response& res, bool& origin_ok) {
  if (req.count(http::field::host) > 1 || req.count(http::field::origin) > 1) {
    fail(res, http::status::bad_request, "repeated Host or Origin");
    return false;
  }
  const auto host_it = req.find(http::field::host);
  if (host_it == req.end() ? req.version() >= 11 : !host_allowed(policy, sv(host_it->value()))) {
    fail(res, host_it == req.end() ? http::status::bad_request : http::status::forbidden,
         host_it == req.end() ? "Host missing" : "Host must be an IP address, localhost or an allowed origin");
    return false;
  }
  const std::string_view host = host_it == req.end() ? std::string_view() : sv(host_it->value());
  const auto origin_it = req.find(http::field::origin);
  origin_ok = origin_it == req.end() || origin_allowed(policy, sv(origin_it->value()), host);
  return true;
}

/// /ws: a WebSocket upgrade, read-only, or a control session with the token.
void websocket_request(const HttpPolicy& policy, const Request& req, std::string_view query, bool head, bool origin_ok,
                       HttpOutcome& out) {
  Response& res = out.response;
  if (head) {
    res.set(http::field::allow, "GET");
    fail(res, http::status::method_not_allowed, "method not allowed");
  } else if (!boost::beast::websocket::is_upgrade(req)) {
    res.set(http::field::upgrade, "websocket");
    res.set(http::field::connection, "upgrade");
    fail(res, http::status::upgrade_required, "/ws is a WebSocket");
  } else if (!origin_ok) {
    fail(res, http::status::forbidden, "cross-origin WebSocket refused");
  } else if (!query.empty()) {
    // /ws?token=T: a control session (the headset's input), only with --allow-control and
    // exactly the token; anything else in the query is refused
    const auto params = parse_query(query);
    const auto token = params ? params->find("token") : std::map<std::string, std::string>::const_iterator{};
    if (!params || params->size() != 1 || token == params->end()) {
      fail(res, http::status::bad_request, "the only query /ws takes is token=... (a control session)");
    } else if (!policy.allow_control || policy.token.empty() || !constant_time_equal(token->second, policy.token)) {
      fail(res, http::status::forbidden, "a control session needs --allow-control and the token printed at start-up");
    } else {
      out.upgrade = true;
      out.ws_control = true;
    }
  } else {
    out.upgrade = true;
  }
}

/// /control?token=...&cmd=estop|pause|resume: a command for the server, with the token only.
void control_request(const HttpPolicy& policy, std::string_view query, bool head, bool origin_ok, HttpOutcome& out) {
  Response& res = out.response;
  if (head) {  // control acts; HEAD must not
    res.set(http::field::allow, "GET");
    fail_json(res, http::status::method_not_allowed, "method not allowed");
    return;
  }
  if (!origin_ok) {
    fail_json(res, http::status::forbidden, "cross-origin control refused");
    return;
  }
  const auto params = parse_query(query);
  if (!params ||
      std::any_of(params->begin(), params->end(), [](const auto& kv) { return kv.first != "token" && kv.first != "cmd"; })) {
    fail_json(res, http::status::bad_request, "the query is token=...&cmd=estop|pause|resume, each once");
    return;
  }
  const auto token = params->find("token");
  if (!policy.allow_control || policy.token.empty() || token == params->end() ||
      !constant_time_equal(token->second, policy.token)) {
    fail_json(res, http::status::forbidden, "control needs --allow-control and the token printed at start-up");
    return;
  }
  const auto cmd = params->find("cmd");
  const std::string c = cmd == params->end() ? std::string() : cmd->second;
  if (c == "estop") {
    out.control = ControlCommand::kEstop;
  } else if (c == "pause") {
    out.control = ControlCommand::kPause;
  } else if (c == "resume") {
    out.control = ControlCommand::kResume;
  } else {
    fail_json(res, http::status::bad_request, "cmd must be estop, pause or resume");
    return;
  }
  set_body(res, http::status::ok, "{\"ok\": \"" + c + "\"}", "application/json");
}

/// /model.json, /state, else a file of the web directory.
void resource_request(const HttpPolicy& policy, const std::string& path, std::string_view model_json,
                      const std::function<std::string()>& latest_state, Response& res) {
  if (path == "/model.json") {
    set_body(res, http::status::ok, std::string(model_json), "application/json");
  } else if (path == "/state") {
    set_body(res, http::status::ok, latest_state ? latest_state() : std::string("{}"), "application/json");
  } else {
    // "/a/../b", "/%2e%2e/x": no such file (map_target_to_file refuses them too)
    const auto file = has_dot_segment(path) ? std::nullopt : map_target_to_file(policy.web_dir, path);
    auto body = file ? read_whole_file(*file) : std::nullopt;
    if (body) {
      set_body(res, http::status::ok, std::move(*body), content_type(*file));
    } else {
      fail(res, http::status::not_found, "not found");
    }
  }
}

/// The answer to req (into out) before its payload is prepared.
void respond(const HttpPolicy& policy, const Request& req, std::string_view model_json,
             const std::function<std::string()>& latest_state, bool head, HttpOutcome& out) {
  Response& res = out.response;
  const auto target = parse_target(sv(req.target()), res);
  if (!target) return;
  bool origin_ok = false;
  if (!caller_allowed(policy, req, res, origin_ok)) return;
  // methods: the viewer is read-only
  if (req.method() != http::verb::get && !head) {
    res.set(http::field::allow, target->path == "/ws" || target->path == "/control" ? "GET" : "GET, HEAD");
    fail(res, http::status::method_not_allowed, "method not allowed");
    return;
  }
  if (target->path == "/ws") {
    websocket_request(policy, req, target->query, head, origin_ok, out);
  } else if (target->path == "/control") {
    control_request(policy, target->query, head, origin_ok, out);
  } else {
    resource_request(policy, target->path, model_json, latest_state, res);
  }
}

}  // namespace

HttpOutcome handle_request(const HttpPolicy& policy, const Request& req, std::string_view model_json,
                           const std::function<std::string()>& latest_state) {
  HttpOutcome out;
  Response& res = out.response;
  res.version(req.version());
  res.keep_alive(req.keep_alive());
  res.set(http::field::server, "ulna");
  res.set(http::field::cache_control, "no-store");
  res.set("X-Content-Type-Options", "nosniff");
  res.result(http::status::ok);
  const bool head = req.method() == http::verb::head;
  respond(policy, req, model_json, latest_state, head, out);
  res.prepare_payload();
  if (head) res.body().clear();  // the Content-Length of the GET, no body
  return out;
}

}  // namespace ulna::viewer
