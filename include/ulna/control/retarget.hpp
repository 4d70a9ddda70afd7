// ulna — the control cycle's stage 3: an accepted tracker sample becomes the arm's joint
// targets: One Euro filtered, then the elbow-first IK (include/ulna/arm_kinematics.hpp),
// with the targets' rate between consecutive samples to predict them until the next one.
#pragma once

#include <array>

#include "ulna/control/one_euro.hpp"
#include "ulna/control/side.hpp"

namespace ulna::control {

struct FilterConfig {
  bool enabled = true;          ///< One Euro filtering of the tracker
  PoseFilter::Params params;
};

struct ArmTarget {
  ArmIkSolver ik{ArmParams{}};
  PoseFilter filter;
  Pose filtered;                                        ///< the last accepted sample, filtered
  double t_seen = -1e9;                                 ///< controller time it arrived [s]
  std::array<double, kArmDof> q{}, v{};                 ///< the IK's joint targets [rad] and their rate [rad/s]
};

/// The targets for an accepted sample X (dt after the one before; `reanchored` restarts the
/// filter; `tracking` whether the side was tracking, so that the rate means something).
void retarget_arm(const FilterConfig& c, ArmTarget& a, const Pose& X, double dt, bool reanchored, bool tracking,
                  double t) noexcept;

}  // namespace ulna::control
