// The seed's arm: forward kinematics and the elbow-first closed-form inverse.
// Derivation and the seed's errata: docs/kinematics.md.
#include "ulna/arm_kinematics.hpp"

#include "kinematics/fast_atan2.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ulna {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// M X M for M = diag(1, -1, 1): flips the sign of the four entries that mix y with x or z.
inline void mirror_in_place(Eigen::Matrix3d& R) noexcept {
  R(0, 1) = -R(0, 1);
  R(1, 0) = -R(1, 0);
  R(1, 2) = -R(1, 2);
  R(2, 1) = -R(2, 1);
}

inline void mirror_in_place(Pose& X) noexcept {
  mirror_in_place(X.R);
  X.p.y() = -X.p.y();
}

// For a periodic joint: the representative q + 2 pi k inside [lo, hi] nearest to `prev`;
// if none lies inside, the one whose clamped value is nearest to `prev` (so an arm at a limit
// holds it while the solution crosses the gap between the limits, instead of jumping to the
// other limit), then the one nearest to the interval.
inline double wrap_into(double q, double lo, double hi, double prev) noexcept {
  if (q >= lo && q <= hi && hi - lo <= kTwoPi) return q;  // the only representative inside
  double best = q;
  double best_score = 1e300;
  bool best_inside = false;
  for (int k = -2; k <= 2; ++k) {
    const double c = q + kTwoPi * k;
    const bool inside = c >= lo && c <= hi;
    const double score = inside ? std::abs(c - prev) : std::abs(std::clamp(c, lo, hi) - prev) + 1e-6 * std::max(lo - c, c - hi);
    if ((inside && !best_inside) || (inside == best_inside && score < best_score)) {
      best = c;
      best_score = score;
      best_inside = inside;
    }
  }
  return best;
}

inline bool is_periodic(int joint) noexcept { return joint == kShoulderPitch || joint == kShoulderYaw || joint == kForearmRoll; }

}  // namespace

JointLimits JointLimits::branch() noexcept {
  return {{-kPi, -kPi / 2, -kPi, -kPi, -kPi, -kPi}, {kPi, kPi / 2, kPi, 0.0, kPi, kPi}};
}

JointLimits JointLimits::human() noexcept {
  // flexion 175 deg / extension 50 deg; abduction 90 deg / adduction 46 deg;
  // shoulder yaw +-90 deg; elbow 0..150 deg; forearm roll from 160 deg of supination to
  // 29 deg of pronation beyond palm-down (q5 = 0 is palm down with the forearm forward);
  // wrist +-70 deg.
  return {{-3.05, -kPi / 2, -kPi / 2, -2.62, -2.80, -1.22}, {0.87, 0.80, kPi / 2, 0.0, 0.50, 1.22}};
}

std::string_view to_string(IkStatus s) noexcept {
  switch (s) {
    case IkStatus::kOk:
      return "ok";
    case IkStatus::kSingular:
      return "singular";
    case IkStatus::kClamped:
      return "clamped";
    case IkStatus::kInconsistent:
      return "inconsistent";
    case IkStatus::kInvalidInput:
      return "invalid";
    case IkStatus::kNotConverged:
      return "not_converged";
  }
  return "unknown";
}

Eigen::Matrix3d rot_x(double a) noexcept {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}

Eigen::Matrix3d rot_y(double a) noexcept {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}

Eigen::Matrix3d rot_z(double a) noexcept {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

const char* validate_pose(const Pose& X, double orthonormal_tol) noexcept {
  if (!X.p.allFinite()) return "position is not finite";
  if (!X.R.allFinite()) return "rotation is not finite";
  // R^T R = I entry by entry (upper triangle), then det = c0 . (c1 x c2) > 0.
  const auto c0 = X.R.col(0), c1 = X.R.col(1), c2 = X.R.col(2);
  const double err =
      std::max({std::abs(c0.squaredNorm() - 1.0), std::abs(c1.squaredNorm() - 1.0), std::abs(c2.squaredNorm() - 1.0),
                std::abs(c0.dot(c1)), std::abs(c0.dot(c2)), std::abs(c1.dot(c2))});
  if (!(err <= orthonormal_tol)) return "rotation is not orthonormal";
  if (!(c0.dot(c1.cross(c2)) > 0.0)) return "rotation is a reflection (det < 0)";
  return nullptr;
}

double rotation_distance(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) noexcept {
  const Eigen::Matrix3d D = R_a.transpose() * R_b;
  const Eigen::Vector3d w(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1));
  return std::atan2(0.5 * w.norm(), 0.5 * (D.trace() - 1.0));
}

ArmFrames forward_kinematics(const ArmParams& arm, const ArmAngles& q) noexcept {
  ArmFrames f;
  const Eigen::Vector3d down(0.0, 0.0, -1.0);
  f.shoulder_pitch.R = rot_y(q[kShoulderPitch]);
  f.shoulder_roll.R = f.shoulder_pitch.R * rot_x(q[kShoulderRoll]);
  f.upper_arm.R = f.shoulder_roll.R * rot_z(q[kShoulderYaw]);
  f.elbow.R = f.upper_arm.R * rot_y(q[kElbow]);
  f.elbow.p = arm.upper_arm * (f.shoulder_roll.R * down);
  f.forearm.R = f.elbow.R * rot_z(q[kForearmRoll]);
  f.forearm.p = f.elbow.p;
  f.tracker.R = f.forearm.R;
  f.tracker.p = f.elbow.p + arm.forearm * (f.elbow.R * down);
  f.hand.R = f.forearm.R * rot_y(q[kWristPitch]);
  f.hand.p = f.tracker.p;
  if (arm.side == Side::kLeft) {
    for (Pose* X : {&f.shoulder_pitch, &f.shoulder_roll, &f.upper_arm, &f.elbow, &f.forearm, &f.tracker, &f.hand}) {
      mirror_in_place(*X);
    }
  }
  return f;
}

Pose tracker_pose(const ArmParams& arm, const ArmAngles& q) noexcept { return forward_kinematics(arm, q).tracker; }

Eigen::Vector3d elbow_position(const ArmParams& arm, const ArmAngles& q) noexcept {
  const double s1 = std::sin(q[kShoulderPitch]), c1 = std::cos(q[kShoulderPitch]);
  const double s2 = std::sin(q[kShoulderRoll]), c2 = std::cos(q[kShoulderRoll]);
  const double y = arm.upper_arm * s2;
  return {-arm.upper_arm * s1 * c2, arm.side == Side::kRight ? y : -y, -arm.upper_arm * c1 * c2};
}

namespace {

/// Shoulder pitch and roll (q1, q2) with their sines and cosines.
struct ShoulderAngles {
  double q1, q2, s1, c1, s2, c2;
};

// 2. Shoulder pitch and roll from the elbow direction u = elbow / |elbow| =
//    (-S1 C2, S2, -C1 C2). The two square roots are independent (short dependency chain).
inline ShoulderAngles shoulder_angles(const Eigen::Vector3d& elbow, double n, double eps, const ArmAngles& previous,
                                      IkResult& r) noexcept {
  ShoulderAngles a;
  const bool have_direction = n > 1e-12;
  const double hxz = std::sqrt(elbow.x() * elbow.x() + elbow.z() * elbow.z());  // |elbow| cos q2
  const double horiz = have_direction ? hxz / n : 0.0;                          // cos q2
  if (!have_direction || horiz < eps) {
    // Elbow along +-Y (or no direction at all): q1 is free; keep the previous one.
    r.flags |= kFlagSingularShoulder;
    a.q1 = previous[kShoulderPitch];
    a.q2 = have_direction ? detail::atan2_fast(elbow.y(), hxz) : previous[kShoulderRoll];
    a.s1 = std::sin(a.q1);
    a.c1 = std::cos(a.q1);
    a.s2 = std::sin(a.q2);
    a.c2 = std::cos(a.q2);
  } else {
    const double inv_h = 1.0 / hxz, inv_n = 1.0 / n;
    a.s1 = -elbow.x() * inv_h;
    a.c1 = -elbow.z() * inv_h;
    a.s2 = elbow.y() * inv_n;
    a.c2 = horiz;
    a.q1 = detail::atan2_fast(a.s1, a.c1);
    a.q2 = detail::atan2_fast(elbow.y(), hxz);
  }
  r.cos_shoulder = a.c2;
  return a;
}

// 3. Rrel = (Ry(q1) Rx(q2))^T R = Rz(q3) Ry(q4) Rz(q5), with the columns of
//    Ry(q1) Rx(q2): a0 = (c1, 0, -s1), a1 = (s1 s2, c2, c1 s2), a2 = (s1 c2, -s2, c1 c2).
//    Rrel(i, j) = a_i . R.col(j); only the seven entries used below are formed.
// 4. Z-Y-Z decomposition on the branch q4 in [-pi, 0] (sin q4 <= 0):
//    Rrel = [[. , . , c3 s4], [. , . , s3 s4], [-s4 c5, s4 s5, c4]].
//    q3 comes from the third column; q4 and q5 then from Rz(-q3) Rrel = Ry(q4) Rz(q5),
//    so that near the straight elbow any error in q3 is taken up by q5 and the product
//    stays exact.
//    q5 = atan2(b10, b11) is invariant to a common positive scale of (c3, s3), so off the
//    singularity (c3, s3) = -(r02, r12) = (c3, s3) |sin q4| needs no division.
// Writes q3, q4, q5 into q.
inline void upper_arm_and_forearm_angles(const Eigen::Matrix3d& R, const ShoulderAngles& a, double eps, const ArmAngles& previous,
                                         ArmAngles& q, IkResult& r) noexcept {
  const double s1 = a.s1, c1 = a.c1, s2 = a.s2, c2 = a.c2;
  const Eigen::Vector3d a0(c1, 0.0, -s1), a1(s1 * s2, c2, c1 * s2), a2(s1 * c2, -s2, c1 * c2);
  const auto R0 = R.col(0), R1 = R.col(1), R2 = R.col(2);
  const double r00 = a0.dot(R0), r01 = a0.dot(R1), r02 = a0.dot(R2);
  const double r10 = a1.dot(R0), r11 = a1.dot(R1), r12 = a1.dot(R2);
  const double r22 = a2.dot(R2);
  double q3, q4, c3, s3;
  const double s = std::sqrt(r02 * r02 + r12 * r12);  // |sin q4|
  r.sin_elbow = s;
  if (s >= eps) {
    c3 = -r02;
    s3 = -r12;
    q3 = detail::atan2_fast(s3, c3);
    q4 = detail::atan2_fast(-s, r22);
  } else {
    // Straight (or fully folded) elbow: only q3 + q5 (or q5 - q3) is defined. Keep q3
    // from the previous solve and put the rest into q4, q5.
    r.flags |= kFlagSingularElbow;
    q3 = previous[kShoulderYaw];
    c3 = std::cos(q3);
    s3 = std::sin(q3);
    q4 = -std::abs(detail::atan2_fast(c3 * r02 + s3 * r12, r22));  // sin q4 = (Rz(-q3) Rrel)(0, 2)
  }
  const double q5 = detail::atan2_fast(-s3 * r00 + c3 * r10,   // sin q5 (times |sin q4|)
                                       -s3 * r01 + c3 * r11);  // cos q5 (times |sin q4|)
  q[kShoulderYaw] = q3;
  q[kElbow] = q4;
  q[kForearmRoll] = q5;
}

// 5. Representatives and joint limits.
inline void apply_limits(const ArmParams& arm, const ArmAngles& previous, ArmAngles& q, IkResult& r) noexcept {
  for (int i = 0; i < kTrackedDof; ++i) {
    const double lo = arm.limits.lower[i], hi = arm.limits.upper[i];
    if (is_periodic(i)) q[i] = wrap_into(q[i], lo, hi, previous[i]);
    if (q[i] < lo || q[i] > hi) {
      q[i] = std::clamp(q[i], lo, hi);
      r.clamped_mask |= static_cast<std::uint8_t>(1u << i);
    }
  }
  if (r.clamped_mask != 0) r.flags |= kFlagClamped;
}

inline IkStatus status_of(std::uint8_t flags) noexcept {
  if (flags & kFlagInconsistent) return IkStatus::kInconsistent;
  if (flags & kFlagClamped) return IkStatus::kClamped;
  if (flags & (kFlagSingularElbow | kFlagSingularShoulder)) return IkStatus::kSingular;
  return IkStatus::kOk;
}

}  // namespace

IkResult solve_ik(const ArmParams& arm, const Pose& X_ST, const ArmAngles& previous) noexcept {
  IkResult r;
  r.q = previous;
  if (validate_pose(X_ST) != nullptr || !(arm.upper_arm > 0.0) || !(arm.forearm > 0.0)) {
    r.status = IkStatus::kInvalidInput;
    r.flags = kFlagInvalid;
    return r;
  }
  const double e1 = arm.upper_arm;
  const double eps = arm.singular_tolerance;

  // Work in the right arm's coordinates: IK_left(p, R) = IK_right(M p, M R M).
  Pose X = X_ST;
  if (arm.side == Side::kLeft) mirror_in_place(X);

  // 1. The elbow first (seed eq. 3): from the tracker origin back along its z axis.
  const Eigen::Vector3d elbow = X.p + arm.forearm * X.R.col(2);
  const double n = elbow.norm();
  if (!std::isfinite(n)) {  // a position so far out that its norm overflows (1e200 m): nothing to solve
    r.status = IkStatus::kInvalidInput;
    r.flags = kFlagInvalid;
    return r;
  }
  r.residual = n - e1;
  if (std::abs(r.residual) > arm.length_tolerance) r.flags |= kFlagInconsistent;

  // 2. to 4. the shoulder's angles, then the upper arm's and the forearm's.
  const ShoulderAngles shoulder = shoulder_angles(elbow, n, eps, previous, r);
  ArmAngles q = previous;
  q[kShoulderPitch] = shoulder.q1;
  q[kShoulderRoll] = shoulder.q2;
  upper_arm_and_forearm_angles(X.R, shoulder, eps, previous, q, r);

  // 5. Representatives and joint limits.
  apply_limits(arm, previous, q, r);
  r.q = q;

  // The elbow the returned angles put the arm's elbow at.
  if ((r.clamped_mask & 0b11u) != 0 || !(n > 1e-12)) {
    r.p_SE_S = elbow_position(ArmParams{e1, arm.forearm, Side::kRight}, q);
  } else {
    r.p_SE_S = (e1 / n) * elbow;
  }
  if (arm.side == Side::kLeft) r.p_SE_S.y() = -r.p_SE_S.y();
  r.status = status_of(r.flags);
  return r;
}

}  // namespace ulna
