// ulna episode view: an episode in the live viewer's page (docs/viewer.md), with a scrub bar:
// the robot and its scene at each recorded step, the recorded stereo pair, the operator's
// trackers, the distances, the force feedback; play, pause, seek from the page.
#pragma once

#include <string>

namespace ulna::teleop {

struct EpisodeViewOptions {
  std::string path;                      ///< the episode
  std::string serve = "127.0.0.1:8080";  ///< ADDR:PORT (docs/viewer.md); loopback by default
  std::string model;                     ///< the robot's description; empty: the one the episode names
  double exit_after_s = -1.0;            ///< > 0: serve this long, then return (tests); else until SIGINT/SIGTERM
};

/// Serves the episode until interrupted (or exit_after_s). Throws std::runtime_error naming the
/// file on any problem with it, std::invalid_argument on a bad address.
void view_episode(const EpisodeViewOptions& options);

}  // namespace ulna::teleop
