// ulna — the grasp scenario on any robot's hand: the operator's postures that put the robot's
// own grasp point on an object of its scene (docs/arm_chains.md, "The whole loop").
#pragma once

#include <array>
#include <string>
#include <vector>

#include "sim/robot_context.hpp"

namespace ulna::sim {

/// For a robot whose arms are chains and whose right hand has a site `right_grasp` (where a
/// grasped object's centre sits): the right arm's postures above the object (its centre 7 cm
/// higher), at it and lifting it (12 cm higher), the palm down and the fingers forward, as the
/// operator's seed-arm angles q1..q6 and the wrist yaw (ScenarioOptions::grasp). Solved on the
/// robot's own kinematics (MuJoCo's site Jacobians, damped least squares within the joint limits,
/// from the ready pose), then read back as the seed arm that the controller maps onto the chain.
/// Empty for the seed's arm (ulna's own grasp applies). Throws std::runtime_error naming what is
/// missing or out of reach.
std::vector<std::array<double, 7>> grasp_postures(const RobotContext& ctx, const std::string& object = "cube");

}  // namespace ulna::sim
