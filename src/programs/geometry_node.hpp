// `ulna node geometry`: the geometric simulator as a node (docs/distributed.md): for every
// robot state it poses the geometric model, checks interference between the arms and hands,
// computes both arms' mass properties, and publishes one GeometryResult (nodes::answer_state)
// carrying the state's sequence number.
#pragma once

#include <string>

namespace ulna::programs {

struct GeometryNodeOptions {
  std::string model;
  double duration = 0.0;  // [s] wall; 0 = until SIGINT/SIGTERM
  double stop = 0.0;      // [m] interference at or below this distance: touching (avoidance keeps d_stop = 0.01 m on the command)
  int domain = -1;
};

/// Answers until the duration or a stop signal; the report on stdout. Exit code 0.
int run_geometry_node(const GeometryNodeOptions& o);

}  // namespace ulna::programs
