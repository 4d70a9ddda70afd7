// ulna's viewer: a small HTTP and WebSocket server (Boost.Beast) for the operator's view.
// Read-only by default; control (pause, e-stop) only with --allow-control and the token.
// Asynchronous: a fixed number of I/O threads (Options::io_threads) serve every connection, each
// kind of client bounded on its own (pending handshakes, requests, viewers, control), a deadline
// on every handshake, read and write; never in the control cycle.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace ulna::viewer {

class ViewerServer {
 public:
  struct Options {
    std::string address = "127.0.0.1";  ///< an IP literal; loopback unless the user says otherwise
    unsigned short port = 8080;         ///< 0: any free port
    std::string web_dir;                ///< index.html, app.js, three.module.js, three.core.js
    /// HTTPS and WSS (TLS 1.2+): the certificate chain and its private key, PEM files
    /// (ensure_certificate makes a self-signed pair). Off the machine's own loopback the
    /// server refuses to start without it (require_secure_address).
    bool tls = false;
    std::string tls_cert, tls_key;
    bool allow_control = false;
    std::string token;  ///< required by /control when allow_control
    /// Origins (besides the same origin by IP address or localhost) that may open /ws and use
    /// /control, e.g. "http://robot.lan:8080"; their hosts are also accepted in Host.
    std::vector<std::string> allowed_origins;
    /// Connections of each kind at once, each kind with its own places so that none can take
    /// another's (docs/viewer.md, "The server's limits"). When a kind is full, a newcomer takes
    /// the place of its connection that has waited longest; if none waits it is refused (503).
    std::size_t max_pending = 32;   ///< accepted, without a whole first request yet (over TLS, the handshake too)
    std::size_t max_requests = 16;  ///< HTTP connections without the token (pages, /state), kept alive between requests
    std::size_t max_viewers = 16;   ///< read-only WebSocket viewers (/ws); beyond: 503
    std::size_t max_control = 4;    ///< holding the token: control sessions (/ws?token=...) and /control commands
    int io_threads = 1;             ///< threads running the server's io_context (1 or 2)
    /// From the TCP accept to a whole first request, the TLS handshake included: a connection
    /// that stays silent (no ClientHello, no request) is closed then
    std::chrono::milliseconds handshake_timeout{3000};
    std::chrono::milliseconds http_read_timeout{5000};     ///< a keep-alive connection's next whole request
    std::chrono::milliseconds http_write_timeout{5000};    ///< a whole response
    std::chrono::milliseconds ws_handshake_timeout{3000};  ///< the 101 response; the closing handshake, whoever began it
    std::chrono::milliseconds ws_idle_timeout{8000};       ///< nothing from the client: ping at half, close at the end
    std::chrono::milliseconds ws_write_timeout{5000};      ///< one message; a client that stops reading is dropped
    std::size_t max_client_message = 64 * 1024;            ///< bytes; a longer client message closes the session
    /// Text messages from WebSocket sessions, with an id per session and whether the session
    /// was opened with the control token (/ws?token=..., only with allow_control): only such
    /// a session's messages may act on the robot (the headset's input); a read-only viewer's
    /// may only choose what it is shown (an episode's step). Called on an I/O thread (with
    /// io_threads 2, on either: serialise inside): keep it short.
    std::function<void(std::uint64_t session, bool control, std::string_view text)> on_client_message;
    /// A WebSocket session opened with the control token has closed (its id, as above): the
    /// headset's control is released with it (docs/xr.md, "One operator at a time"). An I/O thread.
    std::function<void(std::uint64_t session)> on_control_closed;
  };

  ViewerServer(Options options, std::string model_json);
  ~ViewerServer();  ///< stop()
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;

  /// Binds and starts serving; throws std::runtime_error saying why it cannot. Once per server.
  void start();
  /// Closes the listener and every connection, joins the I/O threads (within about 1 s whatever
  /// the clients do). Idempotent. Not from an I/O thread (on_client_message): it joins them.
  void stop() noexcept;
  unsigned short port() const noexcept;
  std::string url() const;

  /// The latest state (a JSON object with "t"), streamed to /ws. Cheap, never blocks on the
  /// network: any thread, e.g. the control loop's.
  void publish_state(std::string json);
  /// The latest stereo frame (JPEG), streamed to /ws as binary messages. Same rules.
  void publish_frame(std::vector<std::uint8_t> jpeg);

  long clients() const noexcept;               ///< open WebSocket sessions
  long pulling_clients() const noexcept;       ///< ... of which pace their frames (ask for each one)
  long frame_requests() const noexcept;        ///< frames asked for by pacing clients, so far
  long messages_sent() const noexcept;         ///< WebSocket messages sent
  long dropped_messages() const noexcept;      ///< replaced by a newer one before a slow client got them
  long queued_messages() const noexcept;       ///< waiting in outboxes now (at most 2 per client)
  long rejected_connections() const noexcept;  ///< refused (503): every place of their kind busy
  long evicted_connections() const noexcept;   ///< waiting connections closed to admit a new one of their kind
  long write_timeouts() const noexcept;        ///< WebSocket clients dropped for not reading
  long client_messages() const noexcept;       ///< WebSocket messages received from clients
  long tls_failures()
      const noexcept;              ///< TLS handshakes that failed (plain HTTP to a TLS port: answered 400, a refused certificate)
  long sessions() const noexcept;  ///< admitted connections now, every kind

  std::atomic<bool> estop_requested{false};
  std::atomic<bool> pause_requested{false};

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// "ADDR:PORT" or "ADDR" (default_port) for --serve: ADDR an IPv4 literal, a bracketed IPv6
/// literal ("[::1]:8080") or localhost (127.0.0.1); PORT 1..65535, or 0 for any free port.
/// Throws std::invalid_argument saying what is wrong.
struct ListenAddress {
  std::string address;
  unsigned short port = 0;
};
ListenAddress parse_listen_address(std::string_view addr_port, unsigned short default_port = 8080);

/// Whether an IP literal is this machine's loopback (127.0.0.0/8, ::1).
bool is_loopback(const std::string& address);
/// Throws std::invalid_argument, saying why and what to do, when `address` is not loopback and
/// the server would not use TLS: the token and the operator's input would cross the network in
/// clear, and a headset's browser gives WebXR only to a secure page.
void require_secure_address(const std::string& address, bool tls);

/// A certificate and key for --tls: `cert` and `key` as given when both are; otherwise a
/// self-signed pair (ECDSA P-256, SHA-256, valid 365 days, the subject alternative names
/// IP:`address`, IP:127.0.0.1 and DNS:localhost) in `dir` (created; the key 0600), made on
/// first use and reused after, one pair per address. Returns {cert, key}; throws
/// std::runtime_error naming the file on failure.
struct CertificateFiles {
  std::string cert, key;
  bool created = false;
  std::string sha256;  ///< the certificate's SHA-256 fingerprint, "AB:CD:..." (what a browser's warning shows)
};
CertificateFiles ensure_certificate(const std::string& dir, const std::string& address, const std::string& cert = "",
                                    const std::string& key = "");
/// Where ulna keeps its self-signed certificates: $XDG_CONFIG_HOME/ulna/tls, else ~/.config/ulna/tls.
std::string default_certificate_dir();

/// A fresh random token for --allow-control.
std::string make_token();

/// A JPEG with a comment segment right after its start marker, "ulna t=<seconds>" (`t`: the
/// system clock, seconds since the epoch, as the page's performance.timeOrigin + now(); the
/// time the frame's render began), and " ms=<made_ms>" where made_ms >= 0 (how long rendering
/// and encoding took): decoders skip comments, so the frame is the same image, and its age can be
/// read from it.
std::vector<std::uint8_t> stamp_jpeg(std::vector<std::uint8_t> jpeg, double t, double made_ms = -1.0);

/// JPEG-encodes an RGB image (row 0 at the top).
std::vector<std::uint8_t> encode_jpeg(const std::uint8_t* rgb, int width, int height, int quality = 80);

}  // namespace ulna::viewer
