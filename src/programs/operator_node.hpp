// `ulna node operator`: the operator station as a node (docs/distributed.md).
#pragma once

#include "teleop/teleop.hpp"

namespace ulna::programs {

struct OperatorNodeOptions {
  teleop::RunOptions run;  // scenario / session / operator calibration / glove config / model
  double wait = 30.0;      // [s] for the control node to engage
  double linger = 5.0;     // [s] at most, for the end event to be acknowledged
  int readers = 1;         // sample readers to wait for (the control node; 2 with a recorder)
  int domain = -1;
};

/// Streams a session's tracker and glove samples in real time (each at its time stamp after
/// the control node engaged), then announces the end; the report on stdout. Exit code: 0, 1
/// (no control node answered), 128 + a stop signal.
int run_operator_node(const OperatorNodeOptions& o);

}  // namespace ulna::programs
