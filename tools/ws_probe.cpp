// ulna_ws_probe: a viewer client for soak tests and measurements. Connects to the viewer's
// WebSocket (ws://HOST:PORT/ws), reads for SECONDS and prints one JSON line: how many state
// messages (text) and stereo frames (binary) arrived, their rates and bytes.
// Usage: ulna_ws_probe HOST PORT SECONDS
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: ulna_ws_probe HOST PORT SECONDS\n");
    return 2;
  }
  const std::string host = argv[1], port = argv[2];
  const double seconds = std::atof(argv[3]);
  long texts = 0, binaries = 0;
  double bytes = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  try {
    boost::asio::io_context io;
    tcp::resolver resolver(io);
    websocket::stream<beast::tcp_stream> ws(io);
    beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(5));
    beast::get_lowest_layer(ws).connect(resolver.resolve(host, port));
    beast::get_lowest_layer(ws).expires_never();
    ws.set_option(websocket::stream_base::timeout::suggested(beast::role_type::client));
    ws.handshake(host + ":" + port, "/ws");
    beast::flat_buffer b;
    while (elapsed() < seconds) {
      ws.read(b);
      (ws.got_text() ? texts : binaries) += 1;
      bytes += static_cast<double>(b.size());
      b.consume(b.size());
    }
    beast::error_code ec;
    ws.close(websocket::close_code::normal, ec);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ulna_ws_probe: %s after %.1f s\n", e.what(), elapsed());
    std::printf("{\"state_messages\": %ld, \"frames\": %ld, \"seconds\": %.3f, \"error\": true}\n", texts, binaries, elapsed());
    return 1;
  }
  const double s = elapsed();
  std::printf(
      "{\"state_messages\": %ld, \"frames\": %ld, \"seconds\": %.3f, \"state_rate_hz\": %.2f, \"frame_rate_hz\": %.2f, "
      "\"bytes\": %.0f}\n",
      texts, binaries, s, texts / s, binaries / s, bytes);
  return 0;
}
