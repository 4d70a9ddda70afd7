#include "viewer/viewer_server.hpp"

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <jpeglib.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace ulna::viewer {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using tcp = asio::ip::tcp;

std::string read_file(const std::string& path, bool& ok) {
  std::ifstream f(path, std::ios::binary);
  ok = static_cast<bool>(f);
  std::stringstream ss;
  if (ok) ss << f.rdbuf();
  return ss.str();
}

std::string content_type(const std::string& target) {
  auto ends = [&](const char* s) { return target.size() >= std::strlen(s) && target.rfind(s) == target.size() - std::strlen(s); };
  if (ends(".html") || target == "/") return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".json")) return "application/json";
  if (ends(".jpg")) return "image/jpeg";
  return "application/octet-stream";
}

}  // namespace

struct ViewerServer::Impl {
  Options o;
  std::string model;
  asio::io_context io;
  std::unique_ptr<tcp::acceptor> acceptor;
  std::thread accept_thread;
  std::atomic<bool> running{false};
  unsigned short bound_port = 0;
  std::atomic<long> clients{0}, sent{0};
  std::atomic<int> connections{0};  ///< connection threads still running (stop() waits for them)
  std::mutex m;
  std::string state = "{}";
  std::uint64_t state_version = 0;
  std::vector<std::uint8_t> frame;
  std::uint64_t frame_version = 0;

  void serve(tcp::socket socket) {
    beast::error_code ec;
    beast::flat_buffer buffer;
    http::request<http::string_body> req;
    http::read(socket, buffer, req, ec);
    if (ec) return;
    const std::string target(req.target());
    if (websocket::is_upgrade(req) && target == "/ws") {
      websocket(std::move(socket), std::move(req));
      return;
    }
    http::response<http::string_body> res;
    res.version(req.version());
    res.set(http::field::server, "ulna");
    res.set(http::field::cache_control, "no-store");
    res.result(http::status::ok);
    std::string path = target.substr(0, target.find('?'));
    if (path == "/model.json") {
      res.body() = model;
    } else if (path == "/state") {
      std::lock_guard<std::mutex> lock(m);
      res.body() = state;
    } else if (path == "/control") {
      const std::string q = target.find('?') == std::string::npos ? "" : target.substr(target.find('?') + 1);
      auto param = [&](const std::string& k) {
        const auto p = q.find(k + "=");
        if (p == std::string::npos) return std::string();
        const auto e = q.find('&', p);
        return q.substr(p + k.size() + 1, e == std::string::npos ? std::string::npos : e - p - k.size() - 1);
      };
      if (!o.allow_control || param("token") != o.token || o.token.empty()) {
        res.result(http::status::forbidden);
        res.body() = "{\"error\": \"control needs --allow-control and the token printed at start-up\"}";
      } else if (param("cmd") == "estop") {
        estop->store(true);
        res.body() = "{\"ok\": \"estop\"}";
      } else if (param("cmd") == "pause" || param("cmd") == "resume") {
        pause->store(param("cmd") == "pause");
        res.body() = "{\"ok\": \"" + param("cmd") + "\"}";
      } else {
        res.result(http::status::bad_request);
        res.body() = "{\"error\": \"cmd must be estop, pause or resume\"}";
      }
      path = ".json";
    } else {
      const std::string file = path == "/" ? "/index.html" : path;
      bool ok = file.find("..") == std::string::npos && file.find('/', 1) == std::string::npos;
      if (ok) res.body() = read_file(o.web_dir + file, ok);
      if (!ok) {
        res.result(http::status::not_found);
        res.body() = "not found";
      }
    }
    res.set(http::field::content_type, content_type(path));
    res.prepare_payload();
    http::write(socket, res, ec);
    socket.shutdown(tcp::socket::shutdown_both, ec);
  }

  void websocket(tcp::socket socket, http::request<http::string_body> req) {
    websocket::stream<tcp::socket> ws(std::move(socket));
    beast::error_code ec;
    ws.accept(req, ec);
    if (ec) return;
    ++clients;
    std::uint64_t seen_state = 0, seen_frame = 0;
    while (running) {
      std::string s;
      std::vector<std::uint8_t> f;
      {
        std::lock_guard<std::mutex> lock(m);
        if (state_version != seen_state) s = state, seen_state = state_version;
        if (frame_version != seen_frame) f = frame, seen_frame = frame_version;
      }
      if (!s.empty()) {
        ws.text(true);
        ws.write(asio::buffer(s), ec);
        if (ec) break;
        ++sent;
      }
      if (!f.empty()) {
        ws.binary(true);
        ws.write(asio::buffer(f), ec);
        if (ec) break;
        ++sent;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    --clients;
    ws.close(websocket::close_code::normal, ec);
  }

  std::atomic<bool>* estop = nullptr;
  std::atomic<bool>* pause = nullptr;
};

ViewerServer::ViewerServer(Options options, std::string model_json) : impl_(std::make_unique<Impl>()) {
  impl_->o = std::move(options);
  impl_->model = std::move(model_json);
  impl_->estop = &estop_requested;
  impl_->pause = &pause_requested;
}

ViewerServer::~ViewerServer() { stop(); }

void ViewerServer::start() {
  Impl& s = *impl_;
  beast::error_code ec;
  const auto addr = asio::ip::make_address(s.o.address, ec);
  if (ec) throw std::runtime_error("--serve: bad address " + s.o.address);
  s.acceptor = std::make_unique<tcp::acceptor>(s.io);
  const tcp::endpoint ep(addr, s.o.port);
  s.acceptor->open(ep.protocol(), ec);
  if (!ec) s.acceptor->set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor->bind(ep, ec);
  if (!ec) s.acceptor->listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("--serve: cannot listen on " + s.o.address + ":" + std::to_string(s.o.port) + ": " + ec.message());
  s.bound_port = s.acceptor->local_endpoint(ec).port();
  s.running = true;
  s.accept_thread = std::thread([this] {
    Impl& s = *impl_;
    while (s.running) {
      beast::error_code ec;
      tcp::socket socket(s.io);
      s.acceptor->accept(socket, ec);
      if (ec) break;
      // a client that never sends its request does not hold its thread (and stop()) for long
      const timeval timeout{2, 0};
      ::setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
      // each connection on its own thread; its socket belongs to s.io, so it must be gone
      // before the server is (stop() waits for `connections` to reach 0)
      ++s.connections;
      auto sock = std::make_shared<tcp::socket>(std::move(socket));
      std::thread([impl = &s, sock]() mutable {
        impl->serve(std::move(*sock));
        sock.reset();
        --impl->connections;
      }).detach();
    }
  });
}

void ViewerServer::stop() noexcept {
  Impl& s = *impl_;
  if (!s.running.exchange(false)) return;
  beast::error_code ec;
  if (s.acceptor) {
    // wake the blocked accept with a connection of our own, then close
    const auto addr = asio::ip::make_address(s.o.address == "0.0.0.0" ? "127.0.0.1" : s.o.address, ec);
    tcp::socket poke(s.io);
    poke.connect(tcp::endpoint(addr, s.bound_port), ec);
    s.acceptor->cancel(ec);
    s.acceptor->close(ec);
  }
  if (s.accept_thread.joinable()) s.accept_thread.join();
  // websocket clients leave within a cycle of `running`; requests within the read timeout
  for (int i = 0; i < 500 && s.connections > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

unsigned short ViewerServer::port() const noexcept { return impl_->bound_port ? impl_->bound_port : impl_->o.port; }

std::string ViewerServer::url() const { return "http://" + impl_->o.address + ":" + std::to_string(port()) + "/"; }

void ViewerServer::publish_state(std::string json) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->state = std::move(json);
  ++impl_->state_version;
}

void ViewerServer::publish_frame(std::vector<std::uint8_t> jpeg) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->frame = std::move(jpeg);
  ++impl_->frame_version;
}

long ViewerServer::clients() const noexcept { return impl_->clients; }
long ViewerServer::messages_sent() const noexcept { return impl_->sent; }

std::string make_token() {
  std::random_device rd;
  std::mt19937_64 rng((static_cast<std::uint64_t>(rd()) << 32) ^ rd());
  char b[33];
  std::snprintf(b, sizeof b, "%016llx%016llx", static_cast<unsigned long long>(rng()), static_cast<unsigned long long>(rng()));
  return b;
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
