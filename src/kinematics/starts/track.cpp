// A start strategy of the chain solve: solve_chain (src/kinematics/chain_solve.cpp) tries the
// six in their numbers' order; chain_search.hpp declares them.
// 2. Tracking: a few Levenberg-Marquardt steps from the previous solution, when it is near.
#include <cmath>

#include "kinematics/chain_search.hpp"

namespace ulna::chain_internal {

/// Tracking: when the previous solution is near, a few Levenberg-Marquardt steps from it.
bool Search::track(const ChainPose& previous_pose) noexcept {
  const Errors near = errors(c, previous_pose.X_WT, previous_pose.p_WE, Target(c, X), e_target);
  if (!(near.elbow_norm < 0.05 && near.direction_norm < 0.3 && std::abs(near.roll) < 0.5)) return false;
  ChainAngles q = previous;
  ChainIkOptions warm = o;
  warm.max_iterations = 3;
  Frames& fp = exact_frames;  // (a later start overwrites them before they are read)
  frames(c, previous, fp);
  const LmResult lm = levenberg_marquardt(problem(warm), q, &fp, &fp);
  r.iterations += lm.iterations;
  ++r.starts;
  ChainAngles wrapped = q;
  if (wrap_into_limits(c, wrapped) != 0.0 || !reaches(lm.err)) return false;
  take(wrapped, fp.p_WE, lm.err);  // whole turns of a joint do not move the arm
  return true;
}

}  // namespace ulna::chain_internal
