// ulna episode replay: an episode's recorded commands re-applied to the simulated robot from
// the recorded initial state (docs/episodes.md), and how far the replayed motion strays from
// the recorded one.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace ulna::teleop {

struct ReplayOptions {
  std::string path;   ///< the episode
  std::string model;  ///< the robot's description; empty: the one the episode names
  /// "control": the commands of every control cycle (/ulna/control: q, v, a), through the
  /// controller's own torque laws (control::Controller::follow) — the run again, to rounding;
  /// "steps": /action alone at the episode's rate, linearly interpolated to the control rate
  /// (what a policy trained on the episode would send) — the deviation says what that costs.
  std::string source = "control";
  bool progress = false;  ///< progress lines on stderr
};

/// Replays; returns {"episode", "source", "steps", "max_qpos_deviation_rad" (over every step
/// and joint), "max_qpos_deviation_joint", "max_qpos_deviation_t", "rms_qpos_deviation_rad",
/// "max_tau_deviation_nm" (control source: replayed vs recorded torques), "objects" (each
/// object's lift and hold, replayed; "recorded_objects" from the stored report), "model_matches"}.
/// Throws std::runtime_error naming the file on any problem.
nlohmann::json replay_episode(const ReplayOptions& options);

}  // namespace ulna::teleop
