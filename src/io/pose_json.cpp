#include "io/pose_json.hpp"

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace ulna::io {

using nlohmann::json;

std::string read_vector(const json& j, const char* name, double* out, std::size_t n) {
  if (!j.is_array()) return std::string("\"") + name + "\" must be an array of " + std::to_string(n) + " numbers";
  if (j.size() != n) {
    return std::string("\"") + name + "\" must have " + std::to_string(n) + " entries, got " + std::to_string(j.size());
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!j[i].is_number()) return std::string("\"") + name + "\"[" + std::to_string(i) + "] is not a number";
    out[i] = j[i].get<double>();
    if (!std::isfinite(out[i])) return std::string("\"") + name + "\"[" + std::to_string(i) + "] is not finite";
  }
  return {};
}

std::string parse_pose_sample(const json& j, PoseSample& out) {
  if (!j.is_object()) return "expected a JSON object";
  out.t.reset();
  if (auto it = j.find("t"); it != j.end()) {
    if (!it->is_number()) return "\"t\" must be a number";
    out.t = it->get<double>();
  }
  auto ip = j.find("p");
  if (ip == j.end()) return "missing \"p\" (tracker position [x, y, z] in metres)";
  double p[3];
  if (auto e = read_vector(*ip, "p", p, 3); !e.empty()) return e;
  out.X.p = Eigen::Vector3d(p[0], p[1], p[2]);

  auto iR = j.find("R");
  auto iq = j.find("quat");
  if (iR != j.end() && iq != j.end()) return "give either \"R\" or \"quat\", not both";
  if (iR != j.end()) {
    if (!iR->is_array() || iR->size() != 3) return "\"R\" must be 3 rows of 3 numbers";
    for (int r = 0; r < 3; ++r) {
      double row[3];
      const std::string name = "R[" + std::to_string(r) + "]";
      if (auto e = read_vector((*iR)[r], name.c_str(), row, 3); !e.empty()) return e;
      for (int c = 0; c < 3; ++c) out.X.R(r, c) = row[c];
    }
  } else if (iq != j.end()) {
    double q[4];
    if (auto e = read_vector(*iq, "quat", q, 4); !e.empty()) return e;
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (n == 0.0) return "\"quat\" is the zero quaternion";
    if (std::abs(n - 1.0) > kUnitQuaternionTolerance) return "\"quat\" is not a unit quaternion (norm " + std::to_string(n) + ")";
    out.X.R = Eigen::Quaterniond(q[0] / n, q[1] / n, q[2] / n, q[3] / n).toRotationMatrix();
  } else {
    return "missing \"R\" (3x3 rotation, row-major) or \"quat\" ([w, x, y, z])";
  }
  if (const char* why = validate_pose(out.X)) return why;
  return {};
}

std::string parse_arm_angles(const json& j, ArmAngles& q) {
  const json* arr = &j;
  if (j.is_object()) {
    auto it = j.find("q");
    if (it == j.end()) return "missing \"q\" (joint angles q1..q5 or q1..q6 in radians)";
    arr = &*it;
  }
  if (!arr->is_array() || (arr->size() != 5 && arr->size() != 6)) return "\"q\" must have 5 or 6 numbers";
  q.fill(0.0);
  return read_vector(*arr, "q", q.data(), arr->size());
}

json to_json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json to_json(const Eigen::Matrix3d& R) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(json::array({R(r, 0), R(r, 1), R(r, 2)}));
  return rows;
}

std::optional<Side> parse_side(const std::string& s) {
  if (s == "right") return Side::kRight;
  if (s == "left") return Side::kLeft;
  return std::nullopt;
}

}  // namespace ulna::io
