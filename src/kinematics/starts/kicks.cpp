// A start strategy of the chain solve: solve_chain (src/kinematics/chain_solve.cpp) tries the
// six in their numbers' order; chain_search.hpp declares them.
// 6. The kicks along the shoulder's and the straight elbow's singular families.
#include <cmath>

#include "kinematics/chain_search.hpp"

namespace ulna::chain_internal {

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
    const LmResult lm = levenberg_marquardt(problem(o), q);
    r.iterations += lm.iterations;
    ++r.starts;
    exact = consider(q, lm.err, lm.settled);
  }
}

}  // namespace ulna::chain_internal
