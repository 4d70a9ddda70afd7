// The arm chain's internals shared by its translation units (include/ulna/arm_chain.hpp is the
// interface): the forward kinematics' frames, the errors of a pose against a target, the joint
// limits, and the closed forms' and the frames' derivation declared for the files that hold
// them. The functions the solve calls in its loops are inline here, so that every file's hot
// path keeps them inlined as when the chain was one file.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "kinematics/fast_atan2.hpp"
#include "kinematics/fast_sincos.hpp"
#include "kinematics/screw_geometry.hpp"
#include "ulna/arm_chain.hpp"

namespace ulna::chain_internal {

inline constexpr int N = kMaxChainJoints;
inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2 * std::numbers::pi;

using QVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, N, 1>;

// ---------------------------------------------------------------------------------------
// The forward kinematics (chain_frames.cpp derives the parameters, in ArmChain::classify)
// ---------------------------------------------------------------------------------------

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

inline void frames(const ArmChain& c, const ChainAngles& q, Frames& f) noexcept {
  if (c.dh_any_general) {
    frames_of<true>(c, q, f);
  } else {
    frames_of<false>(c, q, f);
  }
}

/// Derives ArmChain's Denavit-Hartenberg frames (X_W0, X_last, dh_*) from its joints and X_WT0
/// (chain_frames.cpp; ArmChain::classify calls it).
void derive_dh_frames(ArmChain& c);

// ---------------------------------------------------------------------------------------
// The errors of a pose against a target
// ---------------------------------------------------------------------------------------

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

/// atan2(y, x) for x > 0, y >= 0; the series where y << x (the residuals the solver drives to 0).
inline double angle_of(double y, double x) noexcept {
  if (x > 0.0 && std::abs(y) <= 1e-4 * x) {
    const double z = y / x, zz = z * z;
    return z * (1.0 - zz * (1.0 / 3.0 - zz * 0.2));  // error below z^7 / 7 < 1.5e-29
  }
  return detail::atan2_fast(y, x);
}

/// The errors of the chain at tracker pose X_WT (its elbow at p_WE) against the target t.
inline Errors errors(const ArmChain& c, const Pose& X_WT, const Vec3& p_WE, const Target& t, const Vec3& e_target) noexcept {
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

inline Errors errors(const ArmChain& c, const Frames& f, const Pose& X, const Vec3& e_target) noexcept {
  return errors(c, f.X_WT, f.p_WE, Target(c, X), e_target);
}

/// The point of the ray from o along unit u nearest p.
inline Vec3 on_ray(const Vec3& o, const Vec3& u, const Vec3& p) noexcept { return o + u * std::max(u.dot(p - o), 0.0); }

// ---------------------------------------------------------------------------------------
// Joint values and limits
// ---------------------------------------------------------------------------------------

/// Wraps q[i] into its limits by whole turns where it can; returns the total violation [rad].
inline double wrap_into_limits(const ArmChain& c, ChainAngles& q) noexcept {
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
inline std::uint32_t hold_at_limits(const ArmChain& c, ChainAngles& q) noexcept {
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

inline bool all_finite(const ArmChain& c, const ChainAngles& q) noexcept {
  for (int i = 0; i < c.size(); ++i) {
    if (!std::isfinite(q[i])) return false;
  }
  return true;
}

/// The zero configuration (zero_configuration), inline for the solve's loops.
inline ChainAngles zero_angles(const ArmChain& c) noexcept {
  ChainAngles q{};
  for (int i = 0; i < c.size(); ++i) q[i] = c.joints[static_cast<std::size_t>(i)].q0;
  return q;
}

/// The L1 distance of two configurations [rad].
inline double distance(const ArmChain& c, const ChainAngles& a, const ChainAngles& b) noexcept {
  double d = 0;
  for (int i = 0; i < c.size(); ++i) d += std::abs(a[i] - b[i]);
  return d;
}

// ---------------------------------------------------------------------------------------
// The nearest ideal arm's closed form, for starts and the seed class (chain_closed_form.cpp)
// ---------------------------------------------------------------------------------------

/// The nearest ideal arm's closed form (three shoulder joints, then the elbow, then a roll or
/// nothing), every branch: the elbow point placed by the first two shoulder joints about the
/// shoulder centre, the forearm oriented by the next two (and the roll). out[b] for branch b
/// (bit 0: the shoulder's solution, bit 1: the elbow's); ok[b] false where it does not exist.
/// Exact: to rounding (a seed-class chain's solution); otherwise the angles to 1e-5 rad, for
/// starts (a near-class chain's offsets put them centimetres off; the solver does the rest).
/// With `nearest`, only the shoulder solution nearest it (q1, q2 inside the limits first) gets
/// its elbow branches: half the work, for the first start of a cold solve.
template <bool Exact>
void closed_form_all(const ArmChain& c, const Vec3& e_target, const Mat3& R_target, ChainAngles out[4], bool ok[4],
                     const ChainAngles* nearest = nullptr) noexcept;
extern template void closed_form_all<true>(const ArmChain&, const Vec3&, const Mat3&, ChainAngles[4], bool[4],
                                           const ChainAngles*) noexcept;
extern template void closed_form_all<false>(const ArmChain&, const Vec3&, const Mat3&, ChainAngles[4], bool[4],
                                            const ChainAngles*) noexcept;

/// One branch of closed_form_all (not exact), as a start; false where the chain has not the
/// ideal arm's roles or the branch does not exist.
bool closed_form(const ArmChain& c, const Vec3& e_target, const Mat3& R_target, int branch, ChainAngles& q) noexcept;

/// Closed-form starts (not exact) for the tracker pose X, one per branch (up to four); returns the count.
int closed_form_starts(const ArmChain& c, const Pose& X, ChainAngles out[4]) noexcept;

}  // namespace ulna::chain_internal
