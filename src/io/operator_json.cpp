#include "io/operator_json.hpp"
#include "io/pose_json.hpp"

#include <stdexcept>

namespace ulna::io {

using nlohmann::json;

namespace {
json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
Eigen::Vector3d vec(const json& j, const char* name) {
  if (!j.contains(name) || !j[name].is_array() || j[name].size() != 3) {
    throw std::runtime_error(std::string("operator calibration: \"") + name + "\" must be 3 numbers");
  }
  return {j[name][0].get<double>(), j[name][1].get<double>(), j[name][2].get<double>()};
}
}  // namespace

json to_json(const op::OperatorModel& m) {
  json out{{"torso_reference", m.torso_reference}};
  for (int s = 0; s < 2; ++s) {
    const auto& a = m.arms[s];
    out[s == 0 ? "right" : "left"] = json{{"shoulder", vec(a.p_CS)},   {"elbow_in_tracker", vec(a.p_TE)},
                                          {"forearm_axis", vec(a.axis_T)}, {"forearm_x", vec(a.x_T)},
                                          {"upper_arm", a.upper_arm},      {"forearm", a.forearm()},
                                          {"mounting_offset", a.mounting_offset()}};
  }
  return out;
}

op::OperatorModel operator_from_json(const json& j) {
  op::OperatorModel m;
  m.torso_reference = j.value("torso_reference", false);
  for (int s = 0; s < 2; ++s) {
    const char* side = s == 0 ? "right" : "left";
    if (!j.contains(side)) throw std::runtime_error(std::string("operator calibration: no \"") + side + "\" arm");
    const json& a = j[side];
    m.arms[s].p_CS = vec(a, "shoulder");
    m.arms[s].p_TE = vec(a, "elbow_in_tracker");
    m.arms[s].axis_T = vec(a, "forearm_axis").normalized();
    m.arms[s].x_T = a.contains("forearm_x") ? vec(a, "forearm_x") : Eigen::Vector3d::UnitX();
    m.arms[s].upper_arm = a.at("upper_arm").get<double>();
  }
  return m;
}

op::OperatorModel read_operator(const std::string& path) {
  return operator_from_json(read_json_file(path, "operator calibration"));
}

}  // namespace ulna::io
