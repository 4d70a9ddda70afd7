// A start strategy of the chain solve: solve_chain (src/kinematics/chain_solve.cpp) tries the
// six in their numbers' order; chain_search.hpp declares them.
// 1. The seed's class: its closed form, exact on the branch nearest the previous solution.
#include <cmath>

#include "kinematics/chain_search.hpp"

namespace ulna::chain_internal {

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

}  // namespace ulna::chain_internal
