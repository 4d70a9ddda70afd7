// ulna — the control cycle's retargeting (Stage::kRetarget, stages.hpp): an accepted tracker sample becomes the arm's joint
// targets: One Euro filtered, then the elbow-first IK (include/ulna/arm_kinematics.hpp),
// with the targets' rate between consecutive samples to predict them until the next one.
#pragma once

#include <array>
#include <optional>

#include "ulna/arm_chain.hpp"
#include "ulna/control/one_euro.hpp"
#include "ulna/control/side.hpp"

namespace ulna::control {

struct FilterConfig {
  bool enabled = true;  ///< One Euro filtering of the tracker
  PoseFilter::Params params;
};

struct ArmTarget {
  ArmIkSolver ik{ArmParams{}};         ///< the seed's arm
  std::optional<ChainIkSolver> chain;  ///< any other arm: its chain's solver (then `ik` is unused)
  SeedMap map;                         ///< ... and how the seed's targets map onto it
  PoseFilter filter;
  Pose filtered;                         ///< the last accepted sample, filtered
  double t_seen = -1e9;                  ///< controller time it arrived [s]
  std::array<double, kArmDof> q{}, v{};  ///< the IK's joint targets [rad] and their rate [rad/s]
};

/// Restarts the IK's continuity from the arm joints q (q1..q6; a chain's joints from their slots).
void reset_solver(ArmTarget& a, const ArmAngles& q) noexcept;

/// The targets for an accepted sample X (dt after the one before; `reanchored` restarts the
/// filter; `tracking` whether the side was tracking, so that the rate means something).
void retarget_arm(const FilterConfig& c, ArmTarget& a, const Pose& X, double dt, bool reanchored, bool tracking,
                  double t) noexcept;

}  // namespace ulna::control
