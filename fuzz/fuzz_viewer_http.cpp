// libFuzzer: arbitrary bytes through the server's request parser (its header and body limits)
// into the viewer's HTTP handler, several pipelined requests per input, no socket. Aborts when
// an invariant breaks: a file from outside the web directory served, control applied without
// the token, an upgrade granted to anything but GET /ws, a method other than GET/HEAD answered 200.
//
// Built and run by scripts/fuzz.sh (fuzz/README.md).
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/http.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

#include "viewer/http_handler.hpp"

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
using namespace ulna::viewer;

constexpr const char* kToken = "0123456789abcdef0123456789abcdef";

/// A web directory with two files and, next to it, files that must never be served.
std::string make_web_dir() {
  static char root[] = "/tmp/ulna-fuzz-http-XXXXXX";
  if (!::mkdtemp(root)) std::abort();
  std::atexit([] {
    std::error_code ec;
    std::filesystem::remove_all(root, ec);
  });
  const std::string web = std::string(root) + "/web";
  std::filesystem::create_directories(web);
  std::ofstream(web + "/index.html") << "<html>INDEX</html>";
  std::ofstream(web + "/app.js") << "let APP = 1;";
  std::ofstream(std::string(root) + "/secret.txt") << "SECRET";
  std::ofstream(std::string(root) + "/websecret.txt") << "SECRET";
  std::filesystem::create_symlink(std::string(root) + "/secret.txt", web + "/link.txt");
  return web;
}

const HttpPolicy& policy() {
  static const HttpPolicy p = [] {
    HttpPolicy q;
    q.web_dir = make_web_dir();
    q.allow_control = true;
    q.token = kToken;
    q.allowed_origins = {"http://robot.lan:8080"};
    q.port = 8080;
    return q;
  }();
  return p;
}

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "invariant broken: %s\n", what);
    std::abort();
  }
}

void check_outcome(const Request& req, const HttpOutcome& out) {
  const Response& res = out.response;
  const std::string target(req.target());
  check(res.body().find("SECRET") == std::string::npos, "a file outside the web directory was served");
  if (out.upgrade) {
    check(req.method() == http::verb::get && percent_decode(target.substr(0, target.find('?')), false) == "/ws",
          "upgrade granted off GET /ws");
  }
  if (out.control != ControlCommand::kNone) {
    check(req.method() == http::verb::get, "control by a method other than GET");
    check(res.result() == http::status::ok, "control applied with an error response");
    check(target.find("token=") != std::string::npos || target.find('%') != std::string::npos, "control without a token");
  }
  if (req.method() != http::verb::get && req.method() != http::verb::head) {
    check(res.result() != http::status::ok, "a method other than GET or HEAD answered 200");
  }
  if (req.method() == http::verb::head) check(res.body().empty(), "HEAD with a body");
  std::ostringstream wire;  // the response serializes
  wire << res;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const HttpPolicy& p = policy();
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  for (int n = 0; n < 8 && !rest.empty(); ++n) {  // pipelined requests, as on one keep-alive connection
    RequestParser parser;
    configure_parser(parser);
    parser.eager(true);
    beast::error_code ec;
    // as http::read does, without a socket: put what there is; need_more then means it needs
    // more than the input has, so the input ends there (put_eof: a partial message is an error).
    // Never put the same bytes twice without new ones: http::read never does, and Beast 1.74
    // asserts on it (parse_chunk_header: n >= 5, after a final chunk's "0\r\n").
    while (!ec && !parser.is_done()) {
      const std::size_t used = parser.put(boost::asio::buffer(rest.data(), rest.size()), ec);
      rest.remove_prefix(used);
      if (ec == http::error::need_more || (!ec && used == 0)) {
        ec = {};
        parser.put_eof(ec);
        break;
      }
    }
    if (ec || !parser.is_done()) {
      std::ostringstream wire;
      wire << error_response(ec ? ec : http::error::partial_message);
      return 0;
    }
    const Request& req = parser.get();
    check_outcome(req, handle_request(p, req, "{\"bodies\": []}", [] { return std::string("{\"t\": 1}"); }));
  }
  return 0;
}
