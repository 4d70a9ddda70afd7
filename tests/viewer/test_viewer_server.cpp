// The viewer's server on its own: routes, read-only control, WebSocket state, clean stop; and the
// hostile-input regressions: idle and half-written connections, a client that never reads,
// foreign origins, substring-matched control queries, paths outside the web directory, methods,
// client frames (Close, oversized, text), bad --serve addresses.
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

// GCC 12 with -fsanitize=address sees Boost 1.74's response parser (basic_parser.hpp:66) return
// an uninitialised boost::optional: a false positive, silenced where those headers come in
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#pragma GCC diagnostic pop

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "viewer/http_handler.hpp"
#include "viewer/viewer_server.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ULNA_SANITIZED 1  // the sanitizers keep freed memory (quarantine, shadow): RSS says nothing
#endif

namespace ulna::viewer {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using namespace std::string_literals;

tcp::endpoint loopback(unsigned short port) { return {asio::ip::make_address("127.0.0.1"), port}; }

http::response<http::string_body> get(unsigned short port, const std::string& target) {
  boost::asio::io_context io;
  tcp::socket s(io);
  s.connect(loopback(port));
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, "127.0.0.1");
  http::write(s, req);
  beast::flat_buffer b;
  http::response<http::string_body> res;
  http::read(s, b, res);
  return res;
}

/// One request with any method, target and headers; the response (HEAD: no body expected).
http::response<http::string_body> request(unsigned short port, http::verb verb, const std::string& target,
                                          const std::vector<std::pair<http::field, std::string>>& headers = {},
                                          const std::string& body = "") {
  asio::io_context io;
  tcp::socket s(io);
  s.connect(loopback(port));
  http::request<http::string_body> req(verb, target, 11);
  req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  for (const auto& [f, v] : headers) req.set(f, v);
  if (!body.empty()) {
    req.body() = body;
    req.prepare_payload();
  }
  http::write(s, req);
  beast::flat_buffer b;
  http::response_parser<http::string_body> p;
  p.body_limit(64u << 20);
  p.skip(verb == http::verb::head);
  http::read(s, b, p);
  return p.release();
}

/// Raw bytes in, the status of the response out (0: the connection closed without one).
int raw_status(unsigned short port, const std::string& bytes) {
  asio::io_context io;
  tcp::socket s(io);
  s.connect(loopback(port));
  asio::write(s, asio::buffer(bytes));
  beast::flat_buffer b;
  http::response<http::string_body> res;
  beast::error_code ec;
  http::read(s, b, res, ec);
  return ec ? 0 : static_cast<int>(res.result_int());
}

bool wait_until(const std::function<bool()>& pred, Clock::duration timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return pred();
}

/// The peer closed (EOF or reset) this socket: readable and nothing to read.
bool closed_by_peer(int fd) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0) return false;
  char c;
  const auto n = ::recv(fd, &c, 1, MSG_PEEK | MSG_DONTWAIT);
  return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
}

long status_field_kib(const char* key) {  // /proc/self/status, e.g. "VmRSS:" (kB) or "Threads:"
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind(key, 0) == 0) return std::stol(line.substr(std::string(key).size()));
  }
  return -1;
}

ViewerServer::Options test_options() {
  ViewerServer::Options o;
  o.port = 0;  // any free port
  o.web_dir = "/nonexistent";
  return o;
}

/// A WebSocket client; origin empty: no Origin header (not a browser).
struct WsClient {
  asio::io_context io;
  websocket::stream<tcp::socket> ws{io};
  websocket::response_type response;

  beast::error_code connect(unsigned short port, const std::string& origin = "", const std::string& host = "",
                            int receive_buffer = 0, const std::string& target = "/ws") {
    beast::error_code ec;
    ws.next_layer().open(tcp::v4(), ec);
    if (receive_buffer > 0) ws.next_layer().set_option(asio::socket_base::receive_buffer_size(receive_buffer), ec);
    ws.next_layer().connect(loopback(port), ec);
    if (ec) return ec;
    if (!origin.empty()) {
      ws.set_option(
          websocket::stream_base::decorator([origin](websocket::request_type& r) { r.set(http::field::origin, origin); }));
    }
    // async: Boost 1.74's synchronous handshake leaves `response` empty when it is declined
    ws.async_handshake(response, host.empty() ? "127.0.0.1:" + std::to_string(port) : host, target,
                       [&ec](beast::error_code e) { ec = e; });
    io.run();
    io.restart();
    return ec;
  }
};

// --- the original behaviour ------------------------------------------------------------------

TEST(ViewerServer, ServesTheModelRefusesControlStreamsStateAndStops) {
  ViewerServer::Options o;
  o.port = 0;  // any free port
  o.web_dir = "/nonexistent";
  ViewerServer server(o, "{\"bodies\": [], \"geoms\": []}");
  server.start();
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(get(server.port(), "/model.json").body(), "{\"bodies\": [], \"geoms\": []}");
  EXPECT_EQ(get(server.port(), "/control?cmd=estop").result(), http::status::forbidden);
  EXPECT_FALSE(server.estop_requested.load());
  EXPECT_EQ(get(server.port(), "/../etc/passwd").result(), http::status::not_found);
  server.publish_state("{\"t\": 1.5}");
  EXPECT_EQ(get(server.port(), "/state").body(), "{\"t\": 1.5}");
  {
    boost::asio::io_context io;
    beast::websocket::stream<tcp::socket> ws(io);
    ws.next_layer().connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), server.port()));
    ws.handshake("127.0.0.1", "/ws");
    beast::flat_buffer b;
    ws.read(b);
    EXPECT_EQ(beast::buffers_to_string(b.data()), "{\"t\": 1.5}");
  }
  const auto t0 = std::chrono::steady_clock::now();
  server.stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
}

TEST(ViewerServer, ControlNeedsTheToken) {
  ViewerServer::Options o;
  o.port = 0;
  o.allow_control = true;
  o.token = make_token();
  ViewerServer server(o, "{}");
  server.start();
  EXPECT_EQ(get(server.port(), "/control?cmd=estop&token=wrong").result(), http::status::forbidden);
  EXPECT_EQ(get(server.port(), "/control?cmd=pause&token=" + o.token).result(), http::status::ok);
  EXPECT_TRUE(server.pause_requested.load());
  EXPECT_EQ(get(server.port(), "/control?cmd=estop&token=" + o.token).result(), http::status::ok);
  EXPECT_TRUE(server.estop_requested.load());
  server.stop();
}

TEST(ViewerServer, EncodesJpeg) {
  std::vector<std::uint8_t> rgb(64 * 32 * 3, 128);
  const auto jpeg = encode_jpeg(rgb.data(), 64, 32);
  ASSERT_GT(jpeg.size(), 100u);
  EXPECT_EQ(jpeg[0], 0xFF);
  EXPECT_EQ(jpeg[1], 0xD8);
}

TEST(ViewerServer, TokensAre128RandomBits) {
  const std::string a = make_token(), b = make_token();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(a, b);
}

// --- defect 1: timeouts, and no object outlives the io_context --------------------------------

TEST(ViewerServer, HalfWrittenRequestThenStopThenDestroyThenClose) {
  auto server = std::make_unique<ViewerServer>(test_options(), "{}");
  server->start();
  asio::io_context io;
  tcp::socket client(io);
  client.connect(loopback(server->port()));
  asio::write(client, asio::buffer(std::string("GET /sta")));  // half a request line
  ASSERT_TRUE(wait_until([&] { return server->sessions() == 1; }, 2s));
  const auto t0 = Clock::now();
  server->stop();
  const double stop_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("stop() with a half-written request: %.3f s\n", stop_s);
  EXPECT_LT(stop_s, 1.5);
  EXPECT_EQ(server->sessions(), 0);  // drained, not abandoned to ~io_context
  server.reset();                    // the io_context and everything on it goes now, before the client closes
  EXPECT_TRUE(wait_until([&] { return closed_by_peer(client.native_handle()); }, 1s));
  client.close();
}

TEST(ViewerServer, StopIsQuickWithIdleHalfOpenAndNonReadingClients) {
  auto o = test_options();
  o.io_threads = 2;
  auto server = std::make_unique<ViewerServer>(o, "{}");
  server->start();
  asio::io_context io;
  std::vector<tcp::socket> idle;
  for (int i = 0; i < 5; ++i) {
    idle.emplace_back(io);
    idle.back().connect(loopback(server->port()));
  }
  tcp::socket half(io);  // sent part of a request, then shut its sending side
  half.connect(loopback(server->port()));
  asio::write(half, asio::buffer(std::string("GET / HTTP/1.1\r\nHost: 127")));
  half.shutdown(tcp::socket::shutdown_send);
  WsClient reader, deaf;
  ASSERT_FALSE(reader.connect(server->port()));
  ASSERT_FALSE(deaf.connect(server->port(), "", "", 4096));
  ASSERT_TRUE(wait_until([&] { return server->clients() == 2; }, 2s));
  std::vector<std::uint8_t> frame(256 * 1024, 7);
  for (int i = 0; i < 50; ++i) server->publish_frame(frame);  // the deaf one's socket fills up
  const auto t0 = Clock::now();
  server->stop();
  server->stop();  // idempotent
  const double stop_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("stop() with 5 idle, 1 half-open, 2 WebSocket clients (one not reading): %.3f s\n", stop_s);
  EXPECT_LT(stop_s, 1.5);
  EXPECT_EQ(server->clients(), 0);  // drained, not abandoned to ~io_context
  EXPECT_EQ(server->sessions(), 0);
  server.reset();
  for (auto& s : idle) EXPECT_TRUE(wait_until([&] { return closed_by_peer(s.native_handle()); }, 1s));
}

TEST(ViewerServer, StopBeforeStartAndTwice) {
  ViewerServer never_started(test_options(), "{}");
  never_started.stop();
  ViewerServer server(test_options(), "{}");
  server.start();
  EXPECT_THROW(server.start(), std::runtime_error);
  server.stop();
  server.stop();
}

// --- defect 2: asynchronous, bounded ----------------------------------------------------------

TEST(ViewerServer, ThreeHundredIdleConnectionsNeitherHoldThreadsNorStayOpen) {
  ViewerServer server(test_options(), "{}");  // the defaults: 32 sessions, 5 s to send a request
  server.start();
  server.publish_state("{\"t\": 2}");
  asio::io_context io;
  std::vector<tcp::socket> idle;
  idle.reserve(300);
  for (int i = 0; i < 300; ++i) {
    idle.emplace_back(io);
    idle.back().connect(loopback(server.port()));
  }
  const auto opened = Clock::now();
  wait_until([&] { return server.sessions() + server.evicted_connections() + server.rejected_connections() >= 300; }, 5s);
  const long threads = status_field_kib("Threads:");
  std::printf("300 idle connections: %ld threads in the process, %ld sessions, %ld evicted, %ld rejected\n", threads,
              server.sessions(), server.evicted_connections(), server.rejected_connections());
  RecordProperty("threads_with_300_idle", static_cast<int>(threads));
  EXPECT_GT(threads, 0);
  EXPECT_LE(threads, 8) << "the test and the server's I/O thread, not one per connection (once 306)";
  EXPECT_LE(server.sessions(), 32);
  // a fresh request is still answered (it takes the place of the oldest idle connection)
  const auto res = get(server.port(), "/state");
  EXPECT_EQ(res.result(), http::status::ok);
  EXPECT_EQ(res.body(), "{\"t\": 2}");
  // every idle connection is closed by the server
  std::vector<bool> closed(idle.size(), false);
  std::size_t n_closed = 0;
  while (n_closed < idle.size() && Clock::now() - opened < 15s) {
    for (std::size_t i = 0; i < idle.size(); ++i) {
      if (!closed[i] && closed_by_peer(idle[i].native_handle())) closed[i] = true, ++n_closed;
    }
    std::this_thread::sleep_for(20ms);
  }
  const double close_s = std::chrono::duration<double>(Clock::now() - opened).count();
  std::printf("all %zu of 300 idle connections closed by the server %.2f s after they were opened\n", n_closed, close_s);
  RecordProperty("idle_close_ms", static_cast<int>(close_s * 1000));
  EXPECT_EQ(n_closed, idle.size());
  EXPECT_LT(close_s, 10.0);
}

TEST(ViewerServer, EvictsTheOldestIdleConnectionWhenFull) {
  auto o = test_options();
  o.max_pending = 2;
  ViewerServer server(o, "{}");
  server.start();
  asio::io_context io;
  tcp::socket oldest(io), newer(io);
  oldest.connect(loopback(server.port()));
  ASSERT_TRUE(wait_until([&] { return server.sessions() == 1; }, 2s));
  newer.connect(loopback(server.port()));
  ASSERT_TRUE(wait_until([&] { return server.sessions() == 2; }, 2s));
  EXPECT_EQ(get(server.port(), "/state").result(), http::status::ok);
  EXPECT_EQ(server.evicted_connections(), 1);
  EXPECT_TRUE(wait_until([&] { return closed_by_peer(oldest.native_handle()); }, 2s));
  EXPECT_FALSE(closed_by_peer(newer.native_handle()));
}

TEST(ViewerServer, ViewersNeverTakeThePlaceOfARequest) {
  // read-only WebSocket viewers need no token: were they allowed every place, they would lock
  // out the operator's e-stop. They have places of their own (max_viewers), requests theirs.
  auto o = test_options();
  o.max_viewers = 2;
  o.allow_control = true;
  o.token = make_token();
  ViewerServer server(o, "{}");
  server.start();
  std::vector<std::unique_ptr<WsClient>> ws;
  for (int i = 0; i < 2; ++i) {
    ws.push_back(std::make_unique<WsClient>());
    ASSERT_FALSE(ws.back()->connect(server.port()));
  }
  ASSERT_TRUE(wait_until([&] { return server.clients() == 2; }, 2s));
  WsClient third;
  EXPECT_TRUE(third.connect(server.port())) << "a third viewer is declined";
  EXPECT_EQ(third.response.result(), http::status::service_unavailable);
  EXPECT_EQ(get(server.port(), "/control?cmd=estop&token=" + o.token).result(), http::status::ok) << "the e-stop gets through";
  EXPECT_TRUE(server.estop_requested.load());
  EXPECT_GE(server.rejected_connections(), 1);
  ws.back()->ws.close(websocket::close_code::normal);  // a place frees up
  ASSERT_TRUE(wait_until([&] { return server.clients() == 1; }, 2s));
  WsClient again;
  EXPECT_FALSE(again.connect(server.port())) << "and is taken again";
}

TEST(ViewerServer, AWebSocketClientThatNeverReadsIsDroppedWithoutMemoryGrowth) {
  auto o = test_options();
  o.io_threads = 2;
  o.ws_write_timeout = 2s;
  o.ws_idle_timeout = 60s;  // the write deadline drops it, not the idle timeout
  ViewerServer server(o, "{}");
  server.start();
  WsClient deaf;
  ASSERT_FALSE(deaf.connect(server.port(), "", "", 4096));  // small receive buffer, never read
  ASSERT_TRUE(wait_until([&] { return server.clients() == 1; }, 2s));
  const long rss0 = status_field_kib("VmRSS:");
  const std::vector<std::uint8_t> frame(1 << 20, 0x5a);  // 1 MiB: 2 000 of them would be 2 GB queued
  long max_queued = 0;
  int published = 0;
  const auto t0 = Clock::now();
  while (server.clients() > 0 && Clock::now() - t0 < 10s) {
    server.publish_frame(frame);
    server.publish_state("{\"t\": " + std::to_string(published) + "}");
    ++published;
    max_queued = std::max(max_queued, server.queued_messages());
    std::this_thread::sleep_for(1ms);
  }
  const double dropped_after_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const long rss1 = status_field_kib("VmRSS:");
  std::printf(
      "a client that never reads: dropped after %.2f s, %d frames and states published, %ld sent, %ld replaced,"
      " at most %ld queued, RSS %+ld KiB\n",
      dropped_after_s, published, server.messages_sent(), server.dropped_messages(), max_queued, rss1 - rss0);
  EXPECT_EQ(server.clients(), 0);
  EXPECT_EQ(server.write_timeouts(), 1);
  EXPECT_LE(max_queued, 2);  // the latest state and frame, no more
  EXPECT_GT(server.dropped_messages(), 10);
#ifndef ULNA_SANITIZED
  EXPECT_LT(rss1 - rss0, 64 * 1024);  // KiB; a queue would hold ~1 GiB by now
#endif
}

TEST(ViewerServer, ASilentWebSocketClientIsClosedAtTheIdleTimeout) {
  auto o = test_options();
  o.ws_idle_timeout = 1s;
  ViewerServer server(o, "{}");
  server.start();
  WsClient silent;  // handshakes, then neither reads (no pong) nor sends
  ASSERT_FALSE(silent.connect(server.port()));
  ASSERT_TRUE(wait_until([&] { return server.clients() == 1; }, 2s));
  EXPECT_TRUE(wait_until([&] { return server.clients() == 0; }, 5s));
}

TEST(ViewerServer, PublishWithManyClientsSendsEachTheLatest) {
  auto o = test_options();
  o.io_threads = 2;
  ViewerServer server(o, "{}");
  server.start();
  std::vector<std::unique_ptr<WsClient>> ws;
  for (int i = 0; i < 4; ++i) {
    ws.push_back(std::make_unique<WsClient>());
    ASSERT_FALSE(ws.back()->connect(server.port()));
  }
  ASSERT_TRUE(wait_until([&] { return server.clients() == 4; }, 2s));
  std::thread publisher([&] {  // the control loop's thread and the render thread at once
    for (int i = 1; i <= 200; ++i) server.publish_state("{\"t\": " + std::to_string(i) + "}");
  });
  std::thread renderer([&] {
    for (int i = 0; i < 50; ++i) server.publish_frame(std::vector<std::uint8_t>(1000, static_cast<std::uint8_t>(i)));
  });
  publisher.join();
  renderer.join();
  for (auto& c : ws) {  // each ends with the last state, whatever it skipped
    std::string last;
    while (last != "{\"t\": 200}") {
      beast::flat_buffer b;
      c->ws.read(b);
      if (c->ws.got_text()) last = beast::buffers_to_string(b.data());
    }
    EXPECT_EQ(last, "{\"t\": 200}");
  }
}

// --- defect 3: origin, query, paths, methods, client frames ------------------------------------

TEST(ViewerServer, RefusesForeignOriginsOnWebSocketAndControl) {
  auto o = test_options();
  o.allow_control = true;
  o.token = "t0k3n";
  o.allowed_origins = {"http://robot.lan:8080"};
  ViewerServer server(o, "{}");
  server.start();
  const unsigned short port = server.port();
  const std::string self = "http://127.0.0.1:" + std::to_string(port);
  auto ws_status = [&](const std::string& origin, const std::string& host = "") {
    WsClient c;
    const auto ec = c.connect(port, origin, host);
    return ec ? static_cast<int>(c.response.result_int()) : 101;
  };
  EXPECT_EQ(ws_status("http://evil.example"), 403);
  EXPECT_EQ(ws_status("null"), 403);
  EXPECT_EQ(ws_status("http://127.0.0.1:" + std::to_string(port == 65535 ? 1 : port + 1)), 403);  // another port
  EXPECT_EQ(ws_status("https://127.0.0.1:" + std::to_string(port)), 403);                         // another scheme
  // DNS rebinding: evil.example resolves to 127.0.0.1, the page is "same-origin" by name
  EXPECT_EQ(ws_status("http://evil.example:" + std::to_string(port), "evil.example:" + std::to_string(port)), 403);
  EXPECT_EQ(ws_status(self), 101);
  EXPECT_EQ(ws_status(""), 101);  // no Origin: not a browser
  EXPECT_EQ(ws_status("http://localhost:" + std::to_string(port), "localhost:" + std::to_string(port)), 101);
  EXPECT_EQ(ws_status("http://robot.lan:8080", "robot.lan:8080"), 101);  // listed

  const std::string estop = "/control?token=t0k3n&cmd=estop";
  EXPECT_EQ(request(port, http::verb::get, estop, {{http::field::origin, "http://evil.example"}}).result(),
            http::status::forbidden);
  EXPECT_FALSE(server.estop_requested.load());
  EXPECT_EQ(request(port, http::verb::get, "/control?token=t0k3n&cmd=pause", {{http::field::origin, self}}).result(),
            http::status::ok);
  EXPECT_TRUE(server.pause_requested.load());
  EXPECT_EQ(request(port, http::verb::get, estop).result(), http::status::ok);  // no Origin
  EXPECT_TRUE(server.estop_requested.load());
  // the data is not readable through a rebound name either
  EXPECT_EQ(request(port, http::verb::get, "/state", {{http::field::host, "evil.example:" + std::to_string(port)}}).result(),
            http::status::forbidden);
  EXPECT_EQ(request(port, http::verb::get, "/state", {{http::field::host, "localhost:" + std::to_string(port)}}).result(),
            http::status::ok);
}

TEST(ViewerServer, ControlQueryIsParsedExactly) {
  auto o = test_options();
  o.allow_control = true;
  o.token = "abc123";
  ViewerServer server(o, "{}");
  server.start();
  auto status = [&](const std::string& q) { return static_cast<int>(get(server.port(), "/control?" + q).result_int()); };
  EXPECT_EQ(status("xtoken=abc123&cmd=estop"), 400);              // not the token; an unknown key
  EXPECT_EQ(status("token=abc123&xcmd=estop&cmd=resume"), 400);   // xcmd is no cmd
  EXPECT_EQ(status("token=abc123&token=abc123&cmd=estop"), 400);  // repeated
  EXPECT_EQ(status("token=abc123&cmd=estop&cmd=estop"), 400);
  EXPECT_EQ(status("token=abc123%&cmd=estop"), 400);  // a broken escape
  EXPECT_EQ(status("token=abc12&cmd=estop"), 403);    // a prefix
  EXPECT_EQ(status("token=abc1234&cmd=estop"), 403);  // an extension
  EXPECT_EQ(status("token=ABC123&cmd=estop"), 403);
  EXPECT_EQ(status("token=&cmd=estop"), 403);
  EXPECT_EQ(status("cmd=estop"), 403);
  EXPECT_EQ(status("token=abc123&cmd=Estop"), 400);
  EXPECT_FALSE(server.estop_requested.load());
  EXPECT_FALSE(server.pause_requested.load());
  EXPECT_EQ(status("token=%61bc1%323&cmd=pa%75se"), 200);  // percent-encoded: decoded, then exact
  EXPECT_TRUE(server.pause_requested.load());
  EXPECT_EQ(status("cmd=resume&token=abc123"), 200);
  EXPECT_FALSE(server.pause_requested.load());
  EXPECT_EQ(status("token=abc123&cmd=estop"), 200);
  EXPECT_TRUE(server.estop_requested.load());
}

TEST(ViewerServer, ControlIsRefusedWithoutAllowControlEvenWithAToken) {
  auto o = test_options();
  o.token = "abc123";  // allow_control false
  ViewerServer server(o, "{}");
  server.start();
  EXPECT_EQ(get(server.port(), "/control?token=abc123&cmd=estop").result(), http::status::forbidden);
  EXPECT_FALSE(server.estop_requested.load());
}

TEST(ViewerServer, ServesOnlyFilesDirectlyInsideTheWebDirectory) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("ulna-viewer-test-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "web" / "sub");
  auto write = [](const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; };
  write(root / "web" / "index.html", "<html>index</html>");
  write(root / "web" / "app.js", "let app = 1;");
  write(root / "web" / ".hidden", "hidden");
  write(root / "web" / "sub" / "inner.js", "inner");
  write(root / "secret.txt", "SECRET");
  write(root / "websecret", "SECRET");  // the old server served it for "GET secret" (web_dir + target)
  fs::create_symlink(root / "secret.txt", root / "web" / "link.txt");
  auto o = test_options();
  o.web_dir = (root / "web").string();
  ViewerServer server(o, "{}");
  server.start();
  const unsigned short port = server.port();
  EXPECT_EQ(get(port, "/").body(), "<html>index</html>");
  const auto js = get(port, "/app.js");
  EXPECT_EQ(js.result(), http::status::ok);
  EXPECT_EQ(js.body(), "let app = 1;");
  EXPECT_EQ(js[http::field::content_type], "text/javascript; charset=utf-8");
  EXPECT_EQ(get(port, "/app.js?v=2").body(), "let app = 1;");
  for (const char* t : {"secret",
                        "../secret.txt",
                        "x",
                        "/../secret.txt",
                        "/a/../index.html",
                        "/%2e%2e/secret.txt",
                        "/..%2fsecret.txt",
                        "/%2e%2e%2fsecret.txt",
                        "/sub/../../secret.txt",
                        "/sub/inner.js",
                        "/sub%2finner.js",
                        "/.hidden",
                        "/link.txt",
                        "/..",
                        "/.",
                        "//etc/passwd",
                        "/%5c..%5csecret.txt",
                        "/index.html%00",
                        "/%zz",
                        "*",
                        "http://127.0.0.1/index.html"}) {
    const auto res = get(port, t);
    EXPECT_TRUE(res.result() == http::status::bad_request || res.result() == http::status::not_found)
        << t << " -> " << res.result_int();
    EXPECT_EQ(res.body().find("SECRET"), std::string::npos) << t;
  }
  EXPECT_EQ(get(port, "secret").result(), http::status::bad_request);
  EXPECT_EQ(get(port, "../secret.txt").result(), http::status::bad_request);
  EXPECT_EQ(get(port, "/a/../index.html").result(), http::status::not_found);
  EXPECT_EQ(get(port, "/%2e%2e/secret.txt").result(), http::status::not_found);
  const char with_nul[] = "GET /index.html\0x HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  EXPECT_EQ(raw_status(port, std::string(with_nul, sizeof with_nul - 1)), 400);
  server.stop();
  fs::remove_all(root);
}

TEST(ViewerServer, OnlyGetAndHead) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("ulna-viewer-head-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "index.html") << "<html>12345</html>";
  auto o = test_options();
  o.web_dir = dir.string();
  o.allow_control = true;
  o.token = "abc123";
  ViewerServer server(o, "{\"m\": 1}");
  server.start();
  const unsigned short port = server.port();
  server.publish_state("{\"t\": 3}");
  const auto post = request(port, http::verb::post, "/state", {}, "{}");
  EXPECT_EQ(post.result(), http::status::method_not_allowed);
  EXPECT_EQ(post[http::field::allow], "GET, HEAD");
  EXPECT_EQ(request(port, http::verb::put, "/index.html", {}, "x").result(), http::status::method_not_allowed);
  EXPECT_EQ(request(port, http::verb::delete_, "/model.json").result(), http::status::method_not_allowed);
  EXPECT_EQ(request(port, http::verb::options, "/").result(), http::status::method_not_allowed);
  const auto post_control = request(port, http::verb::post, "/control?token=abc123&cmd=estop");
  EXPECT_EQ(post_control.result(), http::status::method_not_allowed);
  EXPECT_EQ(post_control[http::field::allow], "GET");
  EXPECT_EQ(request(port, http::verb::head, "/control?token=abc123&cmd=estop").result(), http::status::method_not_allowed);
  EXPECT_FALSE(server.estop_requested.load());
  const auto head = request(port, http::verb::head, "/");
  EXPECT_EQ(head.result(), http::status::ok);
  EXPECT_EQ(head[http::field::content_length], "18");
  EXPECT_TRUE(head.body().empty());
  const auto head_state = request(port, http::verb::head, "/state");
  EXPECT_EQ(head_state.result(), http::status::ok);
  EXPECT_EQ(head_state[http::field::content_length], "8");
  EXPECT_EQ(request(port, http::verb::get, "/ws").result(), http::status::upgrade_required);
  server.stop();
  fs::remove_all(dir);
}

TEST(ViewerServer, AnswersMalformedAndOversizedRequests) {
  ViewerServer server(test_options(), "{}");
  server.start();
  const unsigned short port = server.port();
  EXPECT_EQ(raw_status(port, "HELLO\r\n\r\n"), 400);
  EXPECT_EQ(raw_status(port, "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: " + std::string(10 * 1024, 'a') + "\r\n\r\n"), 431);
  EXPECT_EQ(raw_status(port, "GET /state HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 4096\r\n\r\n" + std::string(4096, 'b')),
            413);
  EXPECT_EQ(raw_status(port, "GET /state HTTP/1.1\r\n\r\n"), 400);  // HTTP/1.1 without Host
  EXPECT_EQ(raw_status(port, "GET /state HTTP/1.1\r\nHost: 127.0.0.1\r\nHost: evil.example\r\n\r\n"), 400);
  EXPECT_EQ(raw_status(port, "GET /state HTTP/1.0\r\n\r\n"), 200);  // HTTP/1.0 needs none
  // keep-alive: two requests on one connection
  asio::io_context io;
  tcp::socket s(io);
  s.connect(loopback(port));
  beast::flat_buffer b;
  for (int i = 0; i < 2; ++i) {
    http::request<http::empty_body> req(http::verb::get, "/state", 11);
    req.set(http::field::host, "127.0.0.1");
    http::write(s, req);
    http::response<http::string_body> res;
    http::read(s, b, res);
    EXPECT_EQ(res.result(), http::status::ok);
  }
}

TEST(ViewerServer, AnswersAClientClose) {
  ViewerServer server(test_options(), "{}");
  server.start();
  server.publish_state("{\"t\": 1}");
  WsClient c;
  ASSERT_FALSE(c.connect(server.port()));
  beast::flat_buffer b;
  c.ws.read(b);
  ASSERT_TRUE(wait_until([&] { return server.clients() == 1; }, 2s));
  beast::error_code ec;
  c.ws.close(websocket::close_code::normal, ec);  // returns once the server's Close came back
  EXPECT_FALSE(ec) << ec.message();
  EXPECT_TRUE(wait_until([&] { return server.clients() == 0; }, 2s));
}

TEST(ViewerServer, AClientMessageOverTheLimitClosesTheSession) {
  auto o = test_options();
  o.max_client_message = 64 * 1024;
  ViewerServer server(o, "{}");
  server.start();
  WsClient c;
  ASSERT_FALSE(c.connect(server.port()));
  ASSERT_TRUE(wait_until([&] { return server.clients() == 1; }, 2s));
  // the header of a masked 100 KiB text frame and a little of it, written under the client
  // stream (written whole, the server may close while the client still writes: EPIPE)
  const std::uint64_t n = 100 * 1024;
  std::string frame = {'\x81', '\xff'};  // FIN, text; masked, 64-bit length
  for (int i = 7; i >= 0; --i) frame.push_back(static_cast<char>((n >> (8 * i)) & 0xff));
  frame += std::string("\x01\x02\x03\x04", 4) + std::string(1000, 'x');
  asio::write(c.ws.next_layer(), asio::buffer(frame));
  beast::error_code ec;
  for (int i = 0; i < 100 && !ec; ++i) {  // read until the server's Close
    beast::flat_buffer b;
    c.ws.read(b, ec);
  }
  EXPECT_EQ(ec, websocket::error::closed) << ec.message();
  EXPECT_EQ(c.ws.reason().code, websocket::close_code::too_big);
  EXPECT_TRUE(wait_until([&] { return server.clients() == 0; }, 2s));
}

// /ws?token=T opens a control session (the headset's input) only with --allow-control and
// exactly the token; its messages reach the hook marked as control, a read-only viewer's not
TEST(ViewerServer, OnlyTheTokenOpensAControlSession) {
  std::mutex m;
  std::vector<std::pair<bool, std::string>> got;
  auto o = test_options();
  o.allow_control = true;
  o.token = "t0ken-1234";
  o.on_client_message = [&](std::uint64_t, bool control, std::string_view s) {
    std::lock_guard<std::mutex> lock(m);
    got.emplace_back(control, std::string(s));
  };
  ViewerServer server(o, "{}");
  server.start();
  for (const char* target : {"/ws?token=t0ken-123", "/ws?token=t0ken-12345", "/ws?token=", "/ws?token=T0KEN-1234"}) {
    WsClient c;
    EXPECT_TRUE(c.connect(server.port(), "", "", 0, target)) << target << ": not the token";
    EXPECT_EQ(c.response.result(), http::status::forbidden) << target;
  }
  for (const char* target : {"/ws?token=t0ken-1234&x=1", "/ws?x=1", "/ws?token=t0ken-1234&token=t0ken-1234"}) {
    WsClient c;
    EXPECT_TRUE(c.connect(server.port(), "", "", 0, target)) << target;
    EXPECT_EQ(c.response.result(), http::status::bad_request) << target;
  }
  WsClient viewer, operator_;
  ASSERT_FALSE(viewer.connect(server.port()));
  ASSERT_FALSE(operator_.connect(server.port(), "", "", 0, "/ws?token=t0ken-1234"));
  viewer.ws.text(true);
  viewer.ws.write(asio::buffer(std::string("from the viewer")));
  operator_.ws.text(true);
  operator_.ws.write(asio::buffer(std::string("from the operator")));
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(m);
        return got.size() == 2;
      },
      2s));
  std::lock_guard<std::mutex> lock(m);
  for (const auto& [control, text] : got) EXPECT_EQ(control, text == "from the operator") << text;

  // without --allow-control no token opens one
  auto ro = test_options();
  ro.token = "t0ken-1234";
  ViewerServer read_only(ro, "{}");
  read_only.start();
  WsClient c;
  EXPECT_TRUE(c.connect(read_only.port(), "", "", 0, "/ws?token=t0ken-1234"));
  EXPECT_EQ(c.response.result(), http::status::forbidden);
}

TEST(ViewerServer, ClientTextMessagesReachTheHook) {
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::string> got;
  auto o = test_options();
  o.io_threads = 2;
  o.on_client_message = [&](std::uint64_t, bool control, std::string_view s) {
    EXPECT_FALSE(control) << "opened without the token";
    std::lock_guard<std::mutex> lock(m);
    got.emplace_back(s);
    cv.notify_all();
  };
  ViewerServer server(o, "{}");
  server.start();
  WsClient c;
  ASSERT_FALSE(c.connect(server.port()));
  c.ws.binary(true);
  c.ws.write(asio::buffer(std::string("\x01\x02", 2)));  // binary: read, not handed on
  c.ws.text(true);
  c.ws.write(asio::buffer(std::string("{\"operator\": \"hello\"}")));
  std::unique_lock<std::mutex> lock(m);
  ASSERT_TRUE(cv.wait_for(lock, 2s, [&] { return !got.empty(); }));
  EXPECT_EQ(got, std::vector<std::string>{"{\"operator\": \"hello\"}"});
  lock.unlock();
  EXPECT_EQ(server.client_messages(), 2);
}

// A control session (the token's) that closes is reported with the id its messages carried, so
// the headset's control it held is released (docs/xr.md, "One operator at a time"); a
// read-only viewer's close is not.
TEST(ViewerServer, AControlSessionClosingIsReportedWithItsId) {
  std::mutex m;
  std::vector<std::uint64_t> sent_by, closed;
  auto o = test_options();
  o.allow_control = true;
  o.token = make_token();
  o.on_client_message = [&](std::uint64_t id, bool control, std::string_view) {
    std::lock_guard<std::mutex> lock(m);
    if (control) sent_by.push_back(id);
  };
  o.on_control_closed = [&](std::uint64_t id) {
    std::lock_guard<std::mutex> lock(m);
    closed.push_back(id);
  };
  ViewerServer server(o, "{}");
  server.start();
  {
    WsClient viewer;
    ASSERT_FALSE(viewer.connect(server.port()));
    viewer.ws.close(websocket::close_code::normal);
  }
  WsClient headset;
  ASSERT_FALSE(headset.connect(server.port(), "", "", 0, "/ws?token=" + o.token));
  headset.ws.text(true);
  headset.ws.write(asio::buffer(std::string("{\"xr\": 1}")));
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(m);
        return !sent_by.empty();
      },
      5s));
  headset.ws.close(websocket::close_code::normal);
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(m);
        return !closed.empty();
      },
      5s));
  std::lock_guard<std::mutex> lock(m);
  EXPECT_EQ(closed, std::vector<std::uint64_t>{sent_by.front()}) << "the control session's id, once; not the viewer's";
}

// frame pacing: a client that asks for frames ("ulna:frame") gets one per request, always the
// newest published, never more than it asked for; the request is not a client message
TEST(ViewerServer, APullingClientGetsOneFramePerRequestTheNewest) {
  std::atomic<int> hooked{0};
  auto o = test_options();
  o.on_client_message = [&](std::uint64_t, bool, std::string_view) { ++hooked; };
  ViewerServer server(o, "{}");
  server.start();
  WsClient c;
  ASSERT_FALSE(c.connect(server.port()));
  ASSERT_TRUE(wait_until([&] { return server.clients() == 1; }, 2s));
  c.ws.text(true);
  auto next_frame = [&] {  // the next binary message (states in between skipped)
    for (;;) {
      beast::flat_buffer b;
      c.ws.read(b);
      if (!c.ws.got_text()) return beast::buffers_to_string(b.data());
    }
  };
  // the first request makes the session a pulling one (before it, frames are pushed): answered
  // by the next frame published
  c.ws.write(asio::buffer(std::string("ulna:frame")));
  ASSERT_TRUE(wait_until([&] { return server.frame_requests() == 1; }, 2s));
  server.publish_frame(std::vector<std::uint8_t>(100, 99));
  ASSERT_EQ(static_cast<int>(static_cast<unsigned char>(next_frame()[0])), 99);
  for (int round = 0; round < 3; ++round) {
    // several frames published before the request: only the newest is sent
    for (int i = 0; i < 5; ++i) server.publish_frame(std::vector<std::uint8_t>(100, static_cast<std::uint8_t>(10 * round + i)));
    c.ws.write(asio::buffer(std::string("ulna:frame")));
    ASSERT_TRUE(wait_until([&] { return server.frame_requests() == 2 + 2 * round; }, 2s));
    const std::string f = next_frame();
    ASSERT_EQ(f.size(), 100u);
    EXPECT_EQ(static_cast<int>(static_cast<unsigned char>(f[0])), 10 * round + 4) << "the newest";
    // no request: no frame, however many are published (states still come)
    for (int i = 0; i < 3; ++i) server.publish_frame(std::vector<std::uint8_t>(100, 200));
    server.publish_state("{\"t\": 1}");
    beast::flat_buffer b;
    c.ws.read(b);
    EXPECT_TRUE(c.ws.got_text()) << "a state, not an unrequested frame";
    c.ws.write(asio::buffer(std::string("ulna:frame")));
    ASSERT_TRUE(wait_until([&] { return server.frame_requests() == 3 + 2 * round; }, 2s));
    const std::string g = next_frame();
    EXPECT_EQ(static_cast<int>(static_cast<unsigned char>(g[0])), 200) << "the newest on request";
  }
  EXPECT_EQ(hooked.load(), 0) << "a frame request is not input";
}

// --- every kind of client bounded on its own (docs/viewer.md, "The server's limits") --------

// read-only viewers need no token: however many connect, the operator's control session (the
// headset's /ws?token=...) has places of its own, and so has its /control request
TEST(ViewerServer, TokenlessViewersNeverLockOutTheControlSession) {
  std::mutex m;
  std::vector<bool> got;    // the control flag of each client message
  auto o = test_options();  // the default limits
  o.allow_control = true;
  o.token = make_token();
  o.on_client_message = [&](std::uint64_t, bool control, std::string_view) {
    std::lock_guard<std::mutex> lock(m);
    got.push_back(control);
  };
  ViewerServer server(o, "{}");
  server.start();
  std::vector<std::unique_ptr<WsClient>> viewers;
  int accepted = 0, refused = 0;
  for (int i = 0; i < 20; ++i) {
    viewers.push_back(std::make_unique<WsClient>());
    if (!viewers.back()->connect(server.port())) {
      ++accepted;
    } else {
      EXPECT_EQ(viewers.back()->response.result(), http::status::service_unavailable);
      ++refused;
    }
  }
  EXPECT_EQ(accepted, 16) << "read-only viewers: 16 places";
  EXPECT_EQ(refused, 4);
  WsClient headset;
  ASSERT_FALSE(headset.connect(server.port(), "", "", 0, "/ws?token=" + o.token))
      << "the control session refused: " << headset.response.result_int();
  headset.ws.text(true);
  headset.ws.write(asio::buffer(std::string("{\"operator\": 1}")));
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> lock(m);
        return !got.empty();
      },
      5s));
  {
    std::lock_guard<std::mutex> lock(m);
    EXPECT_TRUE(got.front()) << "its input is the operator's";
  }
  EXPECT_EQ(get(server.port(), "/control?cmd=pause&token=" + o.token).result(), http::status::ok);
  EXPECT_TRUE(server.pause_requested.load());
}

// requests that are being answered (clients that do not read a large page) fill the places
// of requests only: a further request is refused (503), the operator's /control and a viewer
// are still served from places of their own
TEST(ViewerServer, BusyRequestsLockOutNeitherControlNorViewers) {
  const auto dir = std::filesystem::temp_directory_path() / ("ulna_viewer_busy_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream big(dir / "big.js", std::ios::binary);
    big << std::string(8u << 20, 'x');  // 8 MiB: more than the loopback's socket buffers take
  }
  auto o = test_options();
  o.web_dir = dir.string();
  o.max_requests = 2;
  o.http_write_timeout = 30s;  // they stay busy for the whole test
  o.allow_control = true;
  o.token = make_token();
  ViewerServer server(o, "{}");
  server.start();
  asio::io_context io;
  std::vector<tcp::socket> slow;
  for (int i = 0; i < 2; ++i) {
    slow.emplace_back(io);
    slow.back().open(tcp::v4());
    slow.back().set_option(asio::socket_base::receive_buffer_size(4096));
    slow.back().connect(loopback(server.port()));
    asio::write(slow.back(), asio::buffer("GET /big.js HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"s));
    char first[16];
    asio::read(slow.back(), asio::buffer(first));  // the response has begun: the request is being answered
  }
  EXPECT_EQ(get(server.port(), "/state").result(), http::status::service_unavailable) << "the requests' places are busy";
  EXPECT_EQ(get(server.port(), "/control?cmd=pause&token=" + o.token).result(), http::status::ok);
  EXPECT_TRUE(server.pause_requested.load());
  WsClient viewer;
  EXPECT_FALSE(viewer.connect(server.port())) << viewer.response.result_int();
  server.stop();
  std::filesystem::remove_all(dir);
}

// the control places all taken by control sessions (the headset reconnecting while its old
// sessions linger): a further session is refused, but a /control command with the token never is
TEST(ViewerServer, AControlCommandIsServedWithEveryControlPlaceTaken) {
  auto o = test_options();
  o.max_control = 2;
  o.allow_control = true;
  o.token = make_token();
  ViewerServer server(o, "{}");
  server.start();
  std::vector<std::unique_ptr<WsClient>> sessions;
  for (int i = 0; i < 2; ++i) {
    sessions.push_back(std::make_unique<WsClient>());
    ASSERT_FALSE(sessions.back()->connect(server.port(), "", "", 0, "/ws?token=" + o.token));
  }
  WsClient third;
  EXPECT_TRUE(third.connect(server.port(), "", "", 0, "/ws?token=" + o.token));
  EXPECT_EQ(third.response.result(), http::status::service_unavailable);
  const auto res = get(server.port(), "/control?cmd=estop&token=" + o.token);
  EXPECT_EQ(res.result(), http::status::ok);
  EXPECT_TRUE(server.estop_requested.load());
  EXPECT_TRUE(res.need_eof()) << "answered from its pending place, then closed";
}

// a connection that never sends a request is closed at the handshake deadline, not at the
// (longer) keep-alive one
TEST(ViewerServer, ASilentConnectionIsDroppedAtTheHandshakeDeadline) {
  auto o = test_options();
  o.http_read_timeout = 60s;  // the wait for a keep-alive connection's next request
  ViewerServer server(o, "{}");
  server.start();
  asio::io_context io;
  tcp::socket silent(io);
  silent.connect(loopback(server.port()));
  EXPECT_TRUE(wait_until([&] { return closed_by_peer(silent.native_handle()); }, 10s)) << "still open after 10 s";
}

/// A masked client frame (RFC 6455 5.2): `first` the FIN bit and opcode, any payload length.
std::string client_frame(unsigned char first, const std::string& payload) {
  const char mask[4] = {0x11, 0x22, 0x33, 0x44};
  std::string f(1, static_cast<char>(first));
  const std::uint64_t n = payload.size();
  if (n < 126) {
    f.push_back(static_cast<char>(0x80 | n));
  } else if (n < 65536) {
    f += {'\xfe', static_cast<char>(n >> 8), static_cast<char>(n & 0xff)};
  } else {
    f.push_back('\xff');
    for (int i = 7; i >= 0; --i) f.push_back(static_cast<char>((n >> (8 * i)) & 0xff));
  }
  f.append(mask, 4);
  for (std::size_t i = 0; i < payload.size(); ++i) f.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
  return f;
}

// RFC 6455 8.1: a text message that is not UTF-8 fails the connection with 1007, whether the
// bad sequence is broken, overlong, a surrogate, beyond U+10FFFF, cut at the message's end, or
// split across fragments or deep in a long message
TEST(ViewerServer, AnInvalidUtf8TextMessageIsClosedWith1007) {
  std::atomic<int> hooked{0};
  auto o = test_options();
  o.on_client_message = [&](std::uint64_t, bool, std::string_view) { ++hooked; };
  ViewerServer server(o, "{}");
  server.start();
  const std::string ascii(300, 'a');
  const std::vector<std::pair<const char*, std::vector<std::string>>> cases = {
      {"broken", {client_frame(0x81, "ok \xc3\x28 no")}},
      {"overlong", {client_frame(0x81, "\xc0\x80")}},
      {"surrogate", {client_frame(0x81, "\xed\xa0\x80")}},
      {"beyond U+10FFFF", {client_frame(0x81, "\xf4\x90\x80\x80")}},
      {"0xff", {client_frame(0x81, "\xff")}},
      {"cut at the end", {client_frame(0x81, "abc\xe2\x82")}},
      {"cut at a fragment's end", {client_frame(0x01, "abc\xe2\x82"), client_frame(0x80, "x")}},
      {"deep in a long message", {client_frame(0x81, ascii + "\xc3\x28" + ascii)}},
  };
  for (const auto& [name, frames] : cases) {
    WsClient c;
    ASSERT_FALSE(c.connect(server.port())) << name;
    for (const auto& f : frames) asio::write(c.ws.next_layer(), asio::buffer(f));  // under the client stream
    beast::error_code ec;
    for (int i = 0; i < 100 && !ec; ++i) {  // read until the server's Close (bounded by its idle timeout)
      beast::flat_buffer b;
      c.ws.read(b, ec);
    }
    EXPECT_EQ(ec, websocket::error::closed) << name << ": " << ec.message();
    EXPECT_EQ(c.ws.reason().code, websocket::close_code::bad_payload) << name << ": 1007";
  }
  EXPECT_EQ(hooked.load(), 0) << "an invalid text was handed on";
  EXPECT_TRUE(wait_until([&] { return server.clients() == 0; }, 5s));
}

TEST(ViewerServer, StampsAJpegWithItsRenderTime) {
  const std::vector<std::uint8_t> rgb(3 * 16 * 8, 128);
  const auto jpeg = encode_jpeg(rgb.data(), 16, 8);
  const auto stamped = stamp_jpeg(jpeg, 1766400000.25, 12.5);
  ASSERT_EQ(stamped.size(), jpeg.size() + 4 + std::string("ulna t=1766400000.250000 ms=12.5").size());
  EXPECT_EQ(stamped[2], 0xFF);
  EXPECT_EQ(stamped[3], 0xFE) << "a comment segment right after the start marker";
  const std::size_t len = (stamped[4] << 8) | stamped[5];
  EXPECT_EQ(std::string(stamped.begin() + 6, stamped.begin() + 4 + static_cast<long>(len)), "ulna t=1766400000.250000 ms=12.5");
  EXPECT_TRUE(std::equal(jpeg.begin() + 2, jpeg.end(), stamped.begin() + 4 + static_cast<long>(len))) << "the image untouched";
  const auto plain = stamp_jpeg(jpeg, 2.0);
  EXPECT_EQ(std::string(plain.begin() + 6, plain.begin() + 6 + 14), "ulna t=2.00000");
  const std::vector<std::uint8_t> not_jpeg{1, 2, 3};
  EXPECT_EQ(stamp_jpeg(not_jpeg, 1.0), not_jpeg) << "not a JPEG: as it was";
}

// --- the pieces, without sockets --------------------------------------------------------------

TEST(ViewerHttp, QueryAndPercentDecoding) {
  EXPECT_EQ(percent_decode("a%20b+c", true), "a b c");
  EXPECT_EQ(percent_decode("a%20b+c", false), "a b+c");
  EXPECT_EQ(percent_decode("%2e%2E", false), "..");
  EXPECT_FALSE(percent_decode("%", false));
  EXPECT_FALSE(percent_decode("%4", false));
  EXPECT_FALSE(percent_decode("%g0", false));
  const auto q = parse_query("token=T&cmd=estop&&flag");
  ASSERT_TRUE(q);
  EXPECT_EQ(q->at("token"), "T");
  EXPECT_EQ(q->at("cmd"), "estop");
  EXPECT_EQ(q->at("flag"), "");
  EXPECT_EQ(parse_query("a=1=2")->at("a"), "1=2");
  EXPECT_FALSE(parse_query("a=1&a=2"));
  EXPECT_FALSE(parse_query("a=1&%61=2"));  // the same key once decoded
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_FALSE(constant_time_equal("abc", "abd"));
  EXPECT_FALSE(constant_time_equal("ab", "abc"));
  EXPECT_FALSE(constant_time_equal("", "abc"));
  EXPECT_FALSE(constant_time_equal("abcabc", "abc"));
  EXPECT_TRUE(constant_time_equal("", ""));
}

TEST(ViewerHttp, HostAndOriginPolicy) {
  HttpPolicy p;
  p.port = 8080;
  p.allowed_origins = {"http://robot.lan:8080/"};
  EXPECT_TRUE(host_allowed(p, "127.0.0.1:8080"));
  EXPECT_TRUE(host_allowed(p, "127.0.0.1"));
  EXPECT_TRUE(host_allowed(p, "[::1]:8080"));
  EXPECT_TRUE(host_allowed(p, "LOCALHOST:9"));
  EXPECT_TRUE(host_allowed(p, "robot.lan:8080"));
  EXPECT_FALSE(host_allowed(p, "evil.example:8080"));
  EXPECT_FALSE(host_allowed(p, "127.1:8080"));  // not a dotted quad: a name to resolve
  EXPECT_FALSE(host_allowed(p, "127.0.0.1:99999"));
  EXPECT_FALSE(host_allowed(p, ""));
  EXPECT_FALSE(host_allowed(p, "127.0.0.1 :8080"));
  EXPECT_TRUE(origin_allowed(p, "http://127.0.0.1:8080", "127.0.0.1:8080"));
  EXPECT_TRUE(origin_allowed(p, "HTTP://LocalHost:8080", "localhost:8080"));
  EXPECT_TRUE(origin_allowed(p, "http://[::1]:8080", "[::1]:8080"));
  EXPECT_TRUE(origin_allowed(p, "http://robot.lan:8080", "whatever"));
  EXPECT_FALSE(origin_allowed(p, "http://127.0.0.1:8081", "127.0.0.1:8081"));  // not our port
  EXPECT_FALSE(origin_allowed(p, "http://127.0.0.1:8080", "127.0.0.2:8080"));
  EXPECT_FALSE(origin_allowed(p, "http://evil.example:8080", "evil.example:8080"));
  EXPECT_FALSE(origin_allowed(p, "http://127.0.0.1:8080/x", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed(p, "http://127.0.0.1:8080.evil.example", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed(p, "null", "127.0.0.1:8080"));
  EXPECT_FALSE(origin_allowed(p, "", "127.0.0.1:8080"));
}

TEST(ViewerHttp, HandlerIsAFunctionOfPolicyAndRequest) {
  HttpPolicy p;
  p.port = 8080;
  p.allow_control = true;
  p.token = "T";
  Request req(http::verb::get, "/control?token=T&cmd=estop", 11);
  req.set(http::field::host, "127.0.0.1:8080");
  const auto out = handle_request(p, req, "{}", [] { return std::string("{}"); });
  EXPECT_EQ(out.response.result(), http::status::ok);
  EXPECT_EQ(out.control, ControlCommand::kEstop);
  EXPECT_FALSE(out.upgrade);
  Request ws(http::verb::get, "/ws", 11);
  ws.set(http::field::host, "127.0.0.1:8080");
  ws.set(http::field::connection, "upgrade");
  ws.set(http::field::upgrade, "websocket");
  ws.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  ws.set(http::field::sec_websocket_version, "13");
  EXPECT_TRUE(handle_request(p, ws, "{}", nullptr).upgrade);
  ws.set(http::field::origin, "http://evil.example");
  const auto refused = handle_request(p, ws, "{}", nullptr);
  EXPECT_FALSE(refused.upgrade);
  EXPECT_EQ(refused.response.result(), http::status::forbidden);
}

// --- defect 4: --serve ADDR:PORT ------------------------------------------------------------

TEST(ViewerServer, ParsesListenAddresses) {
  auto ok = [](const std::string& s, const std::string& addr, unsigned short port) {
    const auto a = parse_listen_address(s);
    EXPECT_EQ(a.address, addr) << s;
    EXPECT_EQ(a.port, port) << s;
  };
  ok("127.0.0.1:8080", "127.0.0.1", 8080);
  ok("127.0.0.1:0", "127.0.0.1", 0);  // any free port
  ok("0.0.0.0:1", "0.0.0.0", 1);
  ok("127.0.0.1:65535", "127.0.0.1", 65535);
  ok("[::1]:9000", "::1", 9000);
  ok("localhost:80", "127.0.0.1", 80);
  ok("127.0.0.1", "127.0.0.1", 8080);  // no port: the default
  for (const char* bad : {"127.0.0.1:70000", "127.0.0.1:65536", "127.0.0.1:4294967297", "127.0.0.1:-1", "127.0.0.1:+80",
                          "127.0.0.1: 80", "127.0.0.1:80x", "127.0.0.1:", ":8080", "", "garbage", "garbage:80", "host.example:80",
                          "::1:80", "[::1", "[::1]80", "[]:80", "127.0.0.256:80"}) {
    EXPECT_THROW(parse_listen_address(bad), std::invalid_argument) << bad;
  }
  try {
    parse_listen_address("127.0.0.1:70000");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1..65535"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ulna::viewer
