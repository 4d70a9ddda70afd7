// `ulna node viewer`: the operator's view as a node (docs/distributed.md, docs/viewer.md).
#pragma once

#include <string>

namespace ulna::programs {

struct ViewerNodeOptions {
  std::string model;
  std::string serve = "127.0.0.1:8080";
  double duration = 0.0;  // [s] wall; 0 = until Ctrl-C
  int domain = -1;
};

/// The robot as its state says (a never-stepped copy of the model posed at the measured
/// joints), the operator's trackers as ghosts, witness lines from its own geometric check of
/// the measured configuration, force feedback, the stereo stream rendered from the same pose,
/// and the nodes' events (interlock, alarm) as the mode; read-only. Until the duration or a
/// stop signal; the report on stdout. Exit code 0.
int run_viewer_node(const ViewerNodeOptions& o);

}  // namespace ulna::programs
