// The viewer over TLS (--tls): the self-signed certificate ulna makes, HTTPS and WSS against a
// client that verifies it (OpenSSL's own verification, the address checked against the
// certificate's names), plain HTTP to the TLS port getting nothing, and the policy that an
// address off the loopback needs TLS.
#include <gtest/gtest.h>

#include <openssl/pem.h>
#include <openssl/x509v3.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "viewer/http_handler.hpp"
#include "viewer/viewer_server.hpp"

namespace ulna::viewer {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
namespace ssl = asio::ssl;
using tcp = asio::ip::tcp;
namespace fs = std::filesystem;

std::string temp_dir(const char* name) {
  const fs::path d = fs::temp_directory_path() / (std::string("ulna_tls_") + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d.string();
}

X509* read_cert(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (!f) return nullptr;
  X509* x = PEM_read_X509(f, nullptr, nullptr, nullptr);
  std::fclose(f);
  return x;
}

TEST(ViewerTls, TheSelfSignedCertificateNamesTheAddressAndIsReused) {
  const std::string dir = temp_dir("cert");
  const CertificateFiles a = ensure_certificate(dir, "192.168.7.21");
  EXPECT_TRUE(a.created);
  X509* x = read_cert(a.cert);
  ASSERT_NE(x, nullptr);
  EXPECT_EQ(X509_check_ip_asc(x, "192.168.7.21", 0), 1) << "the address it serves on";
  EXPECT_EQ(X509_check_ip_asc(x, "127.0.0.1", 0), 1);
  EXPECT_EQ(X509_check_host(x, "localhost", 0, 0, nullptr), 1);
  EXPECT_NE(X509_check_ip_asc(x, "192.168.7.22", 0), 1) << "no other address";
  EXPECT_LT(X509_cmp_current_time(X509_get0_notBefore(x)), 0);
  EXPECT_GT(X509_cmp_time(X509_get0_notAfter(x), nullptr), 0);
  X509_free(x);
  struct stat st {};
  ASSERT_EQ(::stat(a.key.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "the private key readable by its owner only";
  EXPECT_EQ(a.sha256.size(), 32u * 3 - 1) << a.sha256;
  const CertificateFiles b = ensure_certificate(dir, "192.168.7.21");
  EXPECT_FALSE(b.created) << "made once, then reused";
  EXPECT_EQ(b.sha256, a.sha256);
  EXPECT_NE(ensure_certificate(dir, "10.0.0.2").sha256, a.sha256) << "one pair per address";
  EXPECT_THROW(ensure_certificate(dir, "10.0.0.2", a.cert, ""), std::runtime_error) << "a certificate without its key";
  fs::remove_all(dir);
}

TEST(ViewerTls, OffTheLoopbackOnlyWithTls) {
  for (const char* a : {"0.0.0.0", "192.168.1.5", "10.1.2.3", "::", "fe80::1"}) {
    EXPECT_THROW(require_secure_address(a, false), std::invalid_argument) << a;
    EXPECT_NO_THROW(require_secure_address(a, true)) << a;
  }
  for (const char* a : {"127.0.0.1", "127.3.2.1", "::1"}) EXPECT_NO_THROW(require_secure_address(a, false)) << a;
  try {
    require_secure_address("0.0.0.0", false);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--tls"), std::string::npos) << e.what();
  }
}

TEST(ViewerTls, OverTlsAPageIsTheSameOriginOnlyAsHttps) {
  HttpPolicy p;
  p.tls = true;
  p.port = 8443;
  Request req(http::verb::get, "/ws", 11);
  req.set(http::field::host, "127.0.0.1:8443");
  req.set(http::field::upgrade, "websocket");
  req.set(http::field::connection, "upgrade");
  req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  req.set(http::field::sec_websocket_version, "13");
  req.set(http::field::origin, "https://127.0.0.1:8443");
  EXPECT_TRUE(handle_request(p, req, "{}", [] { return std::string(); }).upgrade);
  req.set(http::field::origin, "http://127.0.0.1:8443");
  EXPECT_FALSE(handle_request(p, req, "{}", [] { return std::string(); }).upgrade) << "a plain page is another origin";
}

TEST(ViewerTls, HttpsAndAControlSessionOverWssAgainstAVerifyingClient) {
  const std::string dir = temp_dir("server");
  const CertificateFiles c = ensure_certificate(dir, "127.0.0.1");
  std::mutex m;
  std::vector<std::pair<bool, std::string>> got;
  ViewerServer::Options o;
  o.port = 0;
  o.web_dir = "/nonexistent";
  o.tls = true;
  o.tls_cert = c.cert;
  o.tls_key = c.key;
  o.allow_control = true;
  o.token = "tls-token-99";
  o.on_client_message = [&](std::uint64_t, bool control, std::string_view s) {
    std::lock_guard<std::mutex> lock(m);
    got.emplace_back(control, std::string(s));
  };
  ViewerServer server(o, "{\"bodies\": []}");
  server.start();
  EXPECT_EQ(server.url().rfind("https://127.0.0.1:", 0), 0u) << server.url();

  asio::io_context io;
  ssl::context ctx(ssl::context::tls_client);
  ctx.load_verify_file(c.cert);  // trust exactly this certificate
  ctx.set_verify_mode(ssl::verify_peer);
  const tcp::endpoint ep(asio::ip::make_address("127.0.0.1"), server.port());
  {  // HTTPS: the model, verified
    beast::ssl_stream<beast::tcp_stream> s(io, ctx);
    s.set_verify_callback(ssl::host_name_verification("127.0.0.1"));
    beast::get_lowest_layer(s).connect(ep);
    s.handshake(ssl::stream_base::client);
    http::request<http::empty_body> req(http::verb::get, "/model.json", 11);
    req.set(http::field::host, "127.0.0.1:" + std::to_string(server.port()));
    http::write(s, req);
    beast::flat_buffer b;
    http::response<http::string_body> res;
    http::read(s, b, res);
    EXPECT_EQ(res.result(), http::status::ok);
    EXPECT_EQ(res.body(), "{\"bodies\": []}");
  }
  {  // a client that checks the name against another address refuses the certificate
    beast::ssl_stream<beast::tcp_stream> s(io, ctx);
    s.set_verify_callback(ssl::host_name_verification("127.0.0.2"));
    beast::get_lowest_layer(s).connect(ep);
    beast::error_code ec;
    s.handshake(ssl::stream_base::client, ec);
    EXPECT_TRUE(ec) << "the certificate does not name 127.0.0.2";
  }
  {  // WSS with the token: a control session
    websocket::stream<beast::ssl_stream<beast::tcp_stream>> ws(io, ctx);
    ws.next_layer().set_verify_callback(ssl::host_name_verification("127.0.0.1"));
    beast::get_lowest_layer(ws).connect(ep);
    ws.next_layer().handshake(ssl::stream_base::client);
    ws.handshake("127.0.0.1:" + std::to_string(server.port()), "/ws?token=tls-token-99");
    ws.text(true);
    ws.write(asio::buffer(std::string("over wss")));
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(m);
        if (!got.empty()) break;
      }
      ASSERT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::lock_guard<std::mutex> lock(m);
    EXPECT_TRUE(got[0].first) << "opened with the token";
    EXPECT_EQ(got[0].second, "over wss");
  }
  {  // plain HTTP to the TLS port: 400 in clear, saying to use https, and closed; nothing done
    beast::tcp_stream s(io);
    s.connect(ep);
    http::request<http::empty_body> req(http::verb::get, "/control?cmd=estop&token=tls-token-99", 11);
    req.set(http::field::host, "127.0.0.1:" + std::to_string(server.port()));
    http::write(s, req);
    beast::flat_buffer b;
    http::response<http::string_body> res;
    beast::error_code ec;
    s.expires_after(std::chrono::seconds(5));  // a liveness bound: answered at all
    http::read(s, b, res, ec);
    ASSERT_FALSE(ec) << "no answer: " << ec.message();
    EXPECT_EQ(res.result(), http::status::bad_request);
    EXPECT_NE(res.body().find("https://"), std::string::npos) << res.body();
    EXPECT_TRUE(res.need_eof()) << "Connection: close";
    http::read(s, b, res, ec);
    EXPECT_EQ(ec, http::error::end_of_stream) << "then closed: " << ec.message();
  }
  EXPECT_FALSE(server.estop_requested) << "no command over plain HTTP";
  const auto t0 = std::chrono::steady_clock::now();
  while (server.tls_failures() < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GE(server.tls_failures(), 2) << "the refused name and the plain request";
  server.stop();
  fs::remove_all(dir);
}

/// A client that verifies the server's certificate (trusting exactly `cert`); a bounded wait on
/// every step (a liveness bound, not a latency one).
struct TlsClient {
  asio::io_context io;
  ssl::context ctx{ssl::context::tls_client};
  explicit TlsClient(const std::string& cert) {
    ctx.load_verify_file(cert);
    ctx.set_verify_mode(ssl::verify_peer);
  }
  /// The status of GET `target` over a fresh TLS connection, 0 if there was none.
  int get(unsigned short port, const std::string& target) {
    beast::ssl_stream<beast::tcp_stream> s(io, ctx);
    s.set_verify_callback(ssl::host_name_verification("127.0.0.1"));
    beast::error_code ec;
    beast::get_lowest_layer(s).expires_after(std::chrono::seconds(5));
    beast::get_lowest_layer(s).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port), ec);
    if (!ec) s.handshake(ssl::stream_base::client, ec);
    http::request<http::empty_body> req(http::verb::get, target, 11);
    req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
    if (!ec) http::write(s, req, ec);
    beast::flat_buffer b;
    http::response<http::string_body> res;
    if (!ec) http::read(s, b, res, ec);
    return ec ? 0 : static_cast<int>(res.result_int());
  }
};

/// A server over TLS with `c` and control allowed with `token`.
ViewerServer::Options tls_options(const CertificateFiles& c, const std::string& token) {
  ViewerServer::Options o;
  o.port = 0;
  o.web_dir = "/nonexistent";
  o.tls = true;
  o.tls_cert = c.cert;
  o.tls_key = c.key;
  o.allow_control = true;
  o.token = token;
  return o;
}

bool closed_by_peer(int fd) {  // readable with nothing to read: EOF or reset
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0) return false;
  char ch;
  const auto n = ::recv(fd, &ch, 1, MSG_PEEK | MSG_DONTWAIT);
  return n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
}

// TCP connections that never send a ClientHello: however many are held open (and reopened when
// the server drops them), the operator's /control requests and the headset's reconnect are served
TEST(ViewerTls, FortySilentConnectionsLockOutNeitherControlNorTheHeadset) {
  const std::string dir = temp_dir("silent");
  const CertificateFiles c = ensure_certificate(dir, "127.0.0.1");
  std::atomic<int> control_messages{0};
  auto o = tls_options(c, "silent-token-7");
  o.on_client_message = [&](std::uint64_t, bool control, std::string_view) { control_messages += control ? 1 : 0; };
  ViewerServer server(o, "{}");
  server.start();
  const tcp::endpoint ep(asio::ip::make_address("127.0.0.1"), server.port());
  asio::io_context io;
  std::vector<std::unique_ptr<tcp::socket>> silent;
  auto hold_forty = [&] {  // the closed ones reopened: 40 silent connections open again
    for (auto& s : silent) {
      if (closed_by_peer(s->native_handle())) s.reset();
    }
    silent.erase(std::remove(silent.begin(), silent.end(), nullptr), silent.end());
    while (silent.size() < 40) {
      silent.push_back(std::make_unique<tcp::socket>(io));
      silent.back()->connect(ep);
    }
    const auto t0 = std::chrono::steady_clock::now();  // until the server has taken them all
    while (server.sessions() + server.evicted_connections() + server.rejected_connections() < 40 &&
           std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  };
  TlsClient operator_(c.cert);
  int served = 0;
  for (int i = 0; i < 16; ++i) {
    hold_forty();
    const int status =
        operator_.get(server.port(), std::string("/control?token=silent-token-7&cmd=") + (i % 2 ? "resume" : "pause"));
    EXPECT_EQ(status, 200) << "control request " << i;
    served += status == 200 ? 1 : 0;
  }
  EXPECT_EQ(served, 16);
  hold_forty();
  // the headset's reconnect: its page, then its control session over WSS
  TlsClient headset(c.cert);
  EXPECT_EQ(headset.get(server.port(), "/state"), 200);
  websocket::stream<beast::ssl_stream<beast::tcp_stream>> ws(headset.io, headset.ctx);
  ws.next_layer().set_verify_callback(ssl::host_name_verification("127.0.0.1"));
  beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(5));
  beast::error_code ec;
  beast::get_lowest_layer(ws).connect(ep, ec);
  ASSERT_FALSE(ec) << ec.message();
  ws.next_layer().handshake(ssl::stream_base::client, ec);
  ASSERT_FALSE(ec) << "TLS handshake: " << ec.message();
  beast::get_lowest_layer(ws).expires_never();
  ws.handshake("127.0.0.1:" + std::to_string(server.port()), "/ws?token=silent-token-7", ec);
  ASSERT_FALSE(ec) << "WebSocket handshake: " << ec.message();
  ws.text(true);
  ws.write(asio::buffer(std::string("{\"operator\": 1}")), ec);
  ASSERT_FALSE(ec) << ec.message();
  const auto t0 = std::chrono::steady_clock::now();
  while (control_messages.load() == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(control_messages.load(), 1) << "the headset's input reached the hook as the operator's";
  server.stop();
  fs::remove_all(dir);
}

// RFC 6455 8.1 over WSS, while the server streams states: a text message that is not UTF-8 is
// closed with 1007 and never handed on
TEST(ViewerTls, AnInvalidUtf8TextMessageIsClosedWith1007WhileStreaming) {
  const std::string dir = temp_dir("utf8");
  const CertificateFiles c = ensure_certificate(dir, "127.0.0.1");
  std::atomic<int> hooked{0};
  auto o = tls_options(c, "utf8-token");
  o.on_client_message = [&](std::uint64_t, bool, std::string_view) { ++hooked; };
  ViewerServer server(o, "{}");
  server.start();
  std::atomic<bool> streaming{true};
  std::thread publisher([&] {
    for (int i = 0; streaming; ++i) {
      server.publish_state("{\"t\": " + std::to_string(i) + "}");
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  TlsClient client(c.cert);
  websocket::stream<beast::ssl_stream<beast::tcp_stream>> ws(client.io, client.ctx);
  ws.next_layer().set_verify_callback(ssl::host_name_verification("127.0.0.1"));
  beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(5));
  beast::get_lowest_layer(ws).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
  ws.next_layer().handshake(ssl::stream_base::client);
  beast::get_lowest_layer(ws).expires_never();
  ws.handshake("127.0.0.1:" + std::to_string(server.port()), "/ws?token=utf8-token");
  // a masked text frame, "\xc3\x28" no UTF-8 sequence, written under the WebSocket stream
  const std::string payload = "ok \xc3\x28";
  const char mask[4] = {0x01, 0x02, 0x03, 0x04};
  std::string frame = {'\x81', static_cast<char>(0x80 | payload.size())};
  frame.append(mask, 4);
  for (std::size_t i = 0; i < payload.size(); ++i) frame.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
  asio::write(ws.next_layer(), asio::buffer(frame));
  beast::error_code ec;
  for (int i = 0; i < 100000 && !ec; ++i) {  // states until the server's Close
    beast::flat_buffer b;
    ws.read(b, ec);
  }
  streaming = false;
  publisher.join();
  EXPECT_EQ(ec, websocket::error::closed) << ec.message();
  EXPECT_EQ(ws.reason().code, websocket::close_code::bad_payload) << "1007";
  EXPECT_EQ(hooked.load(), 0);
  server.stop();
  fs::remove_all(dir);
}

// a client that breaks the protocol (a text message not UTF-8) and then answers neither the
// Close nor TLS's close_notify: closed with 1007, and the connection is then closed by the
// server within the closing handshake's deadline (it waited for the client's close_notify until
// the idle timeout)
TEST(ViewerTls, AClientThatDoesNotFinishTheCloseIsClosed) {
  const std::string dir = temp_dir("close");
  const CertificateFiles c = ensure_certificate(dir, "127.0.0.1");
  auto o = tls_options(c, "close-token");
  o.ws_idle_timeout = std::chrono::seconds(60);  // not what closes it
  ViewerServer server(o, "{}");
  server.start();
  TlsClient client(c.cert);
  websocket::stream<beast::ssl_stream<beast::tcp_stream>> ws(client.io, client.ctx);
  beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(5));
  beast::get_lowest_layer(ws).connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
  ws.next_layer().handshake(ssl::stream_base::client);
  ws.handshake("127.0.0.1:" + std::to_string(server.port()), "/ws");
  for (int i = 0; i < 1000 && server.clients() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(server.clients(), 1);
  const std::string frame = {'\x81', '\x82', 0, 0, 0, 0, '\xc3', '\x28'};  // masked (a zero mask), "\xc3\x28"
  asio::write(ws.next_layer(), asio::buffer(frame));
  char close_frame[4] = {};
  asio::read(ws.next_layer(), asio::buffer(close_frame));  // the server's Close: its code
  EXPECT_EQ(static_cast<unsigned char>(close_frame[0]), 0x88u) << "a Close";
  EXPECT_EQ((static_cast<unsigned char>(close_frame[2]) << 8) | static_cast<unsigned char>(close_frame[3]), 1007);
  // then nothing from the client: raw bytes (the server's close_notify) read, never answered
  const int fd = beast::get_lowest_layer(ws).socket().native_handle();
  const auto t0 = std::chrono::steady_clock::now();
  bool closed = false;
  while (!closed && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10)) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 10) <= 0) continue;
    char raw[256];
    const auto r = ::recv(fd, raw, sizeof raw, MSG_DONTWAIT);
    closed = r == 0 || (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK);
  }
  EXPECT_TRUE(closed) << "still open 10 s after the Close";
  const auto t1 = std::chrono::steady_clock::now();
  while (server.clients() > 0 && std::chrono::steady_clock::now() - t1 < std::chrono::seconds(5)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(server.clients(), 0) << "its place given back";
  server.stop();
  fs::remove_all(dir);
}

// a connection that never sends its ClientHello is dropped at the handshake deadline, not at
// the keep-alive one
TEST(ViewerTls, ASilentConnectionIsDroppedAtTheHandshakeDeadline) {
  const std::string dir = temp_dir("deadline");
  const CertificateFiles c = ensure_certificate(dir, "127.0.0.1");
  auto o = tls_options(c, "t");
  o.http_read_timeout = std::chrono::seconds(60);  // the wait for a keep-alive connection's next request
  ViewerServer server(o, "{}");
  server.start();
  asio::io_context io;
  tcp::socket silent(io);
  silent.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server.port()));
  const auto t0 = std::chrono::steady_clock::now();
  while (!closed_by_peer(silent.native_handle()) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(closed_by_peer(silent.native_handle())) << "still open after 10 s";
  server.stop();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ulna::viewer
