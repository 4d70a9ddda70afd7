// The arm chain's Levenberg-Marquardt solver (levenberg_marquardt.hpp).
#include "kinematics/levenberg_marquardt.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>

namespace ulna::chain_internal {
namespace {

double cost(const Errors& e, bool has_roll, const Weights& w) noexcept {
  return w.elbow * w.elbow * e.elbow.squaredNorm() + w.direction * w.direction * e.direction.squaredNorm() +
         (has_roll ? w.roll * w.roll * e.roll * e.roll : 0.0);
}

/// Solves A x = b, A symmetric positive definite (the damped normal equations), by L D L^T in
/// place of A:
/// for fixed sizes the loops unroll, and no square roots (Eigen's LLT took a tenth of a solve
/// at 5 x 5).
template <int NC, class Sq, class Vq>
Vq spd_solve(Sq& A, const Vq& b) noexcept {  // A is overwritten
  if constexpr (NC == Eigen::Dynamic) {
    return Eigen::LLT<Sq>(A).solve(b);
  } else {
    // A's strict lower triangle becomes L (unit diagonal); d = D, inv_d = 1 / D. A is positive
    // definite (damped); a pivot lost to rounding gives a wild step, which the cost refuses.
    double d[NC], inv_d[NC], w[NC];
    for (int j = 0; j < NC; ++j) {
      for (int k = 0; k < j; ++k) w[k] = A(j, k) * d[k];  // L(j, k) D(k)
      double djj = A(j, j);
      for (int k = 0; k < j; ++k) djj -= A(j, k) * w[k];
      d[j] = djj;
      inv_d[j] = 1.0 / djj;
      for (int i = j + 1; i < NC; ++i) {
        double v = A(i, j);
        for (int k = 0; k < j; ++k) v -= A(i, k) * w[k];
        A(i, j) = v * inv_d[j];
      }
    }
    Vq x = b;
    for (int i = 0; i < NC; ++i) {
      for (int k = 0; k < i; ++k) x[i] -= A(i, k) * x[k];
    }
    for (int i = 0; i < NC; ++i) x[i] *= inv_d[i];
    for (int i = NC - 1; i >= 0; --i) {
      for (int k = i + 1; k < NC; ++k) x[i] -= A(k, i) * x[k];
    }
    return x;
  }
}

/// The run's matrices: fixed sizes for NC joints, or dynamic up to kMaxChainJoints.
template <int NC>
struct LmMatrices {
  static constexpr int kMax = NC == Eigen::Dynamic ? N : NC;
  using Jac = Eigen::Matrix<double, 7, NC, 0, 7, kMax>;  ///< the weighted Jacobian
  using Sq = Eigen::Matrix<double, NC, NC, 0, kMax, kMax>;
  using Vq = Eigen::Matrix<double, NC, 1, 0, kMax, 1>;
};

/// The damped step: (H + damping I) dq = g, a held joint's diagonal 1 (its column of J is zero,
/// so its step is 0).
template <int NC, class Sq, class Vq>
Vq damped_step(const Sq& H, const Vq& g, double damping, std::uint32_t locked, int n) noexcept {
  Sq A = H;
  A.diagonal().array() += damping;
  for (int i = 0; i < n; ++i) {
    if (locked & (1u << i)) A(i, i) = 1.0;
  }
  return spd_solve<NC>(A, g);
}

/// The tolerances of the options met (the roll's only where a joint can roll the forearm).
bool within_tolerance(const Errors& e, const ChainIkOptions& o, bool has_roll) noexcept {
  return e.elbow_norm <= o.tolerance_m && e.direction_norm <= o.tolerance_rad &&
         (!has_roll || std::abs(e.roll) <= o.tolerance_rad);
}

/// levenberg_marquardt for chains of NC joints (Eigen::Dynamic: any number). The Jacobian's
/// loop stays in this function: moved into a helper of its own, GCC no longer vectorized its
/// cross products and the solve took 5% longer.
template <int NC>
LmResult levenberg_marquardt_sized(const LmProblem& p, ChainAngles& q, const Frames* start, Frames* end) noexcept {
  using M = LmMatrices<NC>;
  const Vec3* const ray = p.ray;  // (the problem's fields as locals: the loops keep them in registers)
  const std::uint32_t locked = p.locked;
  const Weights& w = p.weights;
  const ArmChain& c = p.chain;
  const int n = c.size();
  const bool has_roll = n > c.elbow + 1;  // a joint after the elbow can roll the forearm
  Frames buffer[2];                       // the current frames and the trial's, swapped on an accepted step
  int cur = 0;
  if (start) buffer[0] = *start;
  if (!start) frames(c, q, buffer[0]);
  const Mat3 P_ray = ray ? Mat3(Mat3::Identity() - *ray * ray->transpose()) : Mat3::Identity();
  const Target target(c, p.X_WT);
  auto errors_at = [&](const Frames& fr) noexcept {
    return errors(c, fr.X_WT, fr.p_WE, target, ray ? on_ray(p.p_WE, *ray, fr.p_WE) : p.p_WE);
  };
  LmResult out;
  out.err = errors_at(buffer[0]);
  double current = cost(out.err, has_roll, w), lambda = 1e-9;
  int it = 0;
  for (; it < p.options.max_iterations; ++it) {
    if (within_tolerance(out.err, p.options, has_roll)) {
      out.settled = true;
      break;
    }
    const Frames& f = buffer[cur];
    typename M::Jac J(7, n);
    Eigen::Matrix<double, 7, 1> e;
    const Vec3 fa = f.X_WT.R * c.f_T;
    const Mat3 perp = Mat3::Identity() - fa * fa.transpose();
    for (int i = 0; i < n; ++i) {
      if (locked & (1u << i)) {
        J.col(i).setZero();
        continue;
      }
      const Vec3 moves = f.axis[i].cross(f.p_WE - f.point[i]);  // the elbow's velocity
      J.col(i).template head<3>() = w.elbow * (ray ? Vec3(P_ray * moves) : moves);
      J.col(i).template segment<3>(3) = w.direction * (perp * f.axis[i]);
      J(6, i) = has_roll ? w.roll * fa.dot(f.axis[i]) : 0.0;
    }
    e.head<3>() = w.elbow * out.err.elbow;
    e.segment<3>(3) = w.direction * (perp * out.err.direction);
    e(6) = has_roll ? w.roll * out.err.roll : 0.0;
    const typename M::Sq H = J.transpose() * J;
    const typename M::Vq g = J.transpose() * e;
    double scale = 1e-300;
    for (int i = 0; i < n; ++i) scale = std::max(scale, H(i, i));
    bool improved = false;
    for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
      const typename M::Vq dq = damped_step<NC>(H, g, lambda * scale + 1e-300, locked, n);
      ChainAngles trial = q;
      for (int i = 0; i < n; ++i) trial[i] += std::clamp(dq[i], -0.5, 0.5);  // a bounded step keeps far starts stable
      frames(c, trial, buffer[1 - cur]);
      const Errors et = errors_at(buffer[1 - cur]);
      const double next = cost(et, has_roll, w);
      if (next <= current) {
        improved = true;
        // a vanishing step or gain: the nearest the chain can come
        if (dq.cwiseAbs().maxCoeff() < 1e-14 || current - next <= 1e-30) out.settled = true;
        q = trial;
        cur = 1 - cur;  // the trial's frames are the current ones from the next iteration on
        out.err = et;
        current = next;
        lambda = std::max(lambda * 0.1, 1e-12);
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved || out.settled) {
      out.settled = true;  // no step improves on q: a (local) least-squares optimum
      ++it;
      break;
    }
  }
  if (end) *end = buffer[cur];
  out.iterations = it;
  return out;
}

}  // namespace

LmResult levenberg_marquardt(const LmProblem& problem, ChainAngles& q, const Frames* start, Frames* end) noexcept {
  switch (problem.chain.size()) {
    case 4:
      return levenberg_marquardt_sized<4>(problem, q, start, end);
    case 5:
      return levenberg_marquardt_sized<5>(problem, q, start, end);
    default:
      return levenberg_marquardt_sized<Eigen::Dynamic>(problem, q, start, end);
  }
}

}  // namespace ulna::chain_internal
