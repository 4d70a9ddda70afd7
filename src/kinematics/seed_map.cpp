// Driving an arm chain with the seed's arm targets (include/ulna/arm_chain.hpp, SeedMap;
// docs/arm_chains.md, "The whole loop"): the map from the ideal arm's tracker pose to the
// chain's, and the controller's solve on it.
#include <cmath>
#include <stdexcept>
#include <string>

#include "ulna/arm_chain.hpp"

namespace ulna {
namespace {
using Vec3 = Eigen::Vector3d;
}  // namespace

SeedMap seed_map(const ArmChain& c, const Eigen::Matrix3d& R_WB) {
  const std::string who = std::string(to_string(c.side)) + " arm: ";
  const bool roles = c.elbow == 3 && (c.roll < 0 ? c.size() == 4 : c.roll == 4 && c.size() == 5);
  if (!roles) {
    throw std::invalid_argument(who +
                                "the controller drives arms of the seed's roles (three shoulder joints, an elbow, at "
                                "most a forearm roll); this chain has " +
                                std::to_string(c.size()) + " joints, the elbow at " + std::to_string(c.elbow + 1) +
                                (c.roll >= 0 ? ", a roll at " + std::to_string(c.roll + 1) : ""));
  }
  SeedMap m;
  m.params.side = c.side;
  m.params.upper_arm = c.upper_arm;
  m.params.forearm = c.forearm;
  if (!(c.upper_arm > 1e-6) || !(c.forearm > 1e-6)) {
    throw std::invalid_argument(who + "the upper arm or the forearm has no length");
  }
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
