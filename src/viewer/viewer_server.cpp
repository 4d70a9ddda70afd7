#include "viewer/viewer_server.hpp"

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <jpeglib.h>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <random>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "viewer/sessions.hpp"

namespace ulna::viewer {
namespace {

using tcp = asio::ip::tcp;

}  // namespace

struct ViewerServer::Impl {
  explicit Impl(Options opt) : o(std::move(opt)), io(std::max(1, o.io_threads)) {}

  Options o;
  Hub hub;  ///< declared before io: sessions destroyed with the io_context still use it
  asio::io_context io;
  std::optional<tcp::acceptor> acceptor;    ///< on its own strand
  std::optional<asio::ssl::context> tls;    ///< with Options::tls
  std::optional<asio::steady_timer> retry;  ///< after an accept error (EMFILE): try again shortly
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work;
  std::vector<std::thread> threads;
  std::mutex exit_mutex;
  std::condition_variable exit_cv;
  int running_threads = 0;
  bool started = false;
  std::atomic<bool> stopped{false};
  unsigned short bound_port = 0;

  void do_accept() {
    acceptor->async_accept(asio::make_strand(io),
                           [this](beast::error_code ec, tcp::socket socket) { on_accept(ec, std::move(socket)); });
  }

  void on_accept(beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || hub.stopping()) return;
    if (ec) {
      if (ec == asio::error::connection_aborted) return do_accept();  // the client gave up first
      // out of descriptors or buffers: keep the listener, try again in 100 ms
      retry->expires_after(std::chrono::milliseconds(100));
      retry->async_wait([this](beast::error_code e) {
        if (!e && !hub.stopping()) do_accept();
      });
      return;
    }
    beast::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);  // small state messages go out at once
    // a pending place: a free one, else the oldest pending connection's (evicted), so that
    // silent connections can never lock out a real client
    if (hub.admit(Kind::kPending)) {
      ++hub.sessions;
      Slot slot(hub.sessions, &hub.count(Kind::kPending));
      if (tls) {
        std::make_shared<HttpSession<beast::ssl_stream<beast::tcp_stream>>>(hub, std::move(slot), std::move(socket), *tls)->run();
      } else {
        std::make_shared<HttpSession<beast::tcp_stream>>(hub, std::move(slot), std::move(socket))->run();
      }
    } else {  // every pending connection busy this instant (being handled)
      ++hub.rejected;
      if (tls) {
        // a 503 in clear would be noise to a TLS client: closed
      } else if (static_cast<std::size_t>(hub.lingering.load()) < hub.limit(Kind::kPending)) {
        ++hub.lingering;
        std::make_shared<RejectSession<beast::tcp_stream>>(hub, Slot(hub.lingering), std::move(socket))->run();
      }  // else: closed here, without a word
    }
    do_accept();
  }

  void run_thread() {
    for (;;) {
      try {
        io.run();
        break;
      } catch (const std::exception& e) {  // a handler threw: log it, keep serving
        std::fprintf(stderr, "ulna viewer: %s\n", e.what());
      }
    }
    {
      std::lock_guard<std::mutex> lock(exit_mutex);
      --running_threads;
    }
    exit_cv.notify_all();
  }
};

ViewerServer::ViewerServer(Options options, std::string model_json) : impl_(std::make_unique<Impl>(std::move(options))) {
  Impl& s = *impl_;
  Hub& h = s.hub;
  h.model_json = std::move(model_json);
  h.policy.web_dir = s.o.web_dir;
  h.policy.allow_control = s.o.allow_control;
  h.policy.token = s.o.token;
  h.policy.allowed_origins = s.o.allowed_origins;
  h.policy.tls = s.o.tls;
  h.config.handshake_timeout = s.o.handshake_timeout;
  h.config.http_read_timeout = s.o.http_read_timeout;
  h.config.http_write_timeout = s.o.http_write_timeout;
  h.config.ws_handshake_timeout = s.o.ws_handshake_timeout;
  h.config.ws_idle_timeout = s.o.ws_idle_timeout;
  h.config.ws_write_timeout = s.o.ws_write_timeout;
  h.config.max_client_message = s.o.max_client_message;
  h.config.limits = {s.o.max_pending, s.o.max_requests, s.o.max_viewers, s.o.max_control};
  h.on_client_message = s.o.on_client_message;
  h.on_control_closed = s.o.on_control_closed;
  h.on_control = [this](ControlCommand c) {
    if (c == ControlCommand::kEstop) estop_requested = true;
    if (c == ControlCommand::kPause || c == ControlCommand::kResume) pause_requested = c == ControlCommand::kPause;
  };
}

ViewerServer::~ViewerServer() { stop(); }

void ViewerServer::start() {
  Impl& s = *impl_;
  if (s.started) throw std::runtime_error("viewer: a server starts once");
  beast::error_code ec;
  const auto addr = asio::ip::make_address(s.o.address, ec);
  if (ec) throw std::runtime_error("--serve: bad address " + s.o.address + " (an IP address, e.g. 127.0.0.1)");
  if (s.o.tls) {
    s.tls.emplace(asio::ssl::context::tls_server);
    s.tls->set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 | asio::ssl::context::no_sslv3 |
                       asio::ssl::context::no_tlsv1 | asio::ssl::context::no_tlsv1_1 | asio::ssl::context::single_dh_use);
    s.tls->use_certificate_chain_file(s.o.tls_cert, ec);
    if (ec) throw std::runtime_error("--tls: cannot use the certificate " + s.o.tls_cert + ": " + ec.message());
    s.tls->use_private_key_file(s.o.tls_key, asio::ssl::context::pem, ec);
    if (ec) throw std::runtime_error("--tls: cannot use the key " + s.o.tls_key + ": " + ec.message());
  }
  s.acceptor.emplace(asio::make_strand(s.io));
  s.retry.emplace(s.acceptor->get_executor());
  const tcp::endpoint ep(addr, s.o.port);
  s.acceptor->open(ep.protocol(), ec);
  if (!ec) s.acceptor->set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor->bind(ep, ec);
  if (!ec) s.acceptor->listen(asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("--serve: cannot listen on " + s.o.address + ":" + std::to_string(s.o.port) + ": " + ec.message());
  s.bound_port = s.acceptor->local_endpoint(ec).port();
  s.hub.policy.port = s.bound_port;
  s.hub.set_executor(s.io.get_executor());
  s.work.emplace(s.io.get_executor());
  s.started = true;
  asio::post(s.acceptor->get_executor(), [&s] { s.do_accept(); });
  try {
    for (int i = 0; i < std::max(1, s.o.io_threads); ++i) {
      {
        std::lock_guard<std::mutex> lock(s.exit_mutex);
        ++s.running_threads;
      }
      try {
        s.threads.emplace_back([&s] { s.run_thread(); });
      } catch (...) {
        std::lock_guard<std::mutex> lock(s.exit_mutex);
        --s.running_threads;
        throw;
      }
    }
  } catch (const std::system_error& e) {  // no thread for the server: say so, the run goes on without it
    stop();
    throw std::runtime_error(std::string("--serve: cannot start the viewer's thread: ") + e.what());
  }
}

void ViewerServer::stop() noexcept {
  Impl& s = *impl_;
  if (!s.started || s.stopped.exchange(true)) return;
  s.hub.begin_stop();  // no new sessions; every live one closes its socket on its strand
  asio::post(s.acceptor->get_executor(), [&s] {
    beast::error_code ec;
    s.acceptor->close(ec);
    s.retry->cancel();
  });
  s.work.reset();
  // with every socket closed the handlers finish at once and run() returns; whatever is left
  // after 1 s (nothing seen yet) is abandoned to ~io_context
  {
    std::unique_lock<std::mutex> lock(s.exit_mutex);
    if (!s.exit_cv.wait_for(lock, std::chrono::seconds(1), [&s] { return s.running_threads == 0; })) s.io.stop();
  }
  for (auto& t : s.threads) {
    if (t.joinable()) t.join();
  }
}

unsigned short ViewerServer::port() const noexcept { return impl_->bound_port ? impl_->bound_port : impl_->o.port; }

std::string ViewerServer::url() const {
  const std::string& a = impl_->o.address;
  return std::string(impl_->o.tls ? "https://" : "http://") + (a.find(':') != std::string::npos ? "[" + a + "]" : a) + ":" +
         std::to_string(port()) + "/";
}

void ViewerServer::publish_state(std::string json) { impl_->hub.publish_state(std::move(json)); }
void ViewerServer::publish_frame(std::vector<std::uint8_t> jpeg) { impl_->hub.publish_frame(std::move(jpeg)); }

long ViewerServer::clients() const noexcept { return impl_->hub.clients; }
long ViewerServer::pulling_clients() const noexcept { return impl_->hub.pulling; }
long ViewerServer::frame_requests() const noexcept { return impl_->hub.frame_requests; }
long ViewerServer::messages_sent() const noexcept { return impl_->hub.sent; }
long ViewerServer::dropped_messages() const noexcept { return impl_->hub.dropped; }
long ViewerServer::queued_messages() const noexcept { return impl_->hub.queued; }
long ViewerServer::rejected_connections() const noexcept { return impl_->hub.rejected; }
long ViewerServer::evicted_connections() const noexcept { return impl_->hub.evicted; }
long ViewerServer::write_timeouts() const noexcept { return impl_->hub.write_timeouts; }
long ViewerServer::client_messages() const noexcept { return impl_->hub.received; }
long ViewerServer::tls_failures() const noexcept { return impl_->hub.tls_failures; }
long ViewerServer::sessions() const noexcept { return impl_->hub.sessions; }

ListenAddress parse_listen_address(std::string_view s, unsigned short default_port) {
  const std::string what = "--serve " + std::string(s) + ": ";
  if (s.empty()) throw std::invalid_argument("--serve: empty address (ADDR:PORT, e.g. 127.0.0.1:8080)");
  std::string_view addr, port;
  bool has_port = false;
  if (s.front() == '[') {
    const auto close = s.find(']');
    if (close == std::string_view::npos) throw std::invalid_argument(what + "an IPv6 address without its closing ]");
    addr = s.substr(1, close - 1);
    const auto rest = s.substr(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') throw std::invalid_argument(what + "expected :PORT after the ]");
      port = rest.substr(1);
      has_port = true;
    }
  } else {
    const auto colon = s.find(':');
    if (colon != std::string_view::npos && s.find(':', colon + 1) != std::string_view::npos) {
      throw std::invalid_argument(what + "an IPv6 address goes in brackets, e.g. [::1]:8080");
    }
    addr = s.substr(0, colon);
    if (colon != std::string_view::npos) {
      port = s.substr(colon + 1);
      has_port = true;
    }
  }
  if (addr.empty()) throw std::invalid_argument(what + "no address (e.g. 127.0.0.1:8080; 0.0.0.0:8080 for every interface)");
  ListenAddress r;
  if (addr == "localhost") {
    r.address = "127.0.0.1";
  } else {
    boost::system::error_code ec;
    asio::ip::make_address(std::string(addr), ec);
    if (ec) throw std::invalid_argument(what + "the address must be an IP address (e.g. 127.0.0.1) or localhost");
    r.address = std::string(addr);
  }
  r.port = default_port;
  if (has_port) {
    const auto v = parse_port(port);
    if (!v) throw std::invalid_argument(what + "the port must be 1..65535 (0: any free port)");
    r.port = static_cast<unsigned short>(*v);
  }
  return r;
}

std::string make_token() {
  // 128 bits straight from the kernel's generator (/dev/urandom), not from a PRNG seeded by it
  std::random_device rd("/dev/urandom");
  char b[33];
  std::snprintf(b, sizeof b, "%08x%08x%08x%08x", rd(), rd(), rd(), rd());
  return b;
}

std::vector<std::uint8_t> stamp_jpeg(std::vector<std::uint8_t> jpeg, double t, double made_ms) {
  if (jpeg.size() < 2 || jpeg[0] != 0xFF || jpeg[1] != 0xD8) return jpeg;  // not a JPEG: as it is
  char text[64];
  const int n = made_ms >= 0 && made_ms < 1e6 ? std::snprintf(text, sizeof text, "ulna t=%.6f ms=%.1f", t, made_ms)
                                              : std::snprintf(text, sizeof text, "ulna t=%.6f", t);
  if (n <= 0 || n >= static_cast<int>(sizeof text)) return jpeg;
  const std::size_t len = static_cast<std::size_t>(n) + 2;  // the segment's length counts itself
  std::vector<std::uint8_t> seg{0xFF, 0xFE, static_cast<std::uint8_t>(len >> 8), static_cast<std::uint8_t>(len & 0xFF)};
  seg.insert(seg.end(), text, text + n);
  jpeg.insert(jpeg.begin() + 2, seg.begin(), seg.end());
  return jpeg;
}

std::vector<std::uint8_t> encode_jpeg(const std::uint8_t* rgb, int width, int height, int quality) {
  jpeg_compress_struct c;
  jpeg_error_mgr err;
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  unsigned char* out = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &out, &size);
  c.image_width = static_cast<JDIMENSION>(width);
  c.image_height = static_cast<JDIMENSION>(height);
  c.input_components = 3;
  c.in_color_space = JCS_RGB;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, quality, TRUE);
  jpeg_start_compress(&c, TRUE);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(rgb + static_cast<std::size_t>(c.next_scanline) * 3 * width);
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  std::vector<std::uint8_t> v(out, out + size);
  jpeg_destroy_compress(&c);
  std::free(out);
  return v;
}

}  // namespace ulna::viewer
