// libFuzzer: arbitrary bytes as the client's frames into the server's own WebSocket session
// (src/viewer/sessions.hpp, WsSession) over Beast's in-memory test stream: the upgrade is
// accepted, the latest state is written, the input is read frame by frame (Ping, Close, masked or
// not, fragmented, oversized) until it ends. Aborts when an invariant breaks: a client message
// over the limit handed on, the session left open or counted after its input ended.
//
// Built and run by scripts/fuzz.sh (fuzz/README.md).
#include <boost/beast/_experimental/test/stream.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string_view>

#include "viewer/sessions.hpp"

namespace {

using namespace ulna::viewer;

constexpr std::size_t kMaxMessage = 4 * 1024;  // smaller than the server's 64 KiB: reached more often

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "invariant broken: %s\n", what);
    std::abort();
  }
}

Request upgrade_request() {
  Request req(http::verb::get, "/ws", 11);
  req.set(http::field::host, "127.0.0.1:8080");
  req.set(http::field::connection, "Upgrade");
  req.set(http::field::upgrade, "websocket");
  req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  req.set(http::field::sec_websocket_version, "13");
  return req;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Hub hub;  // before the io_context: a session destroyed with it still counts down here
  std::size_t longest = 0;
  hub.config.max_client_message = kMaxMessage;
  hub.on_client_message = [&longest](std::uint64_t, bool, std::string_view m) {
    longest = std::max(longest, m.size());
    volatile char sink = 0;
    for (char c : m) sink = static_cast<char>(sink ^ c);  // touch every byte (ASan)
  };
  {
    asio::io_context ioc;
    hub.set_executor(ioc.get_executor());
    hub.publish_state("{\"t\": 1}");
    beast::test::stream server(ioc), client(ioc);
    server.connect(client);
    server.append(beast::string_view(reinterpret_cast<const char*>(data), size));  // what the client sent
    client.close();  // ... and then nothing: the server reads end of stream after the input
    ++hub.sessions;
    ++hub.websockets;  // admitted, as the HTTP session does before it hands the stream on
    std::make_shared<WsSession<beast::test::stream>>(std::move(server), hub, Slot(hub.sessions), /*control=*/true)
        ->run(upgrade_request());
    ioc.poll();
    hub.publish_frame(std::vector<std::uint8_t>(100, 0xd8));  // a frame while reading, if still open
    ioc.run();
  }
  check(longest <= kMaxMessage, "a client message over read_message_max was handed on");
  check(hub.clients == 0 && hub.sessions == 0, "the session outlived its input");
  check(hub.queued == 0, "messages left counted in a dead outbox");
  return 0;
}
