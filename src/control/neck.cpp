// The robot's neck aimed by the operator's head (include/ulna/control/neck.hpp).
#include "ulna/control/neck.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace ulna::control {

Eigen::Matrix3d neck_rotation(const NeckChain& chain, std::span<const double> theta) noexcept {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  const int n = std::min<int>(chain.n, static_cast<int>(theta.size()));
  for (int k = 0; k < n; ++k) R = R * Eigen::AngleAxisd(theta[static_cast<std::size_t>(k)], chain.axis_B[k]).toRotationMatrix();
  return R;
}

namespace {

/// The residual of the neck's task at R (the head's rotation from rest): the rotation vector
/// from R to the target (three joints), or the chord from the head's forward axis to the
/// target's (fewer).
Eigen::Vector3d task_error(int n, const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_target) noexcept {
  if (n == kMaxNeckJoints) {
    const Eigen::AngleAxisd e(R_target * R.transpose());
    return e.angle() * e.axis();
  }
  return R_target.col(0) - R.col(0);
}

double residual(int n, const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_target) noexcept {
  if (n == kMaxNeckJoints) return Eigen::AngleAxisd(R_target * R.transpose()).angle();
  return std::atan2(R.col(0).cross(R_target.col(0)).norm(), R.col(0).dot(R_target.col(0)));  // exact near 0, unlike acos
}

}  // namespace

double solve_neck(const NeckChain& chain, const Eigen::Matrix3d& R_target, std::array<double, kMaxNeckJoints>& theta) noexcept {
  const int n = std::clamp(chain.n, 0, kMaxNeckJoints);
  if (n == 0) return residual(n, Eigen::Matrix3d::Identity(), R_target);
  // damped Gauss-Newton, each step projected onto the limits; quadratic where the target is
  // reachable, so a handful of iterations from the last cycle's solution
  constexpr int kIterations = 30;
  constexpr double kDamping = 1e-9, kStep = 1e-12, kMaxStep = 0.5;  // [rad]: a step beyond the linearisation's reach is shortened
  constexpr double kSolved = 1e-13;                                 // the task's error at which the head is where it should be
  Eigen::Matrix3d R;
  for (int it = 0;; ++it) {
    std::array<Eigen::Vector3d, kMaxNeckJoints> w;  // each joint's axis at theta, in B
    R.setIdentity();
    for (int k = 0; k < n; ++k) {
      w[k] = R * chain.axis_B[k];
      R = R * Eigen::AngleAxisd(theta[k], chain.axis_B[k]).toRotationMatrix();
    }
    const Eigen::Vector3d e = task_error(n, R, R_target);
    if (it == kIterations || e.squaredNorm() < kSolved * kSolved) break;
    Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
    for (int k = 0; k < n; ++k) J.col(k) = n == kMaxNeckJoints ? w[k] : Eigen::Vector3d(w[k].cross(R.col(0)));
    Eigen::Matrix3d A = J.transpose() * J;
    for (int k = 0; k < kMaxNeckJoints; ++k) A(k, k) += k < n ? kDamping : 1.0;  // unused joints: fixed
    Eigen::Vector3d d = A.ldlt().solve(J.transpose() * e);
    if (d.cwiseAbs().maxCoeff() > kMaxStep) d *= kMaxStep / d.cwiseAbs().maxCoeff();
    double moved = 0.0;
    for (int k = 0; k < n; ++k) {
      const double next = std::clamp(theta[k] + d[k], chain.lower[k], chain.upper[k]);
      moved = std::max(moved, std::abs(next - theta[k]));
      theta[k] = std::isfinite(next) ? next : theta[k];
    }
    if (!(moved > kStep)) {  // at a limit, or converged as far as the linearisation goes
      R = neck_rotation(chain, theta);
      break;
    }
  }
  return residual(n, R, R_target);
}

InputVerdict check_head(const NeckConfig& c, HeadTrack& track, const HeadSample& s, double t) noexcept {
  const Eigen::Vector4d v = s.q_CH.coeffs();
  if (!std::isfinite(s.t) || !v.allFinite() || std::abs(v.norm() - 1.0) > 1e-3) return InputVerdict::kInvalid;
  const Eigen::Quaterniond q = s.q_CH.normalized();
  const Eigen::Vector3d gaze = q * Eigen::Vector3d::UnitX();
  if (std::acos(std::clamp(gaze.x(), -1.0, 1.0)) > c.max_gaze) return InputVerdict::kOutside;  // turned away
  const double gap = s.t - track.t_stamp;
  if (track.have && !(gap > 0.0)) return InputVerdict::kFrozen;  // nothing new: a stalled headset (or its clock went back)
  bool reanchored = false;
  if (track.have && q.angularDistance(track.last) > c.jump_angle + c.turn_rate * gap) {
    // faster than a head turns: a lone spike is rejected, a jump the next samples confirm re-anchors
    const bool consistent = track.jump.pending() && q.angularDistance(track.candidate) < c.jump_angle;
    const bool confirmed = track.jump.confirmed(consistent, c.jump_confirm);
    track.candidate = q;
    if (!confirmed) return InputVerdict::kJump;
    reanchored = true;
  }
  track.jump.clear();
  track.last = q;
  track.have = true;
  track.t_seen = t;
  track.t_stamp = s.t;
  return reanchored ? InputVerdict::kReanchored : InputVerdict::kAccepted;
}

bool read_head(const NeckConfig& c, const FilterConfig& filter, double stale_hold, double stale_stop, const NeckChain& chain,
               LatestValue<HeadSample>& slot, double t, NeckInput& in, InputCounts& counts) noexcept {
  const bool was_following = in.following();
  const double seen_before = in.track.have ? in.track.t_seen : -std::numeric_limits<double>::infinity();
  HeadSample hs;
  std::uint64_t version = 0;
  if (slot.read(hs, version) && version != in.version) {
    in.version = version;
    const double t_before = in.track.t_stamp;
    const InputVerdict v = counts.count(check_head(c, in.track, hs, t));
    if (accepted(v)) {
      Pose X;
      X.R = in.track.last.toRotationMatrix();
      if (v == InputVerdict::kReanchored) in.filter.reset();
      if (filter.enabled) X = in.filter.filter(X, in.track.t_stamp - t_before, filter.params);
      in.residual = solve_neck(chain, X.R, in.theta);
    }
  }
  const bool stale = update_stale(in.track.stale, in.track.have, t - in.track.t_seen, stale_hold, counts);
  const bool following = in.track.have && !stale;
  if (following && !was_following && !(t - seen_before <= stale_stop)) in.t_ramp = t;
  return following;
}

}  // namespace ulna::control
