// The viewer's server on its own: routes, read-only control, WebSocket state, clean stop.
#include <gtest/gtest.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>

#include "viewer/viewer_server.hpp"

namespace ulna::viewer {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
using tcp = boost::asio::ip::tcp;

http::response<http::string_body> get(unsigned short port, const std::string& target) {
  boost::asio::io_context io;
  tcp::socket s(io);
  s.connect(tcp::endpoint(boost::asio::ip::make_address("127.0.0.1"), port));
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, "127.0.0.1");
  http::write(s, req);
  beast::flat_buffer b;
  http::response<http::string_body> res;
  http::read(s, b, res);
  return res;
}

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

}  // namespace
}  // namespace ulna::viewer
