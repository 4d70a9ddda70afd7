// A start strategy of the chain solve: solve_chain (src/kinematics/chain_solve.cpp) tries the
// six in their numbers' order; chain_search.hpp declares them.
// 4. The closed-form starts of the nearest ideal arm (the clavicle's tail's too), the previous
// solution, the zero configuration, nearest first.
#include <utility>

#include "kinematics/chain_search.hpp"

namespace ulna::chain_internal {

/// For a clavicle: the joints before the last three shoulder joints held (at the previous
/// solution, at zero), the tail's closed form. Appends to `starts` (at most 12); returns the count.
int Search::tail_starts(const ArmChain& t, ChainAngles starts[15], int ns) const noexcept {
  const int k = c.elbow - 3;
  const ChainAngles helds[2] = {previous, zero_angles(c)};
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
  s[ns++] = zero_angles(c);
  for (int i = 0; i < ns && !exact; ++i) {
    if (have_quick && s[i] == quick) continue;  // tried first
    try_start(s[i], &exact_frames);
  }
}

}  // namespace ulna::chain_internal
