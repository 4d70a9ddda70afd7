// A start strategy of the chain solve: solve_chain (src/kinematics/chain_solve.cpp) tries the
// six in their numbers' order; chain_search.hpp declares them.
// 5. The continuation from the ideal arm's branches, through the arms between, to this one.
#include "kinematics/chain_search.hpp"

namespace ulna::chain_internal {

/// Continuation from the ideal arm's branches, through the arms between, to this one.
void Search::continuation(const std::vector<ArmChain>& homotopy) noexcept {
  for (int branch = 0; branch < 4 && !exact && !homotopy.empty(); ++branch) {
    const ArmChain& ideal = homotopy[0];
    ChainAngles q;
    if (!closed_form(ideal, X.R * ideal.p_TE + X.p, X.R, branch, q)) continue;
    ChainIkOptions stage = o;
    stage.max_iterations = 6;
    for (std::size_t k = 1; k < homotopy.size(); ++k) {
      const ArmChain& h = homotopy[k];
      r.iterations += levenberg_marquardt({.chain = h, .options = stage, .X_WT = X, .p_WE = X.R * h.p_TE + X.p}, q).iterations;
    }
    const LmResult lm = levenberg_marquardt(problem(o), q);
    r.iterations += lm.iterations;
    ++r.starts;
    exact = consider(q, lm.err, lm.settled);
  }
}

}  // namespace ulna::chain_internal
