// ulna — a request to stop, as a signal handler makes it and a loop polls it (docs/teleoperation.md,
// "How a run ends"). The first request ends a run the way its end ends it (the controller's
// hold; a robot's release); a second one cuts that release short.
//
// Every member is a lock-free atomic, so that an asynchronous signal handler may set it (the
// only operations a handler may do on shared state, besides volatile std::sig_atomic_t).
#pragma once

#include <atomic>
#include <csignal>

namespace ulna {

struct StopRequest {
  static_assert(std::atomic<int>::is_always_lock_free, "a signal handler sets it");

  std::atomic<int> count{0};   ///< requests made so far (signals received)
  std::atomic<int> signal{0};  ///< the first request's signal number (0: none, or not a signal)

  /// From a signal handler (or any thread): one more request, the first one's signal kept.
  void request(int signal_number) noexcept {
    int none = 0;
    signal.compare_exchange_strong(none, signal_number, std::memory_order_relaxed);
    count.fetch_add(1, std::memory_order_release);
  }
  /// Whether the run is asked to end.
  bool requested() const noexcept { return count.load(std::memory_order_acquire) > 0; }
  /// Whether the end itself is asked to be cut short (a second request).
  bool cut_short() const noexcept { return count.load(std::memory_order_acquire) > 1; }
  /// Forgets every request (a new run in the same process).
  void reset() noexcept {
    count.store(0, std::memory_order_relaxed);
    signal.store(0, std::memory_order_relaxed);
  }
};

/// A stop signal's name: "SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT" (nullptr for another).
inline const char* stop_signal_name(int signal_number) noexcept {
  switch (signal_number) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    case SIGQUIT:
      return "SIGQUIT";
    default:
      return nullptr;
  }
}

}  // namespace ulna
