#include "io/joint_json.hpp"

#include <cmath>

namespace ulna::io {

std::string parse_named_joints(const nlohmann::json& joints, const RobotInfo& info, std::vector<double>& q) {
  if (!joints.is_object()) return "\"joints\" must be an object {\"right_elbow\": -1.0, ...}";
  q.assign(info.joints.size(), 0.0);
  for (const auto& [name, value] : joints.items()) {
    const int i = info.joint_index(name);
    if (i < 0) return "unknown joint \"" + name + "\"";
    if (!value.is_number() || !std::isfinite(value.get<double>())) return "joint \"" + name + "\" is not a finite number";
    q[i] = value.get<double>();
  }
  return {};
}

}  // namespace ulna::io
