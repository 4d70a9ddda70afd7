// An arm chain's forward kinematics: its modified Denavit-Hartenberg frames, derived once from
// the joints' axes and points (in ArmChain::classify), and the kinematics on them
// (docs/arm_chains.md).
#include <Eigen/Geometry>

#include <cmath>

#include "kinematics/chain_internal.hpp"

namespace ulna {
namespace chain_internal {
namespace {

/// v made square to z and unit (a frame's x axis); any square direction when v is along z.
Vec3 across(const Vec3& z, const Vec3& v) {
  const Vec3 w = v - z * z.dot(v);
  return w.norm() > 1e-9 ? Vec3(w.normalized()) : Vec3(z.unitOrthogonal());
}

/// Joint i's frame: its x axis x[i] and origin o[i] on its axis, and its parameters (dh_a,
/// dh_cos_alpha, dh_sin_alpha, dh_general of joint i; dh_phi of joint i and dh_d of the joint
/// before), from `arrival`, where the previous normal meets this axis. Returns where the next
/// joint's origin search starts.
Vec3 dh_joint(ArmChain& c, int i, const Vec3& arrival, std::array<Vec3, N>& x, std::array<Vec3, N>& o) {
  const int n = c.size();
  const std::size_t k = static_cast<std::size_t>(i);
  const Vec3& z = c.joints[k].axis;
  if (i + 1 < n) {
    const Vec3& z1 = c.joints[k + 1].axis;
    const Vec3& p1 = c.joints[k + 1].point;
    const Vec3 cr = z.cross(z1);
    // the common normal where the axes are well apart in direction (more than 0.57 degrees:
    // its feet within 100 times the axes' distance, the kinematics within 1e-12 m of the
    // product of exponentials, tested); parallel to rounding: the normal through where the
    // previous one arrived; in between (ill-conditioned feet): a whole transform (dh_L)
    c.dh_general[k] = cr.norm() <= 1e-2 && cr.norm() > 1e-12;
    c.dh_any_general = c.dh_any_general || c.dh_general[k];
    if (cr.norm() > 1e-2) {
      o[k] = closest_on_first(arrival, z, p1, z1, nullptr);
      x[k] = cr.normalized();
    } else {  // parallel, or nearly
      o[k] = arrival;
      const Vec3 r = (p1 - arrival) - z * z.dot(p1 - arrival);
      x[k] = r.norm() > 1e-12 ? Vec3(r.normalized()) : across(z, i > 0 ? x[k - 1] : Vec3(z.unitOrthogonal()));
    }
    c.dh_a[k] = (p1 - o[k]).dot(x[k]);
    const double alpha = std::atan2(cr.dot(x[k]), z.dot(z1));
    c.dh_cos_alpha[k] = std::cos(alpha);
    c.dh_sin_alpha[k] = std::sin(alpha);
  } else {  // the last: the previous normal's arrival and direction
    o[k] = arrival;
    x[k] = across(z, i > 0 ? x[k - 1] : Vec3(z.unitOrthogonal()));
    c.dh_a[k] = 0.0;
    c.dh_cos_alpha[k] = 1.0;
    c.dh_sin_alpha[k] = 0.0;
  }
  if (i > 0 && !c.dh_general[k - 1]) {  // from the arrival frame (x[i-1], z) to this joint's frame
    c.dh_d[k - 1] = (o[k] - arrival).dot(z);
    c.dh_phi[k] = std::atan2(x[k - 1].cross(x[k]).dot(z), x[k - 1].dot(x[k]));
  } else {
    c.dh_phi[k] = 0.0;  // joint 0, or after a whole transform (which lands on this frame)
  }
  c.dh_d[k] = 0.0;
  if (i + 1 >= n) return arrival;
  const Vec3& z1 = c.joints[k + 1].axis;
  const Vec3& p1 = c.joints[k + 1].point;
  // where the next frame's origin search starts: on the next axis (nearly parallel: the foot
  // of the perpendicular from o, which is well-conditioned)
  return c.dh_general[k] ? Vec3(p1 + z1 * z1.dot(o[k] - p1)) : Vec3(o[k] + c.dh_a[k] * x[k]);
}

/// Joint i's frame in W: x along x[i], z along its axis, the origin at o[i].
Pose dh_frame(const ArmChain& c, const std::array<Vec3, N>& x, const std::array<Vec3, N>& o, int i) {
  const std::size_t k = static_cast<std::size_t>(i);
  Pose F;
  F.R.col(0) = x[k];
  F.R.col(1) = c.joints[k].axis.cross(x[k]);
  F.R.col(2) = c.joints[k].axis;
  F.p = o[k];
  return F;
}

}  // namespace

// Joint i's x along the common normal to joint i+1's axis (through where the previous normal
// arrived, for parallel axes), its origin where that normal leaves the axis.
void derive_dh_frames(ArmChain& c) {
  const int n = c.size();
  c.dh_any_general = false;
  c.dh_general.fill(false);
  std::array<Vec3, kMaxChainJoints> x, o;
  Vec3 arrival = c.joints[0].point;  // where the previous normal meets this axis
  for (int i = 0; i < n; ++i) arrival = dh_joint(c, i, arrival, x, o);
  c.X_W0 = dh_frame(c, x, o, 0);
  for (int i = 0; i + 1 < n; ++i) {  // the whole transforms, frame i+1 in frame i
    const std::size_t k = static_cast<std::size_t>(i);
    if (!c.dh_general[k]) continue;
    const Pose a = dh_frame(c, x, o, i), b = dh_frame(c, x, o, i + 1);
    c.dh_L[k].R = a.R.transpose() * b.R;
    c.dh_L[k].p = a.R.transpose() * (b.p - a.p);
  }
  const Pose F_last = dh_frame(c, x, o, n - 1);
  c.X_last.R = F_last.R.transpose() * c.X_WT0.R;
  c.X_last.p = F_last.R.transpose() * (c.X_WT0.p - F_last.p);
}

}  // namespace chain_internal

ChainAngles zero_configuration(const ArmChain& c) noexcept { return chain_internal::zero_angles(c); }

ChainPose chain_fk(const ArmChain& c, const ChainAngles& q) noexcept {
  chain_internal::Frames f;
  chain_internal::frames(c, q, f);
  return {f.X_WT, f.p_WE};
}

}  // namespace ulna
