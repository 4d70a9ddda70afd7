#include "io/operator_json.hpp"
#include "io/pose_json.hpp"

#include <stdexcept>

namespace ulna::io {

using nlohmann::json;

namespace {
json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

[[noreturn]] void fail(const std::string& where, const std::string& why) {
  throw std::runtime_error("operator calibration: \"" + where + "\" " + why);
}

Eigen::Vector3d vec(const json& a, const std::string& side, const char* name) {
  const auto it = a.find(name);
  double v[3];
  if (it == a.end()) fail(side + "." + name, "is missing (3 numbers)");
  if (auto err = read_vector(*it, name, v, 3); !err.empty()) fail(side + "." + name, "must be 3 finite numbers");
  return {v[0], v[1], v[2]};
}
/// What ulna calibrate said of each arm ("calibration": {"right": {"ok": ...}, ...}): an arm
/// it found not good enough is refused, with its problems (docs/operators.md).
void check_calibration(const json& cal) {
  if (!cal.is_object()) fail("calibration", "must be an object (ulna calibrate's report per arm)");
  for (const char* side : {"right", "left"}) {
    const auto it = cal.find(side);
    if (it == cal.end()) continue;
    if (!it->is_object()) fail(std::string("calibration.") + side, "must be an object");
    const auto ok = it->find("ok");
    if (ok == it->end()) continue;
    if (!ok->is_boolean()) fail(std::string("calibration.") + side + ".ok", "must be true or false");
    if (ok->get<bool>()) continue;
    std::string problems;
    if (const auto p = it->find("problems"); p != it->end() && p->is_array()) {
      for (std::size_t k = 0; k < p->size() && k < 3; ++k) {  // the first three
        if ((*p)[k].is_string()) problems += (problems.empty() ? ": " : "; ") + (*p)[k].get<std::string>();
      }
      if (p->size() > 3) problems += "; and " + std::to_string(p->size() - 3) + " more";
    }
    fail(std::string("calibration.") + side + ".ok", "is false: ulna calibrate found this arm's calibration not good enough" +
                                                         problems + " (a failed calibration is never used: calibrate again)");
  }
}
}  // namespace

json to_json(const op::OperatorModel& m) {
  json out{{"torso_reference", m.torso_reference}};
  for (int s = 0; s < 2; ++s) {
    const auto& a = m.arms[s];
    out[s == 0 ? "right" : "left"] = json{{"shoulder", vec(a.p_CS)},
                                          {"elbow_in_tracker", vec(a.p_TE)},
                                          {"forearm_axis", vec(a.axis_T)},
                                          {"forearm_x", vec(a.x_T)},
                                          {"upper_arm", a.upper_arm},
                                          {"forearm", a.forearm()},
                                          {"mounting_offset", a.mounting_offset()}};
  }
  return out;
}

op::OperatorModel operator_from_json(const json& j) {
  if (!j.is_object()) throw std::runtime_error("operator calibration: expected a JSON object");
  if (const auto cal = j.find("calibration"); cal != j.end()) check_calibration(*cal);
  op::OperatorModel m;
  if (const auto it = j.find("torso_reference"); it != j.end()) {
    if (!it->is_boolean()) fail("torso_reference", "must be true or false");
    m.torso_reference = it->get<bool>();
  }
  for (int s = 0; s < 2; ++s) {
    const std::string side = s == 0 ? "right" : "left";
    const auto it = j.find(side);
    if (it == j.end() || !it->is_object()) fail(side, "is missing (the arm's calibration)");
    const json& a = *it;
    m.arms[s].p_CS = vec(a, side, "shoulder");
    m.arms[s].p_TE = vec(a, side, "elbow_in_tracker");
    const Eigen::Vector3d axis = vec(a, side, "forearm_axis");
    if (!(axis.norm() > 1e-9)) fail(side + ".forearm_axis", "is the zero vector");
    m.arms[s].axis_T = axis.normalized();
    m.arms[s].x_T = a.contains("forearm_x") ? vec(a, side, "forearm_x") : Eigen::Vector3d::UnitX();
    double e1 = 0.0;
    if (auto err = get_finite(a, "upper_arm", e1); !err.empty()) fail(side + ".upper_arm", "must be a finite number [m]");
    m.arms[s].upper_arm = e1;
  }
  if (const char* why = op::validate(m)) throw std::runtime_error(std::string("operator calibration: ") + why);
  return m;
}

op::OperatorModel read_operator(const std::string& path) {
  try {
    return operator_from_json(read_json_file(path, "operator calibration"));
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind(path, 0) == 0) throw;  // names the file already
    throw std::runtime_error(path + ": " + what);
  }
}

}  // namespace ulna::io
