// What the solve's starts did not reach (chain_search.hpp): a pose the arm cannot take settled
// in the priorities' order, joints beyond their limits held there, and the result's status.
#include <Eigen/Cholesky>

#include <cmath>

#include "kinematics/chain_search.hpp"

namespace ulna::chain_internal {
namespace {

/// Gauss-Newton on the elbow alone, least-norm steps from q (already near): the elbow exact
/// where it can be, the rest moved as little as that takes. Returns the iterations.
int place_elbow(const ArmChain& c, const ChainIkOptions& o, const Pose& X, const Vec3& e_target, ChainAngles& q,
                Errors& err) noexcept {
  const int n = c.size();
  Frames f;
  frames(c, q, f);
  err = errors(c, f, X, e_target);
  int it = 0;
  for (; it < 5 && err.elbow_norm > o.tolerance_m; ++it) {
    Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, N> J(3, n);
    for (int i = 0; i < n; ++i) J.col(i) = f.axis[i].cross(f.p_WE - f.point[i]);
    Mat3 A = J * J.transpose();
    A.diagonal().array() += 1e-12 * A.trace() + 1e-300;
    const QVec dq = J.transpose() * A.ldlt().solve(err.elbow);
    ChainAngles trial = q;
    for (int i = 0; i < n; ++i) trial[i] += dq[i];
    Frames ft;
    frames(c, trial, ft);
    const Errors et = errors(c, ft, X, e_target);
    if (!(et.elbow_norm < err.elbow_norm)) break;  // as near as it comes
    q = trial;
    f = ft;
    err = et;
  }
  return it;
}

}  // namespace

/// Not reachable within the limits: settled in the priorities' order, the penalty raised step by
/// step (each start in the next's basin), then the elbow placed; kept when within the limits.
void Search::settle_unreachable() noexcept {
  ChainAngles q = best_q;
  LmResult lm;
  for (double w : {1e2, 1e3, 1e4, 1e5}) {
    lm = levenberg_marquardt(problem(o, 0u, Weights{w, 1.0, kPriority.roll}), q);
    r.iterations += lm.iterations;
  }
  Errors err = lm.err;
  r.iterations += place_elbow(c, o, X, e_target, q, err);
  if (wrap_into_limits(c, q) == 0.0) {
    best_q = q;
    best_err = err;
    best_settled = lm.settled;
  }
}

/// The best so far as the result: the joints beyond their limits held there and the rest solved
/// (clamped), the residuals and the status.
void Search::finish(bool exact_first) noexcept {
  if (best_violation > 0) {
    const std::uint32_t locked = hold_at_limits(c, best_q);
    const LmResult lm = levenberg_marquardt(problem(o, locked, kPriority), best_q);
    r.iterations += lm.iterations;
    best_settled = lm.settled;
    hold_at_limits(c, best_q);
    Frames f;
    frames(c, best_q, f);
    best_err = errors(c, f, X, e_target);
    r.clamped_mask = locked;
  }
  const ChainPose reached_pose = exact_first ? ChainPose{exact_frames.X_WT, exact_frames.p_WE} : chain_fk(c, best_q);
  take(best_q, reached_pose.p_WE, best_err);
  exact_frames.X_WT = reached_pose.X_WT;
  exact_frames.p_WE = reached_pose.p_WE;
  if (r.clamped_mask) {
    r.status = IkStatus::kClamped;
  } else if (!reaches(best_err)) {
    r.status = best_settled ? IkStatus::kInconsistent : IkStatus::kNotConverged;
  }
}

}  // namespace ulna::chain_internal
