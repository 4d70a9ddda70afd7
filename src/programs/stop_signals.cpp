#include "stop_signals.hpp"

#include <array>
#include <csignal>
#include <string>

namespace ulna::programs {
namespace {

constexpr std::array<int, 4> kStopSignals{SIGINT, SIGTERM, SIGHUP, SIGQUIT};

extern "C" void ulna_on_stop_signal(int signal_number) { process_stop().request(signal_number); }

std::array<struct sigaction, kStopSignals.size()> g_previous{};
int g_installed = 0;  ///< nesting depth of StopSignals (a node's inside a run's: one set of handlers)

}  // namespace

StopRequest& process_stop() {
  static StopRequest stop;
  return stop;
}

StopSignals::StopSignals() {
  if (g_installed++ > 0) return;
  process_stop();  // constructed before a handler can touch it
  struct sigaction sa {};
  sa.sa_handler = ulna_on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (std::size_t i = 0; i < kStopSignals.size(); ++i) {
    ::sigaction(kStopSignals[i], nullptr, &g_previous[i]);
    // a hangup or quit the process was started ignoring (nohup) stays ignored; SIGINT and
    // SIGTERM are always the run's stop (a script's background job inherits SIGINT ignored:
    // its `kill -INT` would otherwise go unheard)
    const bool keep_ignored = g_previous[i].sa_handler == SIG_IGN && (kStopSignals[i] == SIGHUP || kStopSignals[i] == SIGQUIT);
    if (!keep_ignored) ::sigaction(kStopSignals[i], &sa, nullptr);
  }
}

StopSignals::~StopSignals() {
  if (--g_installed > 0) return;
  for (std::size_t i = 0; i < kStopSignals.size(); ++i) ::sigaction(kStopSignals[i], &g_previous[i], nullptr);
}

std::string signal_name(int signal_number) {
  const char* name = stop_signal_name(signal_number);
  return name ? name : "signal " + std::to_string(signal_number);
}

}  // namespace ulna::programs
