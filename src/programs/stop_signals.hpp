// The process's stop signals: SIGINT, SIGTERM, SIGHUP and SIGQUIT become a StopRequest that the
// run's loop (or a node's) polls, instead of ending the process where it stands
// (docs/teleoperation.md, "How a run ends").
#pragma once

#include <string>

#include "ulna/stop_request.hpp"

namespace ulna::programs {

/// The process's stop request (one per process: signals are).
StopRequest& process_stop();

/// While it lives: the four signals request a stop (the handler does nothing else); the
/// previous handlers restored when it goes.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
};

/// "SIGINT", "SIGTERM", ... ("signal N" for another).
std::string signal_name(int signal_number);
/// The shell's convention for a process ended by a signal: 128 + its number (130 SIGINT, 143 SIGTERM).
inline int interrupted_exit_code(int signal_number) { return 128 + signal_number; }

}  // namespace ulna::programs
