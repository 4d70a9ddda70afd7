// The arm chain's Levenberg-Marquardt solver: damped Gauss-Newton steps on the weighted errors
// of a pose (the elbow point, the forearm's direction, its roll; docs/arm_chains.md), with
// fixed-size matrices for the common chains of 4 and 5 joints. Every start of
// solve_chain and solve_chain_along runs it. noexcept, no allocation.
#pragma once

#include <cstdint>

#include "kinematics/chain_internal.hpp"

namespace ulna::chain_internal {

/// The weighted error of a pose: the elbow first [1/m], then the forearm's direction, then
/// its roll [1/rad] (weights in the ratio of the priorities; docs/arm_chains.md).
struct Weights {
  double elbow, direction, roll;
};
/// To converge: the priorities' order with a condition the solver handles well.
inline constexpr Weights kConverge{10.0, 1.0, 0.1};
/// To settle a pose the arm cannot take: the elbow placed all but exactly first.
inline constexpr Weights kPriority{1e5, 1.0, 1e-2};

/// What a run solves: the chain at the tracker pose X_WT (the forearm's direction and roll)
/// with its elbow at p_WE, the joints in `locked` held.
struct LmProblem {
  const ArmChain& chain;
  const ChainIkOptions& options;  ///< max_iterations, tolerance_m, tolerance_rad
  const Pose& X_WT;
  Vec3 p_WE;                 ///< the elbow's target [m]; with `ray`, the ray's origin
  std::uint32_t locked = 0;  ///< bit i: joint i held where it is
  Weights weights = kConverge;
  const Vec3* ray = nullptr;  ///< unit, in W: the elbow anywhere on the ray from p_WE, its distance left free
};

/// Where a run ended.
struct LmResult {
  Errors err;            ///< the errors at the final q
  int iterations = 0;    ///< the iterations taken
  bool settled = false;  ///< the tolerances were met or no step improves (the nearest the chain comes)
};

/// Levenberg-Marquardt steps from q toward the problem's target; q ends at the best point
/// reached. `start`: the frames at q when already computed; `end`: where the frames at the
/// result go (it may be `start`).
LmResult levenberg_marquardt(const LmProblem& problem, ChainAngles& q, const Frames* start = nullptr,
                             Frames* end = nullptr) noexcept;

}  // namespace ulna::chain_internal
