// The nearest ideal arm's closed form on a chain's own axes (chain_internal.hpp): the seed
// class's solution, and the starts of the other classes' solves (docs/arm_chains.md).
#include <cmath>

#include "kinematics/chain_internal.hpp"

namespace ulna::chain_internal {
template <bool Exact>
void closed_form_all(const ArmChain& c, const Vec3& e_target, const Mat3& R_target, ChainAngles out[4], bool ok[4],
                     const ChainAngles* nearest) noexcept {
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
  const ChainAngles zero = zero_angles(c);
  int only = -1;
  if (nearest && n12 == 2) {  // the shoulder's solution nearest `nearest`, outside the limits last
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

template void closed_form_all<true>(const ArmChain&, const Vec3&, const Mat3&, ChainAngles[4], bool[4],
                                    const ChainAngles*) noexcept;
template void closed_form_all<false>(const ArmChain&, const Vec3&, const Mat3&, ChainAngles[4], bool[4],
                                     const ChainAngles*) noexcept;

bool closed_form(const ArmChain& c, const Vec3& e_target, const Mat3& R_target, int branch, ChainAngles& q) noexcept {
  if (c.elbow != 3 || (c.size() != 4 && c.size() != 5)) return false;
  ChainAngles all[4];
  bool ok[4];
  closed_form_all<false>(c, e_target, R_target, all, ok);
  if (!ok[branch]) return false;
  q = all[branch];
  return true;
}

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

}  // namespace ulna::chain_internal
