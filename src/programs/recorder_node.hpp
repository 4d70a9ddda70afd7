// `ulna node recorder`: every topic recorded (docs/distributed.md): the operator's samples as a
// session file, the rest as JSON lines, and optionally the loop as a demonstration episode
// (docs/episodes.md).
#pragma once

#include <string>

#include "teleop/episode_options.hpp"

namespace ulna::programs {

struct RecorderNodeOptions {
  std::string session_out;  // operator samples as a session file (replays with ulna run --session)
  std::string log_out;      // everything else, one JSON line per message
  double duration = 0.0;    // [s] wall; 0 = until the operator's end event or Ctrl-C
  int domain = -1;
  teleop::EpisodeOptions episode;  // --record-episode: the loop as a demonstration episode (docs/episodes.md)
  std::string model;               // the robot's description (the episode's joints, cameras)
};

/// Records until the operator's end event (and 0.5 s for what is in flight), the duration or a
/// stop signal; the report on stdout. Exit code 0.
int run_recorder_node(const RecorderNodeOptions& o);

}  // namespace ulna::programs
