// The viewer's connections: an HTTP session (keep-alive, a deadline on every read and write) that
// hands an accepted /ws upgrade to a WebSocket session (a read loop for client frames, a
// latest-only outbox, a deadline on every write). Both are templates on the transport so that a
// TLS stream (beast::ssl_stream<beast::tcp_stream>) or an in-memory test stream can stand in
// for the TCP stream; the server (viewer_server.cpp) instantiates them for beast::tcp_stream and
// fuzz/fuzz_viewer_ws.cpp for beast::test::stream.
//
// Threading: every session runs on its own strand (the executor of its socket); the Hub is shared
// by all sessions and by the callers of publish_*(), so it is atomics and one short mutex.
// Lifetime: the Hub outlives the io_context (the server declares it first), so a session
// destroyed with a pending handler when the io_context goes may still touch it.
#pragma once

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <type_traits>
#include <utility>
#include <vector>

#include "viewer/http_handler.hpp"

namespace ulna::viewer {

/// Whether a transport is TLS (its sessions start with the handshake).
template <class Stream>
struct IsTls : std::false_type {};
template <class Next>
struct IsTls<boost::beast::ssl_stream<Next>> : std::true_type {};

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

/// The kinds of connection, each with its own limit (SessionConfig::limits), so that no kind can
/// take another's places (docs/viewer.md, "The server's limits").
enum class Kind : int {
  kPending = 0,  ///< accepted, no whole first request yet (over TLS, the handshake not done either)
  kRequests,     ///< HTTP requests without the token (the pages, /state, /model.json), kept alive between them
  kViewer,       ///< read-only WebSocket viewers (/ws)
  kControl,      ///< holding the token: control sessions (/ws?token=...) and /control commands
};
inline constexpr std::size_t kKinds = 4;
inline constexpr std::size_t index(Kind k) { return static_cast<std::size_t>(k); }

/// Limits and deadlines of every session (from ViewerServer::Options).
struct SessionConfig {
  /// From the TCP accept to a whole first request: the TLS handshake (over TLS) and the request's
  /// header; a connection silent that long is closed
  Clock::duration handshake_timeout = std::chrono::seconds(3);
  Clock::duration http_read_timeout = std::chrono::seconds(5);     ///< a keep-alive connection's next whole request
  Clock::duration http_write_timeout = std::chrono::seconds(5);    ///< a whole response
  Clock::duration ws_handshake_timeout = std::chrono::seconds(3);  ///< the 101 response; the closing handshake (either side's)
  Clock::duration ws_idle_timeout = std::chrono::seconds(8);       ///< nothing received: pinged at half, closed at the end
  Clock::duration ws_write_timeout = std::chrono::seconds(5);      ///< one message to a client that stopped reading
  std::size_t max_client_message = 64 * 1024;                      ///< a longer client message closes the session (1009)
  /// Connections of each kind at once (index(Kind)): pending, requests, viewers, control. A full
  /// kind takes the place of its connection that has waited longest (a pending one, one waiting
  /// for its next request or closing); when none waits, the newcomer is refused (503).
  std::array<std::size_t, kKinds> limits{32, 16, 16, 4};
};

/// The latest state and frame, shared (not copied) by every session's outbox.
struct Snapshot {
  std::shared_ptr<const std::string> state;
  std::uint64_t state_seq = 0;
  std::shared_ptr<const std::vector<std::uint8_t>> frame;
  std::uint64_t frame_seq = 0;
};

/// What the Hub needs from a session, whatever its transport.
class SessionBase {
 public:
  virtual ~SessionBase() = default;
  /// Closes the transport on the session's strand (any thread may call it); pending operations
  /// then complete with an error and the session goes.
  virtual void close_now() = 0;
  /// WebSocket sessions: queue the snapshot's newer parts (any thread).
  virtual void offer(const Snapshot&) {}
  /// A connection of `kind` that waits (for its handshake, its next request, its close): since
  /// when, for evicting the oldest; nullopt when it is of another kind or busy.
  virtual std::optional<Clock::time_point> evictable_since(Kind) const { return std::nullopt; }
  /// Claims a waiting connection of `kind` for eviction (its places given back at once) and
  /// closes it; false if it is no longer one.
  virtual bool try_evict(Kind) { return false; }
};

class Hub;

/// One admitted connection's places: in Hub::sessions and in its kind's count (both incremented
/// on admission), given back once: on destruction, or early on eviction, from another thread.
class Slot {
 public:
  Slot() = default;
  explicit Slot(std::atomic<long>& total, std::atomic<long>* kind = nullptr) : total_(&total), kind_(kind) {}
  Slot(Slot&& o) noexcept : total_(o.total_.exchange(nullptr)), kind_(o.kind_.exchange(nullptr)) {}
  Slot& operator=(Slot&&) = delete;
  ~Slot() { release(); }
  void release() noexcept {
    if (auto* c = kind_.exchange(nullptr)) --*c;
    if (auto* c = total_.exchange(nullptr)) --*c;
  }
  /// Holds a place of another kind (already counted: Hub::admit) and gives the old one back.
  void change_kind(std::atomic<long>& kind) noexcept {
    if (auto* c = kind_.exchange(&kind)) --*c;
  }

 private:
  std::atomic<std::atomic<long>*> total_{nullptr}, kind_{nullptr};
};

/// What the sessions share: configuration, the HTTP policy, the latest messages, counters and
/// the registry of live sessions (for stop(), broadcasting and eviction).
class Hub {
 public:
  SessionConfig config;
  HttpPolicy policy;
  std::string model_json;
  /// Text messages from WebSocket sessions: the session's id, whether it was opened with the
  /// control token (/ws?token=...), the text (I/O thread).
  std::function<void(std::uint64_t, bool, std::string_view)> on_client_message;
  std::function<void(ControlCommand)> on_control;  ///< an authorised /control command
  /// A WebSocket session opened with the control token has closed (its id: on_client_message's).
  std::function<void(std::uint64_t)> on_control_closed;

  std::atomic<long> sessions{0};                  ///< admitted connections, every kind
  std::array<std::atomic<long>, kKinds> kinds{};  ///< ... of each kind (index(Kind)), at most config.limits
  std::atomic<long> clients{0};                   ///< open WebSocket sessions
  std::atomic<long> websockets{0};                ///< WebSocket sessions made (from the upgrade to the session's end)
  std::atomic<long> sent{0};                      ///< WebSocket messages sent
  std::atomic<long> dropped{0};                   ///< messages replaced by a newer one before they were sent
  std::atomic<long> queued{0};                    ///< messages waiting in outboxes (at most 2 per WebSocket session)
  std::atomic<long> write_timeouts{0};            ///< WebSocket sessions dropped for not reading
  std::atomic<long> received{0};                  ///< client WebSocket messages read
  std::atomic<long> frame_requests{0};            ///< frame requests (kFramePull) from pacing clients
  std::atomic<long> pulling{0};                   ///< open WebSocket sessions that pace their frames
  std::atomic<long> tls_failures{0};              ///< TLS handshakes that failed (plain HTTP, a refused certificate, a stall)
  std::atomic<long> rejected{0};                  ///< connections refused (503): every place of their kind busy
  std::atomic<long> evicted{0};                   ///< waiting connections closed to admit a new one of their kind
  std::atomic<long> lingering{0};                 ///< rejected connections still draining their request

  /// Where publish_*() posts its broadcast (the server's io_context).
  void set_executor(asio::any_io_executor ex) { executor_ = std::move(ex); }

  bool stopping() const noexcept { return stopping_.load(); }

  /// Registers a live session; false once stopping (the session must then close itself).
  bool add(const std::shared_ptr<SessionBase>& s) {
    std::lock_guard<std::mutex> lock(registry_mutex_);
    if (stopping_) return false;
    registry_[s.get()] = s;
    return true;
  }
  void remove(SessionBase* s) {
    std::lock_guard<std::mutex> lock(registry_mutex_);
    registry_.erase(s);
  }
  std::vector<std::shared_ptr<SessionBase>> live() const {
    std::vector<std::shared_ptr<SessionBase>> v;
    std::lock_guard<std::mutex> lock(registry_mutex_);
    v.reserve(registry_.size());
    for (const auto& [p, w] : registry_) {
      if (auto s = w.lock()) v.push_back(std::move(s));
    }
    return v;
  }

  /// Stops admitting sessions and closes every live one.
  void begin_stop() {
    {
      std::lock_guard<std::mutex> lock(registry_mutex_);
      stopping_ = true;
    }
    for (const auto& s : live()) s->close_now();
  }

  std::atomic<long>& count(Kind k) { return kinds[index(k)]; }
  std::size_t limit(Kind k) const { return std::max<std::size_t>(1, config.limits[index(k)]); }

  /// Takes a place of kind `k` (counted in count(k)): a free one, else that of the connection of
  /// kind `k` that has waited longest (evicted); false when every one is busy.
  bool admit(Kind k) {
    if (static_cast<std::size_t>(count(k).fetch_add(1)) < limit(k)) return true;
    if (evict_oldest(k)) return true;  // its place given back: ours stands
    --count(k);
    return false;
  }

  /// Evicts the connection of kind `k` that has waited longest; false if none waits.
  bool evict_oldest(Kind k) {
    std::vector<std::pair<Clock::time_point, std::shared_ptr<SessionBase>>> waiting;
    for (auto& s : live()) {
      if (const auto t = s->evictable_since(k)) waiting.emplace_back(*t, std::move(s));
    }
    std::sort(waiting.begin(), waiting.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [t, s] : waiting) {
      if (s->try_evict(k)) {
        ++evicted;
        return true;
      }
    }
    return false;
  }

  void publish_state(std::string json) {
    auto p = std::make_shared<const std::string>(std::move(json));
    {
      std::lock_guard<std::mutex> lock(latest_mutex_);
      std::swap(latest_.state, p);  // the old one is freed after the unlock
      ++latest_.state_seq;
    }
    notify();
  }
  void publish_frame(std::vector<std::uint8_t> jpeg) {
    auto p = std::make_shared<const std::vector<std::uint8_t>>(std::move(jpeg));
    {
      std::lock_guard<std::mutex> lock(latest_mutex_);
      std::swap(latest_.frame, p);
      ++latest_.frame_seq;
    }
    notify();
  }
  Snapshot snapshot() const {
    std::lock_guard<std::mutex> lock(latest_mutex_);
    return latest_;
  }
  std::string latest_state() const {
    const Snapshot s = snapshot();
    return s.state ? *s.state : std::string("{}");
  }

  /// One HTTP request through the pure handler: nothing applied yet (apply(), once admitted).
  HttpOutcome handle(const Request& req) const {
    return handle_request(policy, req, model_json, [this] { return latest_state(); });
  }
  /// The control command a request authorised (the token checked by the handler).
  void apply(ControlCommand c) {
    if (c != ControlCommand::kNone && on_control) on_control(c);
  }

 private:
  /// Wakes the I/O thread to hand the latest messages to the WebSocket sessions; at most one
  /// broadcast is pending however often the callers publish.
  void notify() {
    if (clients.load() == 0 || stopping_.load() || !executor_) return;
    if (broadcast_pending_.exchange(true)) return;
    asio::post(executor_, [this] {
      broadcast_pending_ = false;
      const Snapshot snap = snapshot();
      for (const auto& s : live()) s->offer(snap);
    });
  }

  mutable std::mutex registry_mutex_;
  std::unordered_map<SessionBase*, std::weak_ptr<SessionBase>> registry_;
  std::atomic<bool> stopping_{false};
  mutable std::mutex latest_mutex_;
  Snapshot latest_;
  std::atomic<bool> broadcast_pending_{false};
  asio::any_io_executor executor_;
};

namespace detail {
/// The transport's own deadline off (tcp_stream: the WebSocket stream keeps its own timeouts).
template <class S>
void disable_transport_timeout(S& s) {
  if constexpr (requires { s.expires_never(); }) s.expires_never();
}
}  // namespace detail

// ---------------------------------------------------------------------------------------------

/// A WebSocket client's text message asking for the next stereo frame: a client that sends it paces
/// the frames (each one sent only when asked for, so at most one is in the network's and the
/// browser's buffers, the newest waiting here); others get every frame their connection keeps up
/// with (docs/viewer.md, "Frame pacing"). It is never a client message for on_client_message.
inline constexpr std::string_view kFramePull = "ulna:frame";

/// A WebSocket session: the state and stereo stream out, client frames in.
template <class Stream>
class WsSession final : public SessionBase, public std::enable_shared_from_this<WsSession<Stream>> {
 public:
  WsSession(Stream&& stream, Hub& hub, Slot slot, bool control)
      : ws_(std::move(stream)),
        executor_(ws_.get_executor()),
        hub_(hub),
        slot_(std::move(slot)),
        write_timer_(executor_),
        close_timer_(executor_),
        control_(control) {}

  ~WsSession() override {
    --hub_.websockets;  // counted by the HTTP session that made this one
    hub_.remove(this);
    if (open_) --hub_.clients;
    if (pull_) --hub_.pulling;
    hub_.queued -= (pending_state_ ? 1 : 0) + (pending_frame_ ? 1 : 0);
  }

  /// Answers the upgrade request; call on the stream's strand (the HTTP session's handler).
  void run(const Request& req) {
    if (!hub_.add(this->shared_from_this())) {
      close_transport();
      return;
    }
    detail::disable_transport_timeout(beast::get_lowest_layer(ws_));
    websocket::stream_base::timeout t{};
    t.handshake_timeout = hub_.config.ws_handshake_timeout;
    t.idle_timeout = hub_.config.ws_idle_timeout;
    t.keep_alive_pings = true;  // a live browser answers the ping; a dead peer is closed at idle_timeout
    ws_.set_option(t);
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& r) { r.set(http::field::server, "ulna"); }));
    ws_.read_message_max(hub_.config.max_client_message);
    ws_.async_accept(req, beast::bind_front_handler(&WsSession::on_accept, this->shared_from_this()));
  }

  void close_now() override {
    asio::post(executor_, [self = this->shared_from_this()] { self->close_transport(); });
  }

  void offer(const Snapshot& snap) override {
    asio::post(executor_, [self = this->shared_from_this(), snap] { self->take(snap); });
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec || closed_) return;
    open_ = true;
    ++hub_.clients;
    watch_close();
    do_read();
    take(hub_.snapshot());  // the latest state at once, not at the next publish
  }

  // --- the read side: every client frame is read (Beast answers Ping and Close itself) ---
  void do_read() { ws_.async_read(rbuf_, beast::bind_front_handler(&WsSession::on_read, this->shared_from_this())); }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) {  // closed by the client (answered), too big (closed with 1009), timed out, aborted
      close_transport();
      return;
    }
    ++hub_.received;
    const auto text = std::string_view(static_cast<const char*>(rbuf_.cdata().data()), rbuf_.cdata().size());
    if (ws_.got_text() && text == kFramePull) {  // frame pacing (docs/viewer.md): the next frame, now
      if (!pull_) ++hub_.pulling;
      pull_ = true;
      frame_credit_ = true;
      ++hub_.frame_requests;
      rbuf_.consume(rbuf_.size());
      maybe_write();
      do_read();
      return;
    }
    if (ws_.got_text() && hub_.on_client_message) {
      try {
        hub_.on_client_message(reinterpret_cast<std::uintptr_t>(this), control_, text);
      } catch (const std::exception& e) {  // a handler's bug must not end the I/O thread
        std::fprintf(stderr, "ulna viewer: client message handler: %s\n", e.what());
      }
    }
    rbuf_.consume(rbuf_.size());
    do_read();
  }

  // --- the write side: at most one message in flight, and only the latest state and frame
  // waiting (a newer one replaces an unsent one), so a slow client never makes memory grow ---
  void take(const Snapshot& snap) {
    if (!open_ || closed_) return;
    if (snap.state && snap.state_seq > state_seq_) {
      if (pending_state_)
        ++hub_.dropped;
      else
        ++hub_.queued;
      pending_state_ = snap.state;
      state_seq_ = snap.state_seq;
    }
    if (snap.frame && snap.frame_seq > frame_seq_) {
      if (pending_frame_)
        ++hub_.dropped;
      else
        ++hub_.queued;
      pending_frame_ = snap.frame;
      frame_seq_ = snap.frame_seq;
    }
    maybe_write();
  }

  void maybe_write() {
    // a pulling client gets a frame only when it asked for one (one in its pipe at most)
    const bool frame_ready = pending_frame_ && (!pull_ || frame_credit_);
    if (writing_ || !open_ || closed_ || (!pending_state_ && !frame_ready)) return;
    // alternate when both wait, so that neither starves the other
    const bool state = pending_state_ && (!frame_ready || !last_was_state_);
    asio::const_buffer buf;
    if (state) {
      buf = asio::buffer(*pending_state_);
      in_flight_ = std::move(pending_state_);  // leaves the outbox slot empty
    } else {
      buf = asio::buffer(*pending_frame_);
      in_flight_ = std::move(pending_frame_);
      frame_credit_ = false;
    }
    --hub_.queued;
    last_was_state_ = state;
    writing_ = true;
    ws_.text(state);
    const unsigned gen = ++write_gen_;
    write_timer_.expires_after(hub_.config.ws_write_timeout);
    write_timer_.async_wait([self = this->shared_from_this(), gen](beast::error_code ec) { self->on_write_deadline(gen, ec); });
    ws_.async_write(buf, beast::bind_front_handler(&WsSession::on_write, this->shared_from_this()));
  }

  void on_write(beast::error_code ec, std::size_t) {
    writing_ = false;
    in_flight_.reset();
    write_timer_.cancel();
    if (ec) {
      close_transport();
      return;
    }
    ++hub_.sent;
    maybe_write();
  }

  void on_write_deadline(unsigned gen, beast::error_code ec) {
    if (ec || gen != write_gen_ || !writing_) return;  // cancelled, or an older write's timer
    ++hub_.write_timeouts;
    close_transport();  // the client stopped reading: drop it
  }

  // --- the closing handshake, bounded: once Beast has begun a close (the client's Close, a
  // protocol error such as 1007 or 1009) its read completes only when the peer finishes it — over
  // TLS when the peer's close_notify comes, which a hostile client never sends — so a client that
  // has not finished it within ws_handshake_timeout is cut off ---
  static constexpr auto kCloseTick = std::chrono::milliseconds(250);
  void watch_close() {
    close_timer_.expires_after(kCloseTick);
    close_timer_.async_wait([self = this->shared_from_this()](beast::error_code ec) {
      if (ec || self->closed_) return;
      self->closing_for_ = self->ws_.is_open() ? Clock::duration::zero() : self->closing_for_ + kCloseTick;
      if (self->closing_for_ >= self->hub_.config.ws_handshake_timeout) {
        self->close_transport();
        return;
      }
      self->watch_close();
    });
  }

  void close_transport() {
    if (!closed_ && control_ && open_ && hub_.on_control_closed) {  // once: the page that held control is gone
      try {
        hub_.on_control_closed(reinterpret_cast<std::uintptr_t>(this));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "ulna viewer: control session close handler: %s\n", e.what());
      }
    }
    closed_ = true;
    write_timer_.cancel();
    close_timer_.cancel();
    beast::get_lowest_layer(ws_).close();
  }

  websocket::stream<Stream> ws_;
  typename Stream::executor_type executor_;
  Hub& hub_;
  Slot slot_;
  asio::steady_timer write_timer_;
  asio::steady_timer close_timer_;  ///< ticks while open: how long a close has been under way
  Clock::duration closing_for_{};
  bool control_ = false;     ///< opened with the control token: its messages are input
  beast::flat_buffer rbuf_;  ///< one client message, at most max_client_message
  std::shared_ptr<const std::string> pending_state_;
  std::shared_ptr<const std::vector<std::uint8_t>> pending_frame_;
  std::shared_ptr<const void> in_flight_;  ///< keeps the message being written alive
  std::uint64_t state_seq_ = 0, frame_seq_ = 0;
  unsigned write_gen_ = 0;
  bool open_ = false, closed_ = false, writing_ = false, last_was_state_ = false;
  bool pull_ = false;          ///< the client paces the frames (it sent kFramePull)
  bool frame_credit_ = false;  ///< ... and may have one now
};

// ---------------------------------------------------------------------------------------------

/// The first byte of a TLS ClientHello (a handshake record); plain HTTP starts with a method.
inline constexpr unsigned char kTlsHandshakeRecord = 0x16;

/// An HTTP connection: admitted as pending, it must complete its handshake (TLS, over TLS) and
/// its first request within SessionConfig::handshake_timeout; each request then takes a place of
/// its kind (requests, a viewer, control: Kind) before it is handled, so that one kind can never
/// take another's places; keep-alive, a deadline on every read and write; an accepted /ws
/// upgrade moves the stream and its place into a WsSession.
template <class Stream>
class HttpSession final : public SessionBase, public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  /// `slot`: a place in Hub::sessions and of Kind::kPending.
  template <class... Args>
  HttpSession(Hub& hub, Slot slot, Args&&... stream_args)
      : stream_(std::forward<Args>(stream_args)...), executor_(stream_.get_executor()), hub_(hub), slot_(std::move(slot)) {}

  ~HttpSession() override { hub_.remove(this); }

  void run() {
    asio::dispatch(executor_, [self = this->shared_from_this()] {
      if (!self->hub_.add(self)) return;  // stopping: the socket closes with the session
      // one deadline from the accept to a whole first request, the TLS handshake included
      beast::get_lowest_layer(self->stream_).expires_after(self->hub_.config.handshake_timeout);
      if constexpr (IsTls<Stream>::value) {
        self->read_hello();
      } else {
        self->do_read();
      }
    });
  }

  void close_now() override {
    asio::post(executor_, [self = this->shared_from_this()] {
      if (!self->upgraded_) beast::get_lowest_layer(self->stream_).close();
    });
  }

  std::optional<Clock::time_point> evictable_since(Kind k) const override {
    const int s = state_.load();
    if (s != encode(k, kWaiting) && s != encode(k, kClosing)) return std::nullopt;
    return Clock::time_point(Clock::duration(since_.load()));
  }

  bool try_evict(Kind k) override {
    int waiting = encode(k, kWaiting), closing = encode(k, kClosing);
    if (!state_.compare_exchange_strong(waiting, encode(k, kEvicted)) &&
        !state_.compare_exchange_strong(closing, encode(k, kEvicted))) {
      return false;
    }
    slot_.release();
    close_now();
    return true;
  }

 private:
  /// What the connection does (with its kind in state_): only a waiting or closing one is evicted.
  enum Phase : int { kWaiting, kBusy, kClosing, kEvicted };
  static constexpr int encode(Kind k, Phase p) { return static_cast<int>(k) * 4 + p; }

  void enter(Phase p) {
    since_ = Clock::now().time_since_epoch().count();
    state_ = encode(kind_, p);
  }

  // --- over TLS: the first bytes say whether a ClientHello comes; plain HTTP is told so ---
  void read_hello() {
    beast::get_lowest_layer(stream_).async_read_some(asio::buffer(hello_),
                                                     beast::bind_front_handler(&HttpSession::on_hello, this->shared_from_this()));
  }

  void on_hello(beast::error_code ec, std::size_t n) {
    if (ec) return;  // closed, reset, the deadline, evicted
    if (static_cast<unsigned char>(hello_[0]) != kTlsHandshakeRecord) {
      ++hub_.tls_failures;  // plain HTTP (or anything else) to the TLS port
      refuse_plain();
      return;
    }
    if constexpr (IsTls<Stream>::value) {
      stream_.async_handshake(asio::ssl::stream_base::server, asio::buffer(hello_, n),
                              [self = this->shared_from_this()](beast::error_code e, std::size_t) {
                                if (e) {
                                  ++self->hub_.tls_failures;  // an untrusted certificate, a stall, not TLS
                                  return;
                                }
                                self->do_read();
                              });
    }
  }

  /// A 400 in clear, saying the port speaks TLS, then the close (what the client still sends
  /// drained for up to 1 s, so that it reads the answer rather than a reset).
  void refuse_plain() {
    static const std::string body = "this port serves HTTPS: open the page with https:// (and the stream with wss://)\n";
    static const std::string response =
        "HTTP/1.1 400 Bad Request\r\nServer: ulna\r\nContent-Type: text/plain\r\n"
        "Content-Length: " +
        std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
    auto& tcp = beast::get_lowest_layer(stream_);
    tcp.expires_after(hub_.config.http_write_timeout);
    asio::async_write(tcp, asio::buffer(response), [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;
      self->shutdown_send();
      self->enter(kClosing);
      beast::get_lowest_layer(self->stream_).expires_after(std::chrono::seconds(1));
      self->drain_plain();
    });
  }
  void drain_plain() {
    beast::get_lowest_layer(stream_).async_read_some(asio::buffer(discard_),
                                                     [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                                                       if (!ec) self->drain_plain();
                                                     });
  }

  // --- requests ---
  void do_read() {
    parser_.emplace();
    configure_parser(*parser_);
    if (kind_ != Kind::kPending) {  // kept alive: the next request within its own deadline
      beast::get_lowest_layer(stream_).expires_after(hub_.config.http_read_timeout);
      enter(kWaiting);
    }  // pending: waiting since the accept, under the handshake deadline
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, this->shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    int waiting = encode(kind_, kWaiting);
    if (!state_.compare_exchange_strong(waiting, encode(kind_, kBusy))) return;  // evicted: closed already
    if (ec == http::error::end_of_stream) {
      shutdown_send();
      return;
    }
    if (ec) {
      // a malformed or oversized request is answered; a timeout, reset or abort just closes
      if (ec.category() == http::make_error_code(http::error::bad_target).category()) send(error_response(ec));
      return;
    }
    Request req = parser_->release();
    parser_.reset();
    HttpOutcome out = hub_.handle(req);
    const Kind kind = out.upgrade ? (out.ws_control ? Kind::kControl : Kind::kViewer)
                                  : (out.control != ControlCommand::kNone ? Kind::kControl : Kind::kRequests);
    if (!take_place(kind)) {
      if (out.control == ControlCommand::kNone) {
        send(busy_response(req, kind));
        return;
      }
      // a command with the token is never refused: applied and answered from the place the
      // connection holds, which is then closed
      out.response.keep_alive(false);
    }
    hub_.apply(out.control);
    if (out.upgrade) {
      upgraded_ = true;
      hub_.remove(this);
      ++hub_.websockets;
      std::make_shared<WsSession<Stream>>(std::move(stream_), hub_, std::move(slot_), out.ws_control)->run(req);
      return;
    }
    send(std::move(out.response));
  }

  /// Moves the connection to a place of `kind` (the one it holds if it is of that kind already).
  bool take_place(Kind kind) {
    if (kind == kind_) return true;
    if (!hub_.admit(kind)) {
      ++hub_.rejected;
      return false;
    }
    slot_.change_kind(hub_.count(kind));
    kind_ = kind;
    state_ = encode(kind_, kBusy);
    return true;
  }

  static Response busy_response(const Request& req, Kind kind) {
    Response busy(http::status::service_unavailable, req.version());
    busy.set(http::field::server, "ulna");
    busy.set(http::field::content_type, "text/plain");
    busy.set(http::field::retry_after, "5");
    busy.body() = kind == Kind::kViewer    ? "too many viewers\n"
                  : kind == Kind::kControl ? "too many control sessions\n"
                                           : "too many requests\n";
    busy.keep_alive(false);
    busy.prepare_payload();
    return busy;
  }

  void send(Response res) {
    res_ = std::move(res);
    beast::get_lowest_layer(stream_).expires_after(hub_.config.http_write_timeout);
    http::async_write(stream_, res_, beast::bind_front_handler(&HttpSession::on_write, this->shared_from_this()));
  }

  void on_write(beast::error_code ec, std::size_t) {
    const bool close = res_.need_eof();
    res_ = {};  // a file body can be a few MiB: not kept while the connection idles
    if (ec || hub_.stopping()) return;
    if (close) {
      shutdown_send();
      enter(kClosing);
      linger();
      return;
    }
    do_read();
  }

  /// After a response that closes the connection: what the client still sends (the rest of a
  /// refused request) is read and dropped for up to 1 s, so that closing with unread data does
  /// not reset the connection before the client has read the response.
  void linger() {
    beast::get_lowest_layer(stream_).expires_after(std::chrono::seconds(1));
    linger_more();
  }
  void linger_more() {
    stream_.async_read_some(asio::buffer(discard_), [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (!ec) self->linger_more();
    });
  }

  void shutdown_send() {
    beast::error_code ec;
    beast::get_lowest_layer(stream_).socket().shutdown(asio::socket_base::shutdown_send, ec);
  }

  Stream stream_;
  typename Stream::executor_type executor_;
  Hub& hub_;
  Slot slot_;
  beast::flat_buffer buffer_{kReadBufferLimit};
  std::optional<RequestParser> parser_;
  Response res_;
  Kind kind_ = Kind::kPending;                                ///< the place it holds (changed on its strand only, when busy)
  std::atomic<int> state_{encode(Kind::kPending, kWaiting)};  ///< encode(kind_, phase), read by evicting threads
  std::atomic<Clock::rep> since_{Clock::now().time_since_epoch().count()};  ///< the phase's start
  bool upgraded_ = false;
  char hello_[512];  ///< over TLS: the first bytes read (a ClientHello's start, handed to the handshake)
  char discard_[512];
};

// ---------------------------------------------------------------------------------------------

/// A connection beyond the pending limit with no waiting one to evict: 503, then what the client sent is
/// read and discarded until it closes or for at most a second, so that closing does not reset
/// the connection (and lose the 503) under a request not yet read.
template <class Stream>
class RejectSession final : public SessionBase, public std::enable_shared_from_this<RejectSession<Stream>> {
 public:
  template <class... Args>
  RejectSession(Hub& hub, Slot slot, Args&&... stream_args)
      : stream_(std::forward<Args>(stream_args)...), executor_(stream_.get_executor()), hub_(hub), slot_(std::move(slot)) {}

  ~RejectSession() override { hub_.remove(this); }

  void run() {
    asio::dispatch(executor_, [self = this->shared_from_this()] {
      if (!self->hub_.add(self)) return;
      beast::get_lowest_layer(self->stream_).expires_after(std::chrono::seconds(1));
      asio::async_write(self->stream_, asio::buffer(kResponse), [self](beast::error_code ec, std::size_t) {
        if (ec) return;
        beast::get_lowest_layer(self->stream_).socket().shutdown(asio::socket_base::shutdown_send, ec);
        self->drain();
      });
    });
  }

  void close_now() override {
    asio::post(executor_, [self = this->shared_from_this()] { beast::get_lowest_layer(self->stream_).close(); });
  }

 private:
  static constexpr std::string_view kResponse =
      "HTTP/1.1 503 Service Unavailable\r\nServer: ulna\r\nContent-Type: text/plain\r\nContent-Length: 18\r\n"
      "Retry-After: 5\r\nConnection: close\r\n\r\ntoo many sessions\n";

  void drain() {
    stream_.async_read_some(asio::buffer(discard_), [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (!ec) self->drain();  // until EOF, an error or the 1 s deadline
    });
  }

  Stream stream_;
  typename Stream::executor_type executor_;
  Hub& hub_;
  Slot slot_;
  char discard_[512];
};

}  // namespace ulna::viewer
