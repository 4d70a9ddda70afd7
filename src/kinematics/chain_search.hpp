// One solve's search (solve_chain, chain_solve.cpp): the best result so far and the strategies
// that try starts, in the order solve_chain tries them (src/kinematics/starts/, a file each),
// then the settling of what no start reached (chain_settle.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "kinematics/chain_internal.hpp"
#include "kinematics/levenberg_marquardt.hpp"

namespace ulna::chain_internal {

/// The search's state: the best result so far (within limits first, then the elbow's
/// residual, then the direction's).
struct Search {
  const ArmChain& c;
  const ChainIkOptions& o;
  const ChainAngles& previous;
  const Pose& X;
  Vec3 e_target;
  bool has_roll;
  ChainIkResult& r;
  ChainAngles best_q;
  Errors best_err;
  double best_violation = std::numeric_limits<double>::infinity();
  double best_score = std::numeric_limits<double>::infinity();
  bool exact = false, best_settled = false;
  Frames exact_frames;  ///< the frames of the start that came out exact (whole turns do not move the arm)

  Search(const ArmChain& chain, const ChainIkOptions& options, const ChainAngles& prev, const Pose& X_WT, ChainIkResult& result)
      : c(chain),
        o(options),
        previous(prev),
        X(X_WT),
        e_target(X_WT.R * chain.p_TE + X_WT.p),
        has_roll(chain.size() > chain.elbow + 1),
        r(result),
        best_q(prev) {}

  bool reaches(const Errors& e) const noexcept {
    return e.elbow_norm <= o.reach_tolerance && e.direction_norm <= o.reach_tolerance &&
           (!has_roll || std::abs(e.roll) <= o.reach_tolerance);
  }
  /// The result when `q` is final: its residuals into r.
  void take(const ChainAngles& q, const Vec3& p_WE, const Errors& e) noexcept {
    r.q = q;
    r.p_WE = p_WE;
    r.residual_elbow = e.elbow_norm;
    r.residual_direction = e.direction_norm;
    r.residual_roll = std::abs(e.roll);
  }
  /// One start's result: kept when it is the best so far; true when it is exact within the limits.
  bool consider(ChainAngles q, const Errors& err, bool settled) noexcept {
    if (!all_finite(c, q)) return false;
    const double violation = wrap_into_limits(c, q);
    const double score = err.elbow_norm + 1e-3 * err.direction_norm + (has_roll ? 1e-6 * std::abs(err.roll) : 0.0);
    const bool is_exact = violation == 0.0 && reaches(err);
    // an exact result is always taken (a start that missed on the roll alone can score lower)
    if (is_exact || violation < best_violation - 1e-12 || (std::abs(violation - best_violation) <= 1e-12 && score < best_score)) {
      best_q = q;
      best_err = err;
      best_violation = violation;
      best_score = score;
      best_settled = settled;
    }
    return is_exact;
  }
  /// The Levenberg-Marquardt problem of this solve's target, on the chain itself.
  LmProblem problem(const ChainIkOptions& options, std::uint32_t locked = 0u, const Weights& w = kConverge) const noexcept {
    return {.chain = c, .options = options, .X_WT = X, .p_WE = e_target, .locked = locked, .weights = w};
  }
  /// Levenberg-Marquardt from `q` to the target, then considered; `end`: where its final frames go.
  void try_start(ChainAngles q, Frames* end = nullptr) noexcept {
    const LmResult lm = levenberg_marquardt(problem(o), q, nullptr, end);
    r.iterations += lm.iterations;
    ++r.starts;
    exact = consider(q, lm.err, lm.settled);
  }
  /// The branch of `all` nearest the previous solution, a key of 1e6 added outside the limits
  /// (`write_wrapped`: each branch wrapped into them in place). With `key_out` the nearest of
  /// all and its key, else the nearest inside the limits (-1: none).
  int nearest_branch(ChainAngles all[4], const bool ok[4], bool write_wrapped, double* key_out) const noexcept {
    int pick = -1;
    double best = 1e6;
    if (key_out) best = std::numeric_limits<double>::infinity();
    for (int b = 0; b < 4; ++b) {
      if (!ok[b]) continue;
      ChainAngles w = all[b];
      const double key = (wrap_into_limits(c, w) > 0 ? 1e6 : 0.0) + distance(c, w, previous);
      if (write_wrapped) all[b] = w;
      if (key < best) {
        best = key;
        pick = b;
      }
    }
    if (key_out) *key_out = best;
    return pick;
  }

  // The strategies, in the order solve_chain tries them; each returns (or sets `exact`) when
  // its start reached the pose within the limits (src/kinematics/starts/, a file each).
  bool seed_closed_form() noexcept;
  bool track(const ChainPose& previous_pose) noexcept;
  bool quick_start(ChainAngles& quick) noexcept;
  void starts(const std::vector<ArmChain>& tail, bool have_quick, const ChainAngles& quick) noexcept;
  int tail_starts(const ArmChain& t, ChainAngles starts[15], int ns) const noexcept;
  void continuation(const std::vector<ArmChain>& homotopy) noexcept;
  void kicks() noexcept;
  // What no start reached (chain_settle.cpp).
  void settle_unreachable() noexcept;
  void finish(bool exact_first) noexcept;
};

}  // namespace ulna::chain_internal
