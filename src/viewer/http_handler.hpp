// The viewer's HTTP request handling as a pure function of (policy, request) -> response: routing,
// query parsing, the Origin/Host policy, static files and /control. No sockets and no server
// state here, so that tests and fuzz/fuzz_viewer_http.cpp can drive it with arbitrary requests.
#pragma once

#include <boost/beast/core/error.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/string_body.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ulna::viewer {

using Request = boost::beast::http::request<boost::beast::http::string_body>;
using Response = boost::beast::http::response<boost::beast::http::string_body>;
using RequestParser = boost::beast::http::request_parser<boost::beast::http::string_body>;

/// A request's start line and headers: 8 KiB (browsers send ~1 KiB). Nothing we serve takes a body;
/// 1 KiB tolerates clients that send a small one with GET.
inline constexpr std::size_t kHeaderLimit = 8 * 1024;
inline constexpr std::size_t kBodyLimit = 1024;
/// The read buffer of an HTTP connection: a request plus some pipelined bytes.
inline constexpr std::size_t kReadBufferLimit = 16 * 1024;
/// A static file larger than this is not served (three.module.js is ~1.3 MiB).
inline constexpr std::uintmax_t kMaxFileSize = 32u << 20;

/// A TCP port: 1 to 5 decimal digits, at most 65535 (0 included); nullopt otherwise.
std::optional<unsigned> parse_port(std::string_view s) noexcept;

/// Applies the limits above to a fresh parser (one parser per request).
void configure_parser(RequestParser& parser);

/// What a request may do, from the server's options (copied once at start).
struct HttpPolicy {
  std::string web_dir;  ///< files directly inside it are served; nothing else
  bool allow_control = false;
  std::string token;                         ///< /control needs it (exactly) when allow_control; empty: never
  std::vector<std::string> allowed_origins;  ///< extra origins, e.g. "http://robot.lan:8080"
  unsigned short port = 0;                   ///< the bound port: a same-origin Host names it
  bool tls = false;                          ///< served over TLS: a same origin is https://
};

enum class ControlCommand { kNone, kEstop, kPause, kResume };

struct HttpOutcome {
  Response response;     ///< to send, unless upgrade
  bool upgrade = false;  ///< an accepted WebSocket upgrade to /ws: hand the connection over
  /// ... opened with the control token (/ws?token=..., --allow-control): its client messages
  /// are the operator's input (the headset's); without it a WebSocket is read-only
  bool ws_control = false;
  ControlCommand control = ControlCommand::kNone;  ///< for the server to apply (token checked)
};

/// Handles one parsed request. `model_json` is /model.json; `latest_state` returns /state.
HttpOutcome handle_request(const HttpPolicy& policy, const Request& req, std::string_view model_json,
                           const std::function<std::string()>& latest_state);

/// The response to a request that could not be parsed (400, 413 body too large, 431 header too
/// large); it closes the connection.
Response error_response(boost::beast::error_code parse_error);

// --- the pieces, exposed for tests ---

/// Percent-decodes s; '+' becomes a space when plus_is_space (query strings). nullopt on a
/// malformed escape ("%", "%4", "%zz").
std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space);

/// Parses "a=1&b=2" (split on '&' then the first '=', both sides percent-decoded; empty pieces
/// skipped). nullopt when an escape is malformed or a key is repeated.
std::optional<std::map<std::string, std::string>> parse_query(std::string_view query);

/// Equal strings, in time that depends on the lengths only (not on where they differ).
bool constant_time_equal(std::string_view a, std::string_view b) noexcept;

/// The Host header names this server by an address, not by a name that DNS could rebind to it:
/// an IP literal, "localhost", or the host of an allowed origin (any port).
bool host_allowed(const HttpPolicy& policy, std::string_view host);

/// A browser's Origin may use /ws and /control: "http://" + Host where Host is an IP literal or
/// localhost with the server's own port, or one of allowed_origins (case-insensitive).
bool origin_allowed(const HttpPolicy& policy, std::string_view origin, std::string_view host);

/// The file a request path ("/app.js", "/" for index.html; already split from the query and
/// percent-decoded) names directly inside web_dir, if it is one: no "..", no NUL, no backslash,
/// no subdirectory, no dot file, a regular file whose real path is inside web_dir.
std::optional<std::filesystem::path> map_target_to_file(const std::string& web_dir, std::string_view path);

}  // namespace ulna::viewer
