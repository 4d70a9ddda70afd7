// ulna — named whole-robot poses by joint name (for start-up, snapshots, tests), and the arm
// joints' places in a robot's joint vector.
#pragma once

#include <array>
#include <string_view>
#include <vector>

#include "ulna/arm_kinematics.hpp"
#include "ulna/robot.hpp"

namespace ulna {

/// Joint positions [rad] (info.joints.size()) for a named pose:
///   "zero"   everything 0 (arms hanging straight down, hands open);
///   "ready"  both upper arms slightly forward, elbows bent, forearms forward, palms down,
///            hands above the table in view of the head cameras.
/// Joints the pose does not name are 0; values are clamped to the joint limits.
/// Returns an empty vector for an unknown name.
std::vector<double> named_pose(const RobotInfo& info, std::string_view name);

/// The robot joint index of each arm joint q1..q6 ("{right,left}_" + kArmJointSuffix) per side,
/// [0] right, [1] left; -1 where the robot has no such joint.
std::array<std::array<int, kArmDof>, 2> arm_joint_indices(const RobotInfo& info);

}  // namespace ulna
