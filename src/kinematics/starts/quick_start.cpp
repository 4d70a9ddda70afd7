// A start strategy of the chain solve: solve_chain (src/kinematics/chain_solve.cpp) tries the
// six in their numbers' order; chain_search.hpp declares them.
// 3. The quick start: the shoulder's closed form nearest the previous solution.
#include "kinematics/chain_search.hpp"

namespace ulna::chain_internal {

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

}  // namespace ulna::chain_internal
