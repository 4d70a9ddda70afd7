// The solve's start strategies (chain_search.hpp), in the order ChainIkSolver::solve tries
// them: the seed's closed form, tracking from the previous solution, the quick first start, the
// closed-form starts, the continuation from the ideal arm, the kicks along singular families.
#include <algorithm>
#include <cmath>
#include <utility>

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
