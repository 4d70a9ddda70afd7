// The elbow-first inverse of an arm chain (docs/arm_chains.md): the ChainModel's set-up (the
// arms between the nearest ideal arm and this one, the clavicle's tail), solve_chain() as its
// start strategies in order (src/kinematics/starts/, a file each), and solve_chain_along().
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kinematics/chain_search.hpp"

namespace ulna {

using chain_internal::all_finite;
using chain_internal::Errors;
using chain_internal::errors;
using chain_internal::Frames;
using chain_internal::frames;
using chain_internal::hold_at_limits;
using chain_internal::levenberg_marquardt;
using chain_internal::LmProblem;
using chain_internal::LmResult;
using chain_internal::on_ray;
using chain_internal::Search;
using chain_internal::Vec3;
using chain_internal::wrap_into_limits;

namespace {

/// The arm `s` of the way from the nearest ideal arm (s = 0: the shoulder axes through the
/// shoulder centre, the elbow and the roll through the elbow point moved onto the last shoulder
/// axis) to `real` (s = 1).
ArmChain between(const ArmChain& real, double s) {
  ArmChain c = real;
  const Vec3 e_real = real.X_WT0.R * real.p_TE + real.X_WT0.p;
  const ChainJoint& last = real.joints[static_cast<std::size_t>(real.elbow - 1)];
  const Vec3 e_ideal = real.p_WC0 + last.axis * last.axis.dot(e_real - real.p_WC0);
  const Vec3 d = e_ideal - e_real;
  for (int i = 0; i < real.elbow; ++i) c.joints[static_cast<std::size_t>(i)].point = real.p_WC0;
  for (int i = real.elbow; i < real.size(); ++i) c.joints[static_cast<std::size_t>(i)].point = e_ideal;
  c.X_WT0.p = real.X_WT0.p + d;
  for (int i = 0; i < real.size(); ++i) {
    auto& p = c.joints[static_cast<std::size_t>(i)].point;
    p = (1 - s) * p + s * real.joints[static_cast<std::size_t>(i)].point;
  }
  c.X_WT0.p = (1 - s) * c.X_WT0.p + s * real.X_WT0.p;
  const Vec3 wrist_real = e_real + real.X_WT0.R * real.f_T * std::max(real.forearm, 1e-3);
  c.classify(wrist_real + (1 - s) * d);
  return c;
}

}  // namespace

ChainModel::ChainModel(const ArmChain& c, const ChainIkOptions& o) : chain(c), options(o) {
  if (chain.size() < 1 || chain.size() > kMaxChainJoints || chain.elbow < 0) {
    throw std::invalid_argument("ChainModel: the chain is not classified (ArmChain::classify)");
  }
  if ((chain.cls == ChainClass::kNearSeed || chain.cls == ChainClass::kNoRoll) && chain.elbow == 3) {
    for (double s : {0.0, 0.2, 0.4, 0.6, 0.8}) homotopy.push_back(between(chain, s));
  }
  if (chain.elbow > 3 && chain.size() - chain.elbow <= 2) {
    ArmChain t = chain;
    const int k = chain.elbow - 3;
    t.joints.erase(t.joints.begin(), t.joints.begin() + k);
    t.elbow = 3;
    t.roll = chain.roll >= 0 ? chain.roll - k : -1;
    const Vec3 e = chain.X_WT0.R * chain.p_TE + chain.X_WT0.p;
    try {
      t.classify(e + chain.X_WT0.R * chain.f_T * std::max(chain.forearm, 1e-3));
      tail.push_back(t);
    } catch (const std::invalid_argument&) {  // the last three shoulder joints do not make a shoulder: no such starts
    }
  }
}

// The strategies in the order they are tried; the first whose start reaches the pose within
// the limits ends the solve, what none reaches is settled (chain_settle.cpp).
ChainIkResult solve_chain(const ChainModel& m, ChainData& d, const Pose& X) noexcept {
  const ArmChain& chain = m.chain;
  ChainIkResult r;
  r.q = d.previous;
  if (validate_pose(X) != nullptr || X.p.norm() > 1e6) {
    r.status = IkStatus::kInvalidInput;
    return r;
  }
  Search s(chain, m.options, d.previous, X, r);
  // 1. the seed's class: its closed form
  if (chain.cls == ChainClass::kSeed && s.seed_closed_form()) {
    d.set_previous(r.q, s.exact_frames.X_WT, s.exact_frames.p_WE);
    return r;
  }
  // 2. tracking: a few steps from the previous solution, when it is near
  if (!d.previous_pose_valid) {
    d.previous_pose = chain_fk(chain, d.previous);
    d.previous_pose_valid = true;
  }
  if (s.track(d.previous_pose)) {
    d.set_previous(r.q, s.exact_frames.X_WT, s.exact_frames.p_WE);
    return r;
  }
  // 3. the quick start; 4. the closed-form starts, the previous solution, the zero configuration
  ChainAngles quick{};
  const bool have_quick = (chain.cls == ChainClass::kNearSeed || chain.cls == ChainClass::kNoRoll) && s.quick_start(quick);
  if (!s.exact) s.starts(m.tail, have_quick, quick);
  const bool exact_first = s.exact;  // then nothing below changes the best
  // 5. the continuation from the ideal arm; 6. the kicks along the singular families
  s.continuation(m.homotopy);
  s.kicks();
  if (!std::isfinite(s.best_violation)) {
    r.status = IkStatus::kNotConverged;
    return r;
  }
  if (!s.exact && s.best_violation == 0.0) s.settle_unreachable();
  s.finish(exact_first);
  d.set_previous(r.q, s.exact_frames.X_WT, s.exact_frames.p_WE);
  return r;
}

ChainIkResult solve_chain_along(const ChainModel& m, ChainData& d, const Pose& X, const Eigen::Vector3d& p_WC,
                                const Eigen::Vector3d& u) noexcept {
  ChainIkResult r;
  const ArmChain& c = m.chain;
  const bool has_roll = c.size() > c.elbow + 1;
  ChainAngles q = d.previous;
  const LmProblem free_elbow{.chain = c, .options = m.options, .X_WT = X, .p_WE = p_WC, .ray = &u};
  const LmResult lm = levenberg_marquardt(free_elbow, q);
  r.iterations = lm.iterations;
  r.starts = 1;
  if (!all_finite(c, q)) {
    r.q = d.previous;
    r.status = IkStatus::kNotConverged;
    return r;
  }
  if (wrap_into_limits(c, q) > 0.0) {  // hold the joints beyond their limits there, solve with the rest
    const std::uint32_t locked = hold_at_limits(c, q);
    LmProblem held = free_elbow;
    held.locked = locked;
    r.iterations += levenberg_marquardt(held, q).iterations;
    hold_at_limits(c, q);
    r.clamped_mask = locked;
  }
  Frames f;
  frames(c, q, f);
  const Errors err = errors(c, f, X, on_ray(p_WC, u, f.p_WE));
  r.q = q;
  r.p_WE = f.p_WE;
  r.residual_elbow = err.elbow_norm;
  r.residual_direction = err.direction_norm;
  r.residual_roll = std::abs(err.roll);
  const bool reached = r.residual_elbow <= m.options.reach_tolerance && r.residual_direction <= m.options.reach_tolerance &&
                       (!has_roll || r.residual_roll <= m.options.reach_tolerance);
  r.status = r.clamped_mask ? IkStatus::kClamped : reached ? IkStatus::kOk : IkStatus::kInconsistent;
  d.set_previous(q, f.X_WT, f.p_WE);
  return r;
}

}  // namespace ulna
