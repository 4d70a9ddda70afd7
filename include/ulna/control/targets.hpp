// ulna — the control cycle's targets (Stage::kTargets, stages.hpp): each side joint's target and target velocity from the
// side's mode and inputs. Tracking: the IK's targets, predicted forward by their rate (at
// most 50 ms); otherwise the arm comes to rest where it is commanded. The glove drives the
// wrist and the hand; without it they hold (never let go), and once the arm has stopped
// safely with the glove lost the hand opens, slowly. The interlock overlays everything: the
// whole side comes to rest where it is commanded. Targets stay inside the joint limits.
#pragma once

#include <span>
#include <vector>

#include "ulna/control/input_check.hpp"
#include "ulna/control/retarget.hpp"
#include "ulna/control/shaping.hpp"
#include "ulna/control/side.hpp"
#include "ulna/robot.hpp"

namespace ulna::control {

struct SideInputs {
  SideMode mode;
  ArmTarget& arm;     ///< the IK's targets (its solver re-anchored in a safe stop)
  GloveTrack& glove;  ///< the glove's targets (walked open when the hand opens)
  bool interlock;
};

/// Writes the side's targets and target velocities (robot order) at time t, from q_cmd (the
/// commands now).
void side_targets(const ShapingConfig& c, const SideJoints& J, const std::vector<JointInfo>& joints, const SideInputs& in,
                  double t, double period, std::span<const double> q_cmd, std::span<double> target,
                  std::span<double> tvel) noexcept;

}  // namespace ulna::control
