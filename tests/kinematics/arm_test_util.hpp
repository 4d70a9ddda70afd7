// Shared helpers for the arm kinematics tests.
#pragma once

#include <cmath>
#include <numbers>
#include <random>

#include "ulna/arm_kinematics.hpp"

namespace ulna::test {

inline constexpr double kPi = std::numbers::pi;

/// Difference a - b of two angles, wrapped to [-pi, pi].
inline double angle_diff(double a, double b) { return std::remainder(a - b, 2 * kPi); }

/// Random angles on the unique branch, `margin` away from the singular configurations.
inline ArmAngles random_branch_angles(std::mt19937_64& rng, double margin = 0.05) {
  std::uniform_real_distribution<double> full(-kPi, kPi), roll(-kPi / 2 + margin, kPi / 2 - margin),
      elbow(-kPi + margin, -margin), wrist(-1.0, 1.0);
  return {full(rng), roll(rng), full(rng), elbow(rng), full(rng), wrist(rng)};
}

inline double position_error(const Pose& a, const Pose& b) { return (a.p - b.p).norm(); }
inline double rotation_error(const Pose& a, const Pose& b) { return (a.R - b.R).cwiseAbs().maxCoeff(); }

inline bool all_finite(const IkResult& r) {
  for (double v : r.q) {
    if (!std::isfinite(v)) return false;
  }
  return r.p_SE_S.allFinite() && std::isfinite(r.residual);
}

}  // namespace ulna::test
