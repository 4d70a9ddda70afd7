#include "ulna/robot_poses.hpp"

#include <algorithm>
#include <string>
#include <utility>

namespace ulna {

std::vector<double> named_pose(const RobotInfo& info, std::string_view name) {
  std::vector<std::pair<std::string, double>> values;
  if (name == "ready") {
    // The same angles on both arms give mirror-image postures (docs/kinematics.md).
    for (const char* side : {"right", "left"}) {
      const std::string s(side);
      values.emplace_back(s + "_shoulder_pitch", -0.35);
      values.emplace_back(s + "_shoulder_roll", -0.05);
      values.emplace_back(s + "_elbow", -1.25);
      values.emplace_back(s + "_wrist_pitch", 0.15);
      for (const char* f : {"index", "middle", "ring", "little"}) {
        values.emplace_back(s + "_" + f + "_mcp_flexion", 0.25);
        values.emplace_back(s + "_" + f + "_pip", 0.3);
        values.emplace_back(s + "_" + f + "_dip", 0.2);
      }
      values.emplace_back(s + "_thumb_cmc_abduction", 0.3);
    }
  } else if (name != "zero") {
    return {};
  }
  std::vector<double> q(info.joints.size(), 0.0);
  for (const auto& [joint, v] : values) {
    const int i = info.joint_index(joint);
    if (i >= 0) q[i] = v;
  }
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = std::clamp(q[i], info.joints[i].lower, info.joints[i].upper);
  return q;
}

std::array<std::array<int, kArmDof>, 2> arm_joint_indices(const RobotInfo& info) {
  std::array<std::array<int, kArmDof>, 2> idx{};
  for (int s = 0; s < 2; ++s) {
    for (int k = 0; k < kArmDof; ++k) {
      idx[s][k] = info.joint_index(std::string(s == 0 ? "right_" : "left_") + std::string(kArmJointSuffix[k]));
    }
  }
  return idx;
}

}  // namespace ulna
