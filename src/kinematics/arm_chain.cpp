// Any robot's arm: classification, product-of-exponentials kinematics, and the elbow-first
// inverse (docs/arm_chains.md).
#include "ulna/arm_chain.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "fast_atan2.hpp"
#include "fast_sincos.hpp"

namespace ulna {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr int N = kMaxChainJoints;
constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2 * std::numbers::pi;

/// Rotation by angle a about the unit axis w (Rodrigues).
Mat3 rotation(const Vec3& w, double a) noexcept {
  double s, c;
  detail::sincos_fast(a, &s, &c);
  const double v = 1.0 - c;
  Mat3 R;
  R << c + w.x() * w.x() * v, w.x() * w.y() * v - w.z() * s, w.x() * w.z() * v + w.y() * s,  //
      w.y() * w.x() * v + w.z() * s, c + w.y() * w.y() * v, w.y() * w.z() * v - w.x() * s,   //
      w.z() * w.x() * v - w.y() * s, w.z() * w.y() * v + w.x() * s, c + w.z() * w.z() * v;
  return R;
}

/// Paden-Kahan subproblem 1: the angle that rotates p about w onto q (projected). Exact: to
/// rounding (a solution); otherwise to 1e-5 rad (a Newton start).
template <bool Exact = true>
double subproblem1(const Vec3& w, const Vec3& p, const Vec3& q) noexcept {
  // with pp, qq the projections of p, q across w: w . (pp x qq) = w . (p x q) and
  // pp . qq = p . q - (w . p)(w . q)
  const double y = w.dot(p.cross(q)), x = p.dot(q) - w.dot(p) * w.dot(q);
  return Exact ? detail::atan2_fast(y, x) : detail::atan2_coarse(y, x);
}

/// Paden-Kahan subproblem 2: angles (t1, t2) with rot(w1, t1) rot(w2, t2) p = q, |p| = |q|;
/// up to two solutions (one where the circles touch, or the nearest when they do not meet).
template <bool Exact = true>
int subproblem2(const Vec3& w1, const Vec3& w2, const Vec3& p, const Vec3& q, double t1[2], double t2[2]) noexcept {
  const double c = w1.dot(w2), d = c * c - 1.0;
  const Vec3 w12 = w1.cross(w2);
  if (std::abs(d) < 1e-12 || w12.squaredNorm() < 1e-24) return 0;  // parallel axes: not this subproblem
  const double a = (c * w2.dot(p) - w1.dot(q)) / d, b = (c * w1.dot(q) - w2.dot(p)) / d;
  const double g2 = (p.squaredNorm() - a * a - b * b - 2 * a * b * c) / w12.squaredNorm();
  const double g = g2 > 0 ? std::sqrt(g2) : 0.0;
  const int n = g > 0 ? 2 : 1;
  // z = z0 +- g w12; subproblem 1 for both signs from shared products (w1 . w12 = w2 . w12 = 0):
  // t2 turns p onto z about w2, t1 turns z onto q about w1
  const Vec3 z0 = a * w1 + b * w2;
  const double w2p = w2.dot(p), w1q = w1.dot(q);
  const double y2 = w2.dot(p.cross(z0)), dy2 = w2.dot(p.cross(w12));
  const double x2 = p.dot(z0) - w2p * w2.dot(z0), dx2 = p.dot(w12);
  const double y1 = w1.dot(z0.cross(q)), dy1 = w1.dot(w12.cross(q));
  const double x1 = z0.dot(q) - w1.dot(z0) * w1q, dx1 = w12.dot(q);
  for (int k = 0; k < n; ++k) {
    const double sg = k == 0 ? g : -g;
    t2[k] = Exact ? detail::atan2_fast(y2 + sg * dy2, x2 + sg * dx2) : detail::atan2_coarse(y2 + sg * dy2, x2 + sg * dx2);
    t1[k] = Exact ? detail::atan2_fast(y1 + sg * dy1, x1 + sg * dx1) : detail::atan2_coarse(y1 + sg * dy1, x1 + sg * dx1);
  }
  return n;
}

/// The point of line (p1, w1) closest to line (p2, w2), and their distance.
Vec3 closest_on_first(const Vec3& p1, const Vec3& w1, const Vec3& p2, const Vec3& w2, double* distance) noexcept {
  const Vec3 r = p1 - p2;
  const double b = w1.dot(w2), d = w1.dot(r), e = w2.dot(r), den = 1.0 - b * b;
  Vec3 on1 = p1;
  if (den > 1e-14) on1 = p1 + w1 * ((b * e - d) / den);
  const Vec3 on2 = p2 + w2 * w2.dot(on1 - p2);
  if (distance) *distance = (on1 - on2).norm();
  return on1;
}

double distance_to_line(const Vec3& x, const Vec3& p, const Vec3& w) noexcept {
  const Vec3 r = x - p;
  return (r - w * w.dot(r)).norm();
}

/// The current (spatial) axes, points and tracker pose for q.
struct Frames {
  std::array<Vec3, N> axis, point;
  Pose X_WT;
  Vec3 p_WE;
};

template <bool AnyGeneral>
void frames_of(const ArmChain& c, const ChainAngles& q, Frames& f) noexcept {
  // the Denavit-Hartenberg parameters of ArmChain: per joint a turn about z, a move along x, a
  // turn about x and a move along z, each a few multiplications on the frame's columns
  Mat3 R = c.X_W0.R;
  Vec3 t = c.X_W0.p;
  const int n = c.size();
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    f.axis[i] = R.col(2);
    f.point[i] = t;
    double s, co;
    detail::sincos_fast(q[i] - c.joints[k].q0 + c.dh_phi[k], &s, &co);
    const Vec3 x = R.col(0), y = R.col(1);
    R.col(0) = co * x + s * y;
    const Vec3 y1 = co * y - s * x;
    if (AnyGeneral && i + 1 < n && c.dh_general[k]) {  // nearly parallel axes: the whole transform
      R.col(1) = y1;
      const Pose& L = c.dh_L[k];
      t += R * L.p;
      R = R * L.R;
    } else if (i + 1 < n) {
      t += c.dh_a[k] * R.col(0);
      const Vec3 z = R.col(2);
      const double ca = c.dh_cos_alpha[k], sa = c.dh_sin_alpha[k];
      R.col(1) = ca * y1 + sa * z;
      R.col(2) = ca * z - sa * y1;
      t += c.dh_d[k] * R.col(2);
    } else {
      R.col(1) = y1;
    }
  }
  f.X_WT.R = R * c.X_last.R;
  f.X_WT.p = R * c.X_last.p + t;
  f.p_WE = f.X_WT.R * c.p_TE + f.X_WT.p;
}

void frames(const ArmChain& c, const ChainAngles& q, Frames& f) noexcept {
  if (c.dh_any_general) {
    frames_of<true>(c, q, f);
  } else {
    frames_of<false>(c, q, f);
  }
}

using QVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, N, 1>;
using PMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, N, N>;

struct Errors {
  Vec3 elbow, direction;
  double roll = 0.0;
  double elbow_norm = 0.0, direction_norm = 0.0;
};

/// The target's forearm direction fb and a direction across it rb, in W (computed once per target).
struct Target {
  Vec3 r_T;  ///< across the forearm, fixed in T, to measure the roll by
  Vec3 fb, rb;
  Target(const ArmChain& c, const Pose& X) noexcept : r_T(c.f_T.unitOrthogonal()), fb(X.R * c.f_T), rb(X.R * r_T) {}
};

/// atan2(y, x) for x > 0, y >= 0; the series where y << x (the residuals Newton drives to 0).
double angle_of(double y, double x) noexcept {
  if (x > 0.0 && std::abs(y) <= 1e-4 * x) {
    const double z = y / x, zz = z * z;
    return z * (1.0 - zz * (1.0 / 3.0 - zz * 0.2));  // error below z^7 / 7 < 1.5e-29
  }
  return detail::atan2_fast(y, x);
}

/// The errors of the chain at tracker pose X_WT (its elbow at p_WE) against the target t.
Errors errors(const ArmChain& c, const Pose& X_WT, const Vec3& p_WE, const Target& t, const Vec3& e_target) noexcept {
  Errors e;
  e.elbow = e_target - p_WE;
  const Vec3 fa = X_WT.R * c.f_T, ra = X_WT.R * t.r_T;
  const Vec3& fb = t.fb;
  // the direction: the rotation turning fa onto fb (axis k, sine sn, cosine cs), applied to ra
  const Vec3 v = fa.cross(fb);
  const double sn = v.norm(), cs = fa.dot(fb);
  Vec3 ra_fixed;
  if (sn > 1e-300) {
    const Vec3 k = v / sn;
    e.direction_norm = angle_of(sn, cs);  // in (0, pi]
    e.direction = k * e.direction_norm;
    ra_fixed = ra * cs + k.cross(ra) * sn + k * (k.dot(ra) * (1 - cs));
  } else if (cs < 0) {  // opposite: half a turn about any axis at right angles
    const Vec3 k = fa.unitOrthogonal();
    e.direction = k * kPi;
    e.direction_norm = kPi;
    ra_fixed = 2 * k * k.dot(ra) - ra;
  } else {
    e.direction.setZero();
    ra_fixed = ra;
  }
  // the roll left once the direction is matched: the angle about fb from ra turned to rb
  e.roll = angle_of(fb.dot(ra_fixed.cross(t.rb)), ra_fixed.dot(t.rb));
  e.elbow_norm = e.elbow.norm();
  return e;
}

Errors errors(const ArmChain& c, const Frames& f, const Pose& X, const Vec3& e_target) noexcept {
  return errors(c, f.X_WT, f.p_WE, Target(c, X), e_target);
}

/// Wraps q[i] into its limits by whole turns where it can; returns the total violation [rad].
double wrap_into_limits(const ArmChain& c, ChainAngles& q) noexcept {
  double violation = 0.0;
  for (int i = 0; i < c.size(); ++i) {
    const ChainJoint& j = c.joints[static_cast<std::size_t>(i)];
    double v = q[i];
    if (v < j.lower) v += kTwoPi * std::ceil((j.lower - v) / kTwoPi);
    if (v > j.upper) v -= kTwoPi * std::ceil((v - j.upper) / kTwoPi);
    if (v >= j.lower && v <= j.upper) {
      q[i] = v;
    } else {
      violation += std::min(std::abs(q[i] - j.lower), std::abs(q[i] - j.upper));
    }
  }
  return violation;
}

/// Holds every joint beyond its limits at the limit; returns them as a mask (bit i: joint i).
std::uint32_t hold_at_limits(const ArmChain& c, ChainAngles& q) noexcept {
  std::uint32_t locked = 0;
  for (int i = 0; i < c.size(); ++i) {
    const ChainJoint& j = c.joints[static_cast<std::size_t>(i)];
    if (q[i] < j.lower || q[i] > j.upper) {
      q[i] = std::clamp(q[i], j.lower, j.upper);
      locked |= 1u << i;
    }
  }
  return locked;
}

bool all_finite(const ArmChain& c, const ChainAngles& q) noexcept {
  for (int i = 0; i < c.size(); ++i) {
    if (!std::isfinite(q[i])) return false;
  }
  return true;
}

/// The point of the ray from o along unit u nearest p.
Vec3 on_ray(const Vec3& o, const Vec3& u, const Vec3& p) noexcept { return o + u * std::max(u.dot(p - o), 0.0); }

/// The weighted error of a pose: the elbow first [1/m], then the forearm's direction, then
/// its roll [1/rad] (weights in the ratio of the priorities; docs/arm_chains.md).
struct Weights {
  double elbow, direction, roll;
};
/// To converge: the priorities' order with a condition Newton handles well.
constexpr Weights kConverge{10.0, 1.0, 0.1};
/// To settle a pose the arm cannot take: the elbow placed all but exactly first.
constexpr Weights kPriority{1e5, 1.0, 1e-2};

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

/// Levenberg-Marquardt steps from q (joints in `locked` held) toward X on the weighted error.
/// `settled`: the tolerances were met or the steps vanished (the nearest the chain comes).
/// Returns the iterations taken.
template <int NC>
int newton_sized(const ArmChain& c, const ChainIkOptions& o, const Pose& X, const Vec3& e_target, std::uint32_t locked,
                 ChainAngles& q, Errors& err, bool& settled, const Weights& w, const Frames* start, Frames* end,
                 const Vec3* ray) noexcept {
  constexpr int kMax = NC == Eigen::Dynamic ? N : NC;
  using Jac = Eigen::Matrix<double, 7, NC, 0, 7, kMax>;
  using Sq = Eigen::Matrix<double, NC, NC, 0, kMax, kMax>;
  using Vq = Eigen::Matrix<double, NC, 1, 0, kMax, 1>;
  const int n = c.size();
  const bool has_roll = n > c.elbow + 1;  // a joint after the elbow can roll the forearm
  Frames buffer[2];  // the current frames and the trial's, swapped on an accepted step
  int cur = 0;
  if (start) {
    buffer[0] = *start;
  } else {
    frames(c, q, buffer[0]);
  }
  // `ray` (unit, from e_target): the elbow anywhere on that ray, its distance left free
  const Mat3 P_ray = ray ? Mat3(Mat3::Identity() - *ray * ray->transpose()) : Mat3::Identity();
  const Target target(c, X);
  auto errors_at = [&](const Frames& fr) noexcept {
    return errors(c, fr.X_WT, fr.p_WE, target, ray ? on_ray(e_target, *ray, fr.p_WE) : e_target);
  };
  err = errors_at(buffer[0]);
  double current = cost(err, has_roll, w);
  double lambda = 1e-9;
  int it = 0;
  settled = false;
  for (; it < o.max_iterations; ++it) {
    const Frames& f = buffer[cur];
    if (err.elbow_norm <= o.tolerance_m && err.direction_norm <= o.tolerance_rad &&
        (!has_roll || std::abs(err.roll) <= o.tolerance_rad)) {
      settled = true;
      break;
    }
    Jac J(7, n);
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
    e.head<3>() = w.elbow * err.elbow;
    e.segment<3>(3) = w.direction * (perp * err.direction);
    e(6) = has_roll ? w.roll * err.roll : 0.0;
    const Sq H = J.transpose() * J;
    const Vq g = J.transpose() * e;
    double scale = 1e-300;
    for (int i = 0; i < n; ++i) scale = std::max(scale, H(i, i));
    bool improved = false;
    for (int attempt = 0; attempt < 8 && !improved; ++attempt) {
      Sq A = H;
      A.diagonal().array() += lambda * scale + 1e-300;
      for (int i = 0; i < n; ++i) {
        if (locked & (1u << i)) A(i, i) = 1.0;
      }
      const Vq dq = spd_solve<NC>(A, g);
      ChainAngles trial = q;
      for (int i = 0; i < n; ++i) trial[i] += std::clamp(dq[i], -0.5, 0.5);  // a bounded step keeps far starts stable
      Frames& ft = buffer[1 - cur];
      frames(c, trial, ft);
      const Errors et = errors_at(ft);
      const double next = cost(et, has_roll, w);
      if (next <= current) {
        improved = true;
        const double step = dq.cwiseAbs().maxCoeff();
        q = trial;
        cur = 1 - cur;  // f is the trial's frames from the next iteration on
        err = et;
        const double gain = current - next;
        current = next;
        lambda = std::max(lambda * 0.1, 1e-12);
        if (step < 1e-14 || gain <= 1e-30) settled = true;  // the nearest the chain can come
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved || settled) {
      settled = true;  // no step improves on q: a (local) least-squares optimum
      ++it;
      break;
    }
  }
  if (end) *end = buffer[cur];
  return it;
}

/// Levenberg-Marquardt (newton_sized), with fixed-size matrices for the common chains.
/// `start`: the frames at q when already computed; `end`: the frames at the result.
int newton(const ArmChain& c, const ChainIkOptions& o, const Pose& X, const Vec3& e_target, std::uint32_t locked,
           ChainAngles& q, Errors& err, bool& settled, const Weights& w = kConverge, const Frames* start = nullptr,
           Frames* end = nullptr, const Vec3* ray = nullptr) noexcept {
  switch (c.size()) {
    case 4: return newton_sized<4>(c, o, X, e_target, locked, q, err, settled, w, start, end, ray);
    case 5: return newton_sized<5>(c, o, X, e_target, locked, q, err, settled, w, start, end, ray);
    default: return newton_sized<Eigen::Dynamic>(c, o, X, e_target, locked, q, err, settled, w, start, end, ray);
  }
}

/// Gauss-Newton on the elbow alone, least-norm steps from q (already near): the elbow exact
/// where it can be, the rest moved as little as that takes. Returns the iterations.
int place_elbow(const ArmChain& c, const ChainIkOptions& o, const Pose& X, const Vec3& e_target, ChainAngles& q, Errors& err) noexcept {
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

/// The nearest ideal arm's closed form (three shoulder joints, then the elbow, then a roll or
/// nothing), every branch: the elbow point placed by the first two shoulder joints about the
/// shoulder centre, the forearm oriented by the next two (and the roll). out[b] for branch b
/// (bit 0: the shoulder's solution, bit 1: the elbow's); ok[b] false where it does not exist.
/// Exact: to rounding (a seed-class chain's solution); otherwise the angles to 1e-5 rad, for
/// starts (a near-class chain's offsets put them centimetres off; Newton does the rest).
/// With `nearest`, only the shoulder solution nearest it (q1, q2 inside the limits first) gets
/// its elbow branches: half the work, for the first start of a cold solve.
template <bool Exact>
void closed_form_all(const ArmChain& c, const Vec3& e_target, const Mat3& R_target, ChainAngles out[4], bool ok[4],
                     const ChainAngles* nearest = nullptr) noexcept {
  for (int b = 0; b < 4; ++b) ok[b] = false;
  const auto& J = c.joints;
  const Vec3 e0 = c.X_WT0.R * c.p_TE + c.X_WT0.p;
  const Vec3 u = e0 - c.p_WC0;
  Vec3 v = e_target - c.p_WC0;
  if (!(v.norm() > 1e-12) || !(u.norm() > 1e-12)) return;
  v *= u.norm() / v.norm();  // the direction: the nearest the ideal arm comes
  double a1[2], a2[2];
  const int n12 = subproblem2<Exact>(J[0].axis, J[1].axis, u, v, a1, a2);
  const Vec3 p = c.roll == 4 ? J[4].axis : Vec3(c.X_WT0.R * c.f_T);
  const Mat3 RT0 = R_target * c.X_WT0.R.transpose();
  const ChainAngles zero = zero_configuration(c);
  int only = -1;
  if (nearest && n12 == 2) {
    double key[2];
    for (int i = 0; i < 2; ++i) {
      key[i] = 0.0;
      const double a[2] = {a1[i], a2[i]};
      for (int j = 0; j < 2; ++j) {
        const ChainJoint& jt = J[static_cast<std::size_t>(j)];
        double v = zero[j] + a[j];
        if (v < jt.lower) v += kTwoPi * std::ceil((jt.lower - v) / kTwoPi);
        if (v > jt.upper) v -= kTwoPi * std::ceil((v - jt.upper) / kTwoPi);
        key[i] += (v < jt.lower || v > jt.upper ? 1e6 : 0.0) + std::abs(v - (*nearest)[j]);
      }
    }
    only = key[1] < key[0] ? 1 : 0;
  }
  for (int i = 0; i < n12; ++i) {
    if (only >= 0 && i != only) continue;
    const Mat3 R12 = rotation(J[0].axis, a1[i]) * rotation(J[1].axis, a2[i]);
    const Mat3 Rp = R12.transpose() * RT0;  // = R3 R4 (R5)
    double a3[2], a4[2];
    const int n34 = subproblem2<Exact>(J[2].axis, J[3].axis, p, Rp * p, a3, a4);
    for (int k = 0; k < n34; ++k) {
      const int b = i | (k << 1);
      ChainAngles& q = out[b];
      q = zero;
      q[0] += a1[i];
      q[1] += a2[i];
      q[2] += a3[k];
      q[3] += a4[k];
      if (c.roll == 4) {
        const Mat3 R34 = rotation(J[2].axis, a3[k]) * rotation(J[3].axis, a4[k]);
        const Vec3 x = J[4].axis.unitOrthogonal();
        q[4] += subproblem1<Exact>(J[4].axis, x, R34.transpose() * Rp * x);
      }
      ok[b] = true;
    }
  }
}

/// One branch of closed_form_all, as a start.
bool closed_form(const ArmChain& c, const Vec3& e_target, const Mat3& R_target, int branch, ChainAngles& q) noexcept {
  if (c.elbow != 3 || (c.size() != 4 && c.size() != 5)) return false;
  ChainAngles all[4];
  bool ok[4];
  closed_form_all<false>(c, e_target, R_target, all, ok);
  if (!ok[branch]) return false;
  q = all[branch];
  return true;
}

/// Closed-form starts, one per branch (up to four).
int closed_form_starts(const ArmChain& c, const Pose& X, ChainAngles out[4]) noexcept {
  if (c.elbow != 3 || (c.size() != 4 && c.size() != 5)) return 0;
  ChainAngles all[4];
  bool ok[4];
  closed_form_all<false>(c, X.R * c.p_TE + X.p, X.R, all, ok);
  int count = 0;
  for (int b = 0; b < 4; ++b) {
    if (ok[b]) out[count++] = all[b];
  }
  return count;
}

double distance(const ArmChain& c, const ChainAngles& a, const ChainAngles& b) noexcept {
  double d = 0;
  for (int i = 0; i < c.size(); ++i) d += std::abs(a[i] - b[i]);
  return d;
}

}  // namespace

std::string_view to_string(ChainClass c) noexcept {
  switch (c) {
    case ChainClass::kSeed: return "seed";
    case ChainClass::kNearSeed: return "near_seed";
    case ChainClass::kNoRoll: return "no_roll";
    case ChainClass::kGeneral: return "general";
  }
  return "unknown";
}

ChainAngles zero_configuration(const ArmChain& c) noexcept {
  ChainAngles q{};
  for (int i = 0; i < c.size(); ++i) q[i] = c.joints[static_cast<std::size_t>(i)].q0;
  return q;
}

ChainPose chain_fk(const ArmChain& c, const ChainAngles& q) noexcept {
  Frames f;
  frames(c, q, f);
  return {f.X_WT, f.p_WE};
}

namespace {
/// A joint that is in the chain twice (the same id, or the same name), or null: fk would set
/// it once where the IK moved it twice.
const ChainJoint* joint_twice(const std::vector<ChainJoint>& joints) {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      const bool same_id = joints[i].id >= 0 && joints[i].id == joints[k].id;
      const bool same_name = !joints[i].name.empty() && joints[i].name == joints[k].name;
      if (same_id || same_name) return &joints[i];
    }
  }
  return nullptr;
}
}  // namespace

void ArmChain::classify(const Eigen::Vector3d& wrist_point, double tol) {
  const std::string who = std::string(to_string(side)) + " arm: ";
  if (joints.empty() || size() > kMaxChainJoints) {
    throw std::invalid_argument(who + "a chain has 1 to " + std::to_string(kMaxChainJoints) + " joints, not " +
                                std::to_string(joints.size()));
  }
  if (elbow < 1 || elbow >= size()) throw std::invalid_argument(who + "the elbow must come after a shoulder joint in the chain");
  if (const ChainJoint* twice = joint_twice(joints)) throw std::invalid_argument(who + "joint " + twice->name + " is in the chain twice");
  for (auto& j : joints) {
    if (!(j.axis.norm() > 1e-9) || !j.axis.allFinite() || !j.point.allFinite()) {
      throw std::invalid_argument(who + "joint " + j.name + " has no axis");
    }
    j.axis.normalize();
    if (!(j.lower <= j.upper)) throw std::invalid_argument(who + "joint " + j.name + " has its lower limit above its upper");
  }
  // the shoulder centre: the point nearest every shoulder axis (least squares)
  Mat3 A = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  for (int i = 0; i < elbow; ++i) {
    const Mat3 Pp = Mat3::Identity() - joints[i].axis * joints[i].axis.transpose();
    A += Pp;
    b += Pp * joints[i].point;
  }
  p_WC0 = A.jacobiSvd(Eigen::ComputeFullU | Eigen::ComputeFullV).solve(b);
  if (elbow == 1) p_WC0 = joints[0].point;
  shoulder_miss = 0;
  for (int i = 0; i < elbow; ++i) shoulder_miss = std::max(shoulder_miss, distance_to_line(p_WC0, joints[i].point, joints[i].axis));
  // the elbow point: on the elbow axis where it comes nearest the last shoulder axis
  const ChainJoint& je = joints[elbow];
  const ChainJoint& js = joints[elbow - 1];
  Vec3 e = closest_on_first(je.point, je.axis, js.point, js.axis, &elbow_offset);
  roll_offset = 0.0;
  if (roll >= 0) {
    // a roll that misses the elbow moves the elbow in the tracker frame: use the roll axis's
    // point nearest the elbow axis, which is fixed in both
    const ChainJoint& jr = joints[roll];
    roll_offset = distance_to_line(e, jr.point, jr.axis);
    if (roll_offset > tol) e = closest_on_first(jr.point, jr.axis, je.point, je.axis, nullptr);
  }
  p_TE = X_WT0.R.transpose() * (e - X_WT0.p);
  Vec3 f;
  if (roll >= 0) {
    f = joints[roll].axis;
    const Vec3 toward = (wrist_point - e).norm() > 1e-6 ? Vec3(wrist_point - e) : Vec3(X_WT0.p - e);
    if (f.dot(toward) < 0) f = -f;
  } else {
    f = wrist_point - e;
    if (!(f.norm() > 1e-6)) {
      throw std::invalid_argument(who + "cannot tell the forearm's direction: the wrist point is at the elbow (add a " +
                                  std::string(to_string(side)) + "_tracker site at the wrist)");
    }
    f.normalize();
  }
  f_T = X_WT0.R.transpose() * f;
  upper_arm = (e - p_WC0).norm();
  forearm = (wrist_point - e).norm();
  // the forward kinematics' Denavit-Hartenberg frames: joint i's x along the common normal to
  // joint i+1's axis (through where the previous normal arrived, for parallel axes), its origin
  // where that normal leaves the axis
  {
    const int n = size();
    dh_any_general = false;
    dh_general.fill(false);
    std::array<Vec3, kMaxChainJoints> x, o;
    // v made square to z and unit (a frame's x axis); any square direction when v is along z
    auto across = [](const Vec3& z, const Vec3& v) {
      const Vec3 w = v - z * z.dot(v);
      return w.norm() > 1e-9 ? Vec3(w.normalized()) : Vec3(z.unitOrthogonal());
    };
    Vec3 arrival = joints[0].point;  // where the previous normal meets this axis
    for (int i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const Vec3& z = joints[k].axis;
      if (i + 1 < n) {
        const Vec3& z1 = joints[k + 1].axis;
        const Vec3& p1 = joints[k + 1].point;
        const Vec3 cr = z.cross(z1);
        // the common normal where the axes are well apart in direction (more than 0.57 degrees:
        // its feet within 100 times the axes' distance, the kinematics within 1e-12 m of the
        // product of exponentials, tested); parallel to rounding: the normal through where the
        // previous one arrived; in between (ill-conditioned feet): a whole transform (dh_L)
        dh_general[k] = cr.norm() <= 1e-2 && cr.norm() > 1e-12;
        dh_any_general = dh_any_general || dh_general[k];
        if (cr.norm() > 1e-2) {
          o[k] = closest_on_first(arrival, z, p1, z1, nullptr);
          x[k] = cr.normalized();
        } else {  // parallel, or nearly
          o[k] = arrival;
          const Vec3 r = (p1 - arrival) - z * z.dot(p1 - arrival);
          x[k] = r.norm() > 1e-12 ? Vec3(r.normalized()) : across(z, i > 0 ? x[k - 1] : Vec3(z.unitOrthogonal()));
        }
        dh_a[k] = (p1 - o[k]).dot(x[k]);
        const double alpha = std::atan2(cr.dot(x[k]), z.dot(z1));
        dh_cos_alpha[k] = std::cos(alpha);
        dh_sin_alpha[k] = std::sin(alpha);
      } else {  // the last: the previous normal's arrival and direction
        o[k] = arrival;
        x[k] = across(z, i > 0 ? x[k - 1] : Vec3(z.unitOrthogonal()));
        dh_a[k] = 0.0;
        dh_cos_alpha[k] = 1.0;
        dh_sin_alpha[k] = 0.0;
      }
      if (i > 0 && !dh_general[k - 1]) {  // from the arrival frame (x[i-1], z) to this joint's frame
        dh_d[k - 1] = (o[k] - arrival).dot(z);
        dh_phi[k] = std::atan2(x[k - 1].cross(x[k]).dot(z), x[k - 1].dot(x[k]));
      } else {
        dh_phi[k] = 0.0;  // joint 0, or after a whole transform (which lands on this frame)
      }
      dh_d[k] = 0.0;
      if (i + 1 < n) {
        const Vec3& z1 = joints[k + 1].axis;
        const Vec3& p1 = joints[k + 1].point;
        // where the next frame's origin search starts: on the next axis (nearly parallel: the
        // foot of the perpendicular from o, which is well-conditioned)
        arrival = dh_general[k] ? Vec3(p1 + z1 * z1.dot(o[k] - p1)) : Vec3(o[k] + dh_a[k] * x[k]);
      }
    }
    auto frame = [&](int i) {
      const std::size_t k = static_cast<std::size_t>(i);
      Pose F;
      F.R.col(0) = x[k];
      F.R.col(1) = joints[k].axis.cross(x[k]);
      F.R.col(2) = joints[k].axis;
      F.p = o[k];
      return F;
    };
    X_W0 = frame(0);
    for (int i = 0; i + 1 < n; ++i) {  // the whole transforms, frame i+1 in frame i
      const std::size_t k = static_cast<std::size_t>(i);
      if (!dh_general[k]) continue;
      const Pose a = frame(i), b = frame(i + 1);
      dh_L[k].R = a.R.transpose() * b.R;
      dh_L[k].p = a.R.transpose() * (b.p - a.p);
    }
    const Pose F_last = frame(n - 1);
    X_last.R = F_last.R.transpose() * X_WT0.R;
    X_last.p = F_last.R.transpose() * (X_WT0.p - F_last.p);
  }
  const bool seed_roles = elbow == 3 && roll == 4 && size() == 5;
  if (seed_roles && shoulder_miss <= tol && elbow_offset <= tol && roll_offset <= tol) {
    cls = ChainClass::kSeed;
  } else if (seed_roles) {
    cls = ChainClass::kNearSeed;
  } else if (elbow == 3 && roll < 0 && size() == 4) {
    cls = ChainClass::kNoRoll;
  } else {
    cls = ChainClass::kGeneral;
  }
}

namespace {

/// The arm `s` of the way from the nearest ideal arm (s = 0: the shoulder axes through the
/// shoulder centre, the elbow and the roll through the elbow point moved onto the last shoulder
/// axis) to `real` (s = 1).
ArmChain between(const ArmChain& real, double s) {
  ArmChain c = real;
  const Vec3 e_real = real.X_WT0.R * real.p_TE + real.X_WT0.p;
  const ChainJoint& last = real.joints[static_cast<std::size_t>(real.elbow - 1)];
  const Vec3 e_ideal = real.p_WC0 + last.axis * last.axis.dot(e_real - real.p_WC0);
  const Vec3 d = e_ideal - e_real;
  for (int i = 0; i < real.elbow; ++i) c.joints[static_cast<std::size_t>(i)].point = real.p_WC0;
  for (int i = real.elbow; i < real.size(); ++i) c.joints[static_cast<std::size_t>(i)].point = e_ideal;
  c.X_WT0.p = real.X_WT0.p + d;
  for (int i = 0; i < real.size(); ++i) {
    auto& p = c.joints[static_cast<std::size_t>(i)].point;
    p = (1 - s) * p + s * real.joints[static_cast<std::size_t>(i)].point;
  }
  c.X_WT0.p = (1 - s) * c.X_WT0.p + s * real.X_WT0.p;
  const Vec3 wrist_real = e_real + real.X_WT0.R * real.f_T * std::max(real.forearm, 1e-3);
  c.classify(wrist_real + (1 - s) * d);
  return c;
}

}  // namespace

ChainIkSolver::ChainIkSolver(const ArmChain& chain, const ChainIkOptions& options)
    : chain_(chain), options_(options), previous_(zero_configuration(chain)) {
  if (chain_.size() < 1 || chain_.size() > kMaxChainJoints || chain_.elbow < 0) {
    throw std::invalid_argument("ChainIkSolver: the chain is not classified (ArmChain::classify)");
  }
  if ((chain_.cls == ChainClass::kNearSeed || chain_.cls == ChainClass::kNoRoll) && chain_.elbow == 3) {
    for (double s : {0.0, 0.2, 0.4, 0.6, 0.8}) homotopy_.push_back(between(chain_, s));
  }
  if (chain_.elbow > 3 && chain_.size() - chain_.elbow <= 2) {
    ArmChain t = chain_;
    const int k = chain_.elbow - 3;
    t.joints.erase(t.joints.begin(), t.joints.begin() + k);
    t.elbow = 3;
    t.roll = chain_.roll >= 0 ? chain_.roll - k : -1;
    const Vec3 e = chain_.X_WT0.R * chain_.p_TE + chain_.X_WT0.p;
    try {
      t.classify(e + chain_.X_WT0.R * chain_.f_T * std::max(chain_.forearm, 1e-3));
      tail_.push_back(t);
    } catch (const std::invalid_argument&) {  // the last three shoulder joints do not make a shoulder: no such starts
    }
  }
}

namespace {

/// One solve's search (ChainIkSolver::solve): the stages that try starts, in order, and the
/// best result so far (within limits first, then the elbow's residual, then the direction's).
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
      : c(chain), o(options), previous(prev), X(X_WT), e_target(X_WT.R * chain.p_TE + X_WT.p),
        has_roll(chain.size() > chain.elbow + 1), r(result), best_q(prev) {}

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
  /// Newton from `q` to the target, then considered; `end`: where its final frames go.
  void try_start(ChainAngles q, Frames* end = nullptr) noexcept {
    Errors err;
    bool settled = false;
    r.iterations += newton(c, o, X, e_target, 0u, q, err, settled, kConverge, nullptr, end);
    ++r.starts;
    exact = consider(q, err, settled);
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

  bool seed_closed_form() noexcept;
  bool track(const ChainPose& previous_pose) noexcept;
  bool quick_start(ChainAngles& quick) noexcept;
  void starts(const std::vector<ArmChain>& tail, bool have_quick, const ChainAngles& quick) noexcept;
  int tail_starts(const ArmChain& t, ChainAngles starts[15], int ns) const noexcept;
  void continuation(const std::vector<ArmChain>& homotopy) noexcept;
  void kicks() noexcept;
  void settle_unreachable() noexcept;
  void finish(bool exact_first) noexcept;
};

/// The seed's class: the closed form, exact on the branch nearest the previous solution.
bool Search::seed_closed_form() noexcept {
  ChainAngles all[4];
  bool ok[4];
  closed_form_all<true>(c, e_target, X.R, all, ok);
  double best = 0.0;
  const int pick = nearest_branch(all, ok, true, &best);
  if (pick < 0 || best >= 1e6) return false;
  Frames& f = exact_frames;  // (a later start overwrites them before they are read)
  frames(c, all[pick], f);
  const Errors err = errors(c, f, X, e_target);
  if (err.elbow_norm > o.reach_tolerance || err.direction_norm > o.reach_tolerance || std::abs(err.roll) > o.reach_tolerance) {
    return false;
  }
  take(all[pick], f.p_WE, err);
  return true;
}

/// Tracking: when the previous solution is near, a few Newton steps from it.
bool Search::track(const ChainPose& previous_pose) noexcept {
  const Errors near = errors(c, previous_pose.X_WT, previous_pose.p_WE, Target(c, X), e_target);
  if (!(near.elbow_norm < 0.05 && near.direction_norm < 0.3 && std::abs(near.roll) < 0.5)) return false;
  ChainAngles q = previous;
  Errors err;
  bool settled = false;
  ChainIkOptions warm = o;
  warm.max_iterations = 3;
  Frames& fp = exact_frames;  // (a later start overwrites them before they are read)
  frames(c, previous, fp);
  r.iterations += newton(c, warm, X, e_target, 0u, q, err, settled, kConverge, &fp, &fp);
  ++r.starts;
  ChainAngles wrapped = q;
  if (wrap_into_limits(c, wrapped) != 0.0 || !reaches(err)) return false;
  take(wrapped, fp.p_WE, err);  // whole turns of a joint do not move the arm
  return true;
}

/// The first start, as cheaply as it comes: the shoulder's closed-form solution nearest the
/// previous solution, its elbow branch nearest (inside the limits).
bool Search::quick_start(ChainAngles& quick) noexcept {
  ChainAngles two[4];
  bool ok[4];
  closed_form_all<false>(c, e_target, X.R, two, ok, &previous);
  const int pick = nearest_branch(two, ok, false, nullptr);  // as the general sort
  if (pick < 0) return false;
  quick = two[pick];
  try_start(quick, &exact_frames);
  return true;
}

/// For a clavicle: the joints before the last three shoulder joints held (at the previous
/// solution, at zero), the tail's closed form. Appends to `starts` (at most 12); returns the count.
int Search::tail_starts(const ArmChain& t, ChainAngles starts[15], int ns) const noexcept {
  const int k = c.elbow - 3;
  const ChainAngles helds[2] = {previous, zero_configuration(c)};
  for (const ChainAngles& held : helds) {
    Mat3 R = Mat3::Identity();
    Vec3 tr = Vec3::Zero();
    for (int i = 0; i < k; ++i) {  // the held joints' product of exponentials
      const ChainJoint& j = c.joints[static_cast<std::size_t>(i)];
      const Mat3 Ri = rotation(j.axis, held[i] - j.q0);
      tr = R * (j.point - Ri * j.point) + tr;
      R = R * Ri;
    }
    Pose Xt;  // the target as the tail sees it
    Xt.R = R.transpose() * X.R;
    Xt.p = R.transpose() * (X.p - tr);
    ChainAngles sub[4];
    const int m = closed_form_starts(t, Xt, sub);
    for (int b = 0; b < m && ns < 12; ++b) {
      ChainAngles q = held;
      for (int i = 0; i < t.size(); ++i) q[k + i] = sub[b][i];
      starts[ns++] = q;
    }
  }
  return ns;
}

/// The starts: the nearest ideal arm's closed form (nearest the previous solution first, those
/// inside the limits before the others), the previous solution, the zero configuration.
void Search::starts(const std::vector<ArmChain>& tail, bool have_quick, const ChainAngles& quick) noexcept {
  ChainAngles s[15];
  int ns = closed_form_starts(c, X, s);
  if (!tail.empty()) ns = tail_starts(tail[0], s, ns);
  double key[12];  // <= 12: insertion sort
  for (int i = 0; i < ns; ++i) {
    ChainAngles w = s[i];
    key[i] = (wrap_into_limits(c, w) > 0 ? 1e6 : 0.0) + distance(c, w, previous);
  }
  for (int i = 1; i < ns; ++i) {
    for (int k = i; k > 0 && key[k] < key[k - 1]; --k) {
      std::swap(key[k], key[k - 1]);
      std::swap(s[k], s[k - 1]);
    }
  }
  s[ns++] = previous;
  s[ns++] = zero_configuration(c);
  for (int i = 0; i < ns && !exact; ++i) {
    if (have_quick && s[i] == quick) continue;  // tried first
    try_start(s[i], &exact_frames);
  }
}

/// Continuation from the ideal arm's branches, through the arms between, to this one.
void Search::continuation(const std::vector<ArmChain>& homotopy) noexcept {
  for (int branch = 0; branch < 4 && !exact && !homotopy.empty(); ++branch) {
    const ArmChain& ideal = homotopy[0];
    ChainAngles q;
    if (!closed_form(ideal, X.R * ideal.p_TE + X.p, X.R, branch, q)) continue;
    Errors err;
    bool settled = false;
    ChainIkOptions stage = o;
    stage.max_iterations = 6;
    for (std::size_t k = 1; k < homotopy.size(); ++k) {
      r.iterations += newton(homotopy[k], stage, X, X.R * homotopy[k].p_TE + X.p, 0u, q, err, settled);
    }
    r.iterations += newton(c, o, X, e_target, 0u, q, err, settled);
    ++r.starts;
    exact = consider(q, err, settled);
  }
}

/// Near the shoulder's singularity (the first and third shoulder axes close to parallel, where
/// only their sum or difference is well defined): the best so far turned along that family,
/// q1 + d, q3 - d (a1 . a3), out of the wrong one's local minimum; and near the straight elbow
/// (the forearm along the third shoulder axis, where only the sum of that axis's and the roll's
/// angles is defined): q3 + d, q5 - d (a3 . a5).
void Search::kicks() noexcept {
  static constexpr double kTurns[] = {0.75, -0.75, 1.5, -1.5, 2.25, -2.25, 3.14159};
  double alignment = 0.0, straight = 0.0, roll_alignment = 0.0;
  if (c.elbow == 3 && !exact && std::isfinite(best_violation)) {
    Frames fb;
    frames(c, best_q, fb);
    alignment = fb.axis[0].dot(fb.axis[2]);
    straight = fb.axis[2].dot(fb.X_WT.R * c.f_T);
    if (c.roll == 4) roll_alignment = fb.axis[2].dot(fb.axis[4]);
  }
  for (int kick = 0; kick < 14 && !exact; ++kick) {
    const bool shoulder_family = kick < 7;
    if (shoulder_family ? std::abs(alignment) <= 0.5 : std::abs(straight) <= 0.5) continue;
    const double d = kTurns[kick % 7];
    ChainAngles q = best_q;
    if (shoulder_family) {
      q[0] += d;
      q[2] -= d * (alignment > 0 ? 1.0 : -1.0);
    } else {
      q[2] += d;
      if (c.roll == 4) q[4] -= d * (roll_alignment > 0 ? 1.0 : -1.0);
    }
    Errors err;
    bool settled = false;
    r.iterations += newton(c, o, X, e_target, 0u, q, err, settled);
    ++r.starts;
    exact = consider(q, err, settled);
  }
}

/// Not reachable within the limits: settled in the priorities' order, the penalty raised step by
/// step (each start in the next's basin), then the elbow placed; kept when within the limits.
void Search::settle_unreachable() noexcept {
  ChainAngles q = best_q;
  Errors err;
  bool settled = false;
  for (double w : {1e2, 1e3, 1e4, 1e5}) {
    r.iterations += newton(c, o, X, e_target, 0u, q, err, settled, Weights{w, 1.0, kPriority.roll});
  }
  r.iterations += place_elbow(c, o, X, e_target, q, err);
  if (wrap_into_limits(c, q) == 0.0) {
    best_q = q;
    best_err = err;
    best_settled = settled;
  }
}

/// The best so far as the result: the joints beyond their limits held there and the rest solved
/// (clamped), the residuals and the status.
void Search::finish(bool exact_first) noexcept {
  if (best_violation > 0) {
    const std::uint32_t locked = hold_at_limits(c, best_q);
    r.iterations += newton(c, o, X, e_target, locked, best_q, best_err, best_settled, kPriority);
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

}  // namespace

ChainIkResult ChainIkSolver::solve(const Pose& X) noexcept {
  ChainIkResult r;
  r.q = previous_;
  if (validate_pose(X) != nullptr || X.p.norm() > 1e6) {
    r.status = IkStatus::kInvalidInput;
    return r;
  }
  Search s(chain_, options_, previous_, X, r);
  if (chain_.cls == ChainClass::kSeed && s.seed_closed_form()) {
    set_previous(r.q, s.exact_frames.X_WT, s.exact_frames.p_WE);
    return r;
  }
  if (!previous_pose_valid_) {
    previous_pose_ = chain_fk(chain_, previous_);
    previous_pose_valid_ = true;
  }
  if (s.track(previous_pose_)) {
    set_previous(r.q, s.exact_frames.X_WT, s.exact_frames.p_WE);
    return r;
  }
  ChainAngles quick{};
  const bool have_quick = (chain_.cls == ChainClass::kNearSeed || chain_.cls == ChainClass::kNoRoll) && s.quick_start(quick);
  if (!s.exact) s.starts(tail_, have_quick, quick);
  const bool exact_first = s.exact;  // then nothing below changes the best
  s.continuation(homotopy_);
  s.kicks();
  if (!std::isfinite(s.best_violation)) {
    r.status = IkStatus::kNotConverged;
    return r;
  }
  if (!s.exact && s.best_violation == 0.0) s.settle_unreachable();
  s.finish(exact_first);
  set_previous(r.q, s.exact_frames.X_WT, s.exact_frames.p_WE);
  return r;
}

SeedMap seed_map(const ArmChain& c, const Eigen::Matrix3d& R_WB) {
  const std::string who = std::string(to_string(c.side)) + " arm: ";
  const bool roles = c.elbow == 3 && (c.roll < 0 ? c.size() == 4 : c.roll == 4 && c.size() == 5);
  if (!roles) {
    throw std::invalid_argument(who + "the controller drives arms of the seed's roles (three shoulder joints, an elbow, at "
                                "most a forearm roll); this chain has " + std::to_string(c.size()) + " joints, the elbow at " +
                                std::to_string(c.elbow + 1) + (c.roll >= 0 ? ", a roll at " + std::to_string(c.roll + 1) : ""));
  }
  SeedMap m;
  m.params.side = c.side;
  m.params.upper_arm = c.upper_arm;
  m.params.forearm = c.forearm;
  if (!(c.upper_arm > 1e-6) || !(c.forearm > 1e-6)) throw std::invalid_argument(who + "the upper arm or the forearm has no length");
  m.X_WS.R = R_WB;
  m.X_WS.p = c.p_WC0;
  for (int k = 0; k < kTrackedDof; ++k) m.slot[k] = k < 4 ? k : c.roll;
  // the ideal arm's configuration at the chain's zero configuration: the elbow and the forearm
  // direction from the chain, the roll 0
  const ChainPose z = chain_fk(c, zero_configuration(c));
  const Vec3 u_S = R_WB.transpose() * (z.p_WE - c.p_WC0).normalized();
  const Vec3 f_S = R_WB.transpose() * (z.X_WT.R * c.f_T);
  Pose X;
  const Vec3 zc = -f_S;
  const Vec3 any = std::abs(zc.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 xc = any.cross(zc).normalized();
  X.R.col(0) = xc;
  X.R.col(1) = zc.cross(xc);
  X.R.col(2) = zc;
  X.p = m.params.upper_arm * u_S + m.params.forearm * f_S;
  const IkResult r = solve_ik(m.params, X, ArmAngles{});
  if (!r.ok()) throw std::invalid_argument(who + "the zero configuration has no ideal-arm counterpart");
  ArmAngles q = r.q;
  q[kForearmRoll] = 0.0;
  m.R_TsT = tracker_pose(m.params, q).R.transpose() * R_WB.transpose() * z.X_WT.R;
  return m;
}

Pose chain_tracker_target(const ArmChain& c, const SeedMap& m, const Pose& X_ST, double elbow_distance) noexcept {
  Pose X;
  X.R = m.X_WS.R * X_ST.R * m.R_TsT;
  Vec3 p_SE_S = X_ST.p + m.params.forearm * X_ST.R.col(2);
  const double n = p_SE_S.norm();
  if (elbow_distance > 0.0 && n > 1e-12) p_SE_S *= elbow_distance / n;
  X.p = m.X_WS.p + m.X_WS.R * p_SE_S - X.R * c.p_TE;
  return X;
}

ChainIkResult ChainIkSolver::solve_along(const Pose& X, const Eigen::Vector3d& p_WC, const Eigen::Vector3d& u) noexcept {
  ChainIkResult r;
  const ArmChain& c = chain_;
  const bool has_roll = c.size() > c.elbow + 1;
  ChainAngles q = previous_;
  Errors err;
  bool settled = false;
  r.iterations = newton(c, options_, X, p_WC, 0u, q, err, settled, kConverge, nullptr, nullptr, &u);
  r.starts = 1;
  if (!all_finite(c, q)) {
    r.q = previous_;
    r.status = IkStatus::kNotConverged;
    return r;
  }
  if (wrap_into_limits(c, q) > 0.0) {  // hold the joints beyond their limits there, solve with the rest
    const std::uint32_t locked = hold_at_limits(c, q);
    r.iterations += newton(c, options_, X, p_WC, locked, q, err, settled, kConverge, nullptr, nullptr, &u);
    hold_at_limits(c, q);
    r.clamped_mask = locked;
  }
  Frames f;
  frames(c, q, f);
  err = errors(c, f, X, on_ray(p_WC, u, f.p_WE));
  r.q = q;
  r.p_WE = f.p_WE;
  r.residual_elbow = err.elbow_norm;
  r.residual_direction = err.direction_norm;
  r.residual_roll = std::abs(err.roll);
  const bool reached = r.residual_elbow <= options_.reach_tolerance && r.residual_direction <= options_.reach_tolerance &&
                       (!has_roll || r.residual_roll <= options_.reach_tolerance);
  r.status = r.clamped_mask ? IkStatus::kClamped : reached ? IkStatus::kOk : IkStatus::kInconsistent;
  set_previous(q, f.X_WT, f.p_WE);
  return r;
}

ChainIkResult drive_chain(ChainIkSolver& ik, const SeedMap& m, const Pose& X_ST) noexcept {
  const ArmChain& c = ik.chain();
  if (!X_ST.R.allFinite() || !X_ST.p.allFinite()) {
    ChainIkResult bad;
    bad.q = ik.previous();
    bad.status = IkStatus::kInvalidInput;
    return bad;
  }
  // the elbow along the ideal arm's upper arm, at whatever distance the chain's own geometry
  // gives it; the forearm's direction and roll as the ideal arm's (warm: the previous solution)
  {
    const ChainAngles start = ik.previous();
    const Vec3 p_SE_S = X_ST.p + m.params.forearm * X_ST.R.col(2);
    if (p_SE_S.norm() > 1e-9) {
      const Vec3 u = m.X_WS.R * p_SE_S.normalized();
      const ChainIkResult r = ik.solve_along(chain_tracker_target(c, m, X_ST), m.X_WS.p, u);
      if (r.status == IkStatus::kOk || r.status == IkStatus::kClamped) return r;
    }
    ik.reset(start);
  }
  const double d0 = (chain_fk(c, ik.previous()).p_WE - m.X_WS.p).norm();
  const ChainAngles start = ik.previous();
  ChainIkResult r = ik.solve(chain_tracker_target(c, m, X_ST, d0));
  if (r.status == IkStatus::kInvalidInput) return r;
  const double d1 = (r.p_WE - m.X_WS.p).norm();
  if (std::abs(d1 - d0) > 1e-6) {
    ik.reset(start);
    const ChainIkResult r2 = ik.solve(chain_tracker_target(c, m, X_ST, d1));
    if (r2.status != IkStatus::kInvalidInput) r = r2;
  }
  return r;
}

Eigen::Vector3d seed_wrist(const ArmChain& c, const SeedMap& m, const ChainAngles& q) noexcept {
  const ChainPose f = chain_fk(c, q);
  const Vec3 p_W = f.p_WE + m.params.forearm * (f.X_WT.R * c.f_T);
  return m.X_WS.R.transpose() * (p_W - m.X_WS.p);
}

}  // namespace ulna
