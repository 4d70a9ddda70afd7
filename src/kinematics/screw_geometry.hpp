// The screw geometry the arm chains are built and solved with: rotations about an axis, the
// Paden-Kahan subproblems 1 and 2, and the nearest points of lines (docs/arm_chains.md).
// Header-only: the closed forms call them in their inner loops, where they must inline.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

#include "kinematics/fast_atan2.hpp"
#include "kinematics/fast_sincos.hpp"

namespace ulna::chain_internal {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Rotation by angle a about the unit axis w (Rodrigues).
inline Mat3 rotation(const Vec3& w, double a) noexcept {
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
/// rounding (a solution); otherwise to 1e-5 rad (a Levenberg-Marquardt start).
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
inline Vec3 closest_on_first(const Vec3& p1, const Vec3& w1, const Vec3& p2, const Vec3& w2, double* distance) noexcept {
  const Vec3 r = p1 - p2;
  const double b = w1.dot(w2), d = w1.dot(r), e = w2.dot(r), den = 1.0 - b * b;
  Vec3 on1 = p1;
  if (den > 1e-14) on1 = p1 + w1 * ((b * e - d) / den);
  const Vec3 on2 = p2 + w2 * w2.dot(on1 - p2);
  if (distance) *distance = (on1 - on2).norm();
  return on1;
}

/// The distance of the point x from the line (p, w), w unit.
inline double distance_to_line(const Vec3& x, const Vec3& p, const Vec3& w) noexcept {
  const Vec3 r = x - p;
  return (r - w * w.dot(r)).norm();
}

}  // namespace ulna::chain_internal
