// ulna — the control cycle's input gate for the trackers and the gloves: every operator sample
// is validated before it can move anything (docs/hardening.md). Tracker samples: finite, a
// rotation, time moving on, inside the arm's workspace, at a plausible speed; glove samples:
// finite, within the joints' ranges, time moving on, at a plausible rate. The verdicts, the
// jump's confirmation and the counts are every channel's (input_gate.hpp).
#pragma once

#include <array>
#include <span>

#include "ulna/control/input_gate.hpp"
#include "ulna/control/side.hpp"

namespace ulna::control {

struct TrackerCheckConfig {
  double jump_distance = 0.05;       ///< allowed beyond what the operator's speed explains [m]
  double jump_angle = 0.5;           ///< ... in orientation [rad]
  double operator_speed = 3.0;       ///< fastest plausible forearm motion [m/s]
  double operator_turn_rate = 15.0;  ///< fastest plausible forearm rotation [rad/s]
  int jump_confirm = 5;              ///< consistent samples after a jump that re-anchor the track
  double workspace_margin = 0.10;    ///< a tracker further than e1 + e2 + this is rejected [m]
  double max_residual = 0.10;        ///< | |elbow| - e1 | beyond this is rejected [m]
};

/// One side's tracker track: the last accepted sample, a pending jump.
struct TrackerTrack {
  bool have_good = false;
  double t_good = -1e9;  ///< the last accepted sample's time stamp [s]
  Pose last_accepted, jump_candidate;
  JumpConfirm jump;
};

/// Checks a sample against the track (updated when it is accepted). `dt` gets the time since
/// the previously accepted sample (0 for the first).
InputVerdict check_tracker(const TrackerCheckConfig& c, const ArmParams& arm, TrackerTrack& track, const TrackerSample& sample,
                           double& dt) noexcept;

struct GloveCheckConfig {
  double range_margin = 0.5;  ///< a value further than this outside its robot joint's limits is rejected [rad]
  double max_rate = 40.0;     ///< fastest plausible finger or wrist motion [rad/s]
  double jump = 0.5;          ///< allowed beyond what max_rate explains [rad]
  int jump_confirm = 5;       ///< consistent samples after a jump that re-anchor the track
};

/// One side's glove track: the latest accepted values are the side's glove targets (robot
/// joints: wrist pitch, wrist yaw, hand), with their rate.
struct GloveTrack {
  bool have = false, stale = false;
  bool opening = false;                                                ///< the hand opens after a safe stop with the glove lost
  double t_seen = -1e9;                                                ///< controller time the last accepted sample arrived [s]
  double t_stamp = -1e9;                                               ///< its time stamp [s]
  std::array<double, kGloveValues> target{}, velocity{}, candidate{};  ///< [rad], [rad/s], a pending jump
  JumpConfirm jump;
};

/// Checks a glove sample arriving at controller time t against each value's joint range
/// (lower, upper: kGloveValues each [rad]) and the track; on acceptance the track's targets
/// and rates become the sample's.
InputVerdict check_glove(const GloveCheckConfig& c, std::span<const double> lower, std::span<const double> upper,
                         GloveTrack& track, const GloveSample& sample, double t) noexcept;

}  // namespace ulna::control
