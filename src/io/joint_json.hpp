// Robot joint configurations in JSON: {"qpos": [...]} or {"joints": {"right_elbow": -1.0, ...}}.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "ulna/robot.hpp"

namespace ulna::io {

/// Reads {"joints": {name: angle, ...}} (names not given are 0) into q (info.joints.size()).
/// Returns "" or why not (unknown joint, not a number).
std::string parse_named_joints(const nlohmann::json& joints, const RobotInfo& info, std::vector<double>& q);

}  // namespace ulna::io
