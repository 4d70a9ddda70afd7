// Stage::kTargets: each side joint's target (include/ulna/control/targets.hpp).
#include "ulna/control/targets.hpp"

#include <algorithm>

namespace ulna::control {
namespace {

/// The arm: the IK's targets predicted forward, or at rest where it is commanded.
void arm_targets(const SideJoints& J, const SideInputs& in, double t, std::span<const double> q_cmd, std::span<double> target,
                 std::span<double> tvel) noexcept {
  // the latest sample, predicted forward by its velocity (at most 50 ms)
  const double ahead = std::min(std::max(t - in.arm.t_seen, 0.0), 0.05);
  if (in.mode == SideMode::kTracking) {
    for (int k = 0; k < kTrackedDof; ++k) {
      target[J[k]] = in.arm.q[k] + in.arm.v[k] * ahead;
      tvel[J[k]] = in.arm.v[k];
    }
    return;
  }
  // waiting, holding (stale input) or safe stop: come to rest where the command is
  for (int k = 0; k < kTrackedDof; ++k) {
    target[J[k]] = q_cmd[J[k]];
    tvel[J[k]] = 0.0;
  }
  if (in.mode == SideMode::kSafeStop) {
    ArmAngles held{};
    for (int k = 0; k < kArmDof; ++k) held[k] = q_cmd[J[k]];
    reset_solver(in.arm, held);
  }
}

/// The wrist and the hand: the glove, or holding, or (glove lost in a safe stop) opening.
void hand_targets(const ShapingConfig& c, const SideJoints& J, const SideInputs& in, double t, double period,
                  std::span<const double> q_cmd, std::span<double> target, std::span<double> tvel) noexcept {
  GloveTrack& g = in.glove;
  if (g.stale && in.mode == SideMode::kSafeStop) {
    // the glove is lost and the arm has stopped safely: only now open the hand, slowly
    const double step = c.hand_open_rate * period;
    if (!g.opening) {  // start from where the hand is commanded now
      for (int k = 0; k < kHandJoints; ++k) g.target[2 + k] = q_cmd[J[kArmDof + 1 + k]];
      g.opening = true;
    }
    for (int k = 0; k < kHandJoints; ++k) {
      double& v = g.target[2 + k];  // the last glove target walks to open (0)
      const double d = std::clamp(v, -step, step);
      v -= d;
      target[J[kArmDof + 1 + k]] = v;
      tvel[J[kArmDof + 1 + k]] = -d / period;
    }
    target[J[kWristPitch]] = q_cmd[J[kWristPitch]];
    target[J[kArmDof]] = q_cmd[J[kArmDof]];
    tvel[J[kWristPitch]] = tvel[J[kArmDof]] = 0.0;
  } else if (g.have && !g.stale) {
    g.opening = false;
    const double gahead = std::min(std::max(t - g.t_seen, 0.0), 0.05);
    auto put = [&](int joint, int k) {
      target[J[joint]] = g.target[k] + g.velocity[k] * gahead;
      tvel[J[joint]] = g.velocity[k];
    };
    put(kWristPitch, 0);
    put(kArmDof, 1);
    for (int k = 0; k < kHandJoints; ++k) put(kArmDof + 1 + k, 2 + k);
  } else {
    // no glove yet, or a glove dropout: the wrist and the hand hold (never let go)
    for (int k = kWristPitch; k < kSideJoints; ++k) {
      target[J[k]] = q_cmd[J[k]];
      tvel[J[k]] = 0.0;
    }
  }
}

}  // namespace

void side_targets(const ShapingConfig& c, const SideJoints& J, const std::vector<JointInfo>& joints, const SideInputs& in,
                  double t, double period, std::span<const double> q_cmd, std::span<double> target,
                  std::span<double> tvel) noexcept {
  arm_targets(J, in, t, q_cmd, target, tvel);
  hand_targets(c, J, in, t, period, q_cmd, target, tvel);
  // the interlock overlays the modes (they go on following the input, so the counts stay
  // those of the input): the whole side, hand included, comes to rest where it is commanded
  if (in.interlock) {
    for (int k = 0; k < kSideJoints; ++k) {
      target[J[k]] = q_cmd[J[k]];
      tvel[J[k]] = 0.0;
    }
  }
  for (int k = 0; k < kSideJoints; ++k) target[J[k]] = within_limits(c, joints[J[k]], target[J[k]]);
}

}  // namespace ulna::control
