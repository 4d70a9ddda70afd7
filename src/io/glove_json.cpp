#include "io/glove_json.hpp"
#include "io/pose_json.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ulna::io {

using nlohmann::json;

json to_json(const hand::GloveLayout& g) {
  json map = json::array();
  for (int h = 0; h < hand::kHumanJoints; ++h) {
    for (std::size_t s = 0; s < g.sensors.size(); ++s) {
      const double w = g.sensor_to_human(h, static_cast<Eigen::Index>(s));
      if (w != 0.0) map.push_back({{"human", hand::human_joint_names()[h]}, {"sensor", g.sensors[s]}, {"weight", w}});
    }
  }
  json poses = json::object();
  for (const auto& [name, angles] : g.poses) {
    json p = json::object();
    for (std::size_t s = 0; s < angles.size(); ++s) {
      if (!std::isnan(angles[s])) p[g.sensors[s]] = angles[s];
    }
    poses[name] = p;
  }
  return json{{"name", g.name}, {"sensors", g.sensors}, {"gain", g.gain}, {"offset", g.offset}, {"map", map}, {"poses", poses}};
}

hand::RobotHandMap robot_hand_from_json(const json& r) {
  auto fail = [](const std::string& why) { throw std::runtime_error("robot_hand: " + why); };
  if (!r.is_object()) fail("must be an object {\"joints\": [...], \"map\": [...]}");
  hand::RobotHandMap map;
  if (!r.contains("joints") || !r["joints"].is_array()) fail("needs \"joints\" (the robot joint names, without the side)");
  for (const auto& n : r["joints"]) {
    if (!n.is_string()) fail("joints must be names");
    map.joints.push_back(n.get<std::string>());
  }
  if (map.joints.empty() || map.joints.size() > kMaxGloveSensors) {
    fail("joints must name 1 to " + std::to_string(kMaxGloveSensors) + " joints");
  }
  const auto m = static_cast<Eigen::Index>(map.joints.size());
  map.human_to_robot = Eigen::MatrixXd::Zero(m, hand::kHumanJoints);
  map.offset = Eigen::VectorXd::Zero(m);
  map.lower.assign(map.joints.size(), -1e9);
  map.upper.assign(map.joints.size(), 1e9);
  Eigen::MatrixXd left = Eigen::MatrixXd::Zero(m, hand::kHumanJoints);
  bool sided = false;
  if (!r.contains("map") || !r["map"].is_array()) fail("needs \"map\" (entries {\"robot\", \"human\", \"weight\"})");
  if (r["map"].size() > kMaxGloveSensors * hand::kHumanJoints) fail("map has too many entries");
  for (const auto& e : r["map"]) {
    if (!e.is_object()) fail("map entries are objects {\"robot\", \"human\", \"weight\", \"side\"}");
    const std::string robot = e.value("robot", ""), human = e.value("human", ""), side = e.value("side", "");
    const auto it = std::find(map.joints.begin(), map.joints.end(), robot);
    const int h = hand::human_joint_index(human);
    if (it == map.joints.end()) fail("map: unknown robot joint \"" + robot + "\"");
    if (h < 0) fail("map: unknown human joint \"" + human + "\"");
    if (!side.empty() && side != "right" && side != "left") fail("map: side is \"right\" or \"left\", not \"" + side + "\"");
    const double w = e.value("weight", 1.0);
    if (!std::isfinite(w) || std::abs(w) > 100.0) fail("map: weight of " + robot + " must be finite, |w| <= 100");
    const auto row = it - map.joints.begin();
    if (side != "left") map.human_to_robot(row, h) += w;
    if (side != "right") left(row, h) += w;
    sided = sided || !side.empty();
  }
  if (sided) map.human_to_robot_left = left;
  return map;
}

hand::RobotHandMap read_robot_hand(const std::string& path) {
  const json j = read_json_file(path, "robot hand map");
  try {
    if (!j.is_object() || !j.contains("robot_hand")) throw std::runtime_error("needs a \"robot_hand\" object");
    return robot_hand_from_json(j["robot_hand"]);
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": robot hand map: unexpected value: " + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

namespace {
/// What ulna glove calibrate said ("calibration": {"ok", "problems"}): a failed calibration is
/// never used (docs/hands.md).
const json& checked_calibration(const json& cal) {
  auto fail = [](const std::string& why) { throw std::runtime_error("glove configuration: " + why); };
  if (!cal.is_object()) fail("\"calibration\" must be an object (ulna glove calibrate's report)");
  if (cal.contains("ok") && !cal["ok"].is_boolean()) fail("\"calibration.ok\" must be true or false");
  if (cal.value("ok", true)) return cal;
  std::string problems;
  if (cal.contains("problems") && cal["problems"].is_array()) {
    const json& ps = cal["problems"];
    for (std::size_t k = 0; k < ps.size() && k < 3; ++k) {  // the first three
      if (ps[k].is_string()) problems += (problems.empty() ? ": " : "; ") + ps[k].get<std::string>();
    }
    if (ps.size() > 3) problems += "; and " + std::to_string(ps.size() - 3) + " more";
  }
  fail("\"calibration.ok\" is false: ulna glove calibrate found the calibration not good enough" + problems +
       " (a failed calibration is never used: calibrate again)");
  return cal;
}
}  // namespace

GloveConfig glove_config_from_json(const json& j) {
  auto fail = [](const std::string& why) { throw std::runtime_error("glove configuration: " + why); };
  if (!j.is_object()) fail("expected a JSON object");
  GloveConfig c;
  if (j.contains("layout")) {
    c.layout = hand::builtin_layout(j["layout"].get<std::string>());
  } else if (j.contains("sensors")) {
    c.layout.name = j.value("name", "custom");
  } else {
    fail("give \"layout\" (a built-in: cyberglove-22, cyberglove-18, joint-angles) or \"sensors\"");
  }
  if (j.contains("name")) c.layout.name = j["name"].get<std::string>();
  if (j.contains("sensors")) {
    c.layout.sensors = j["sensors"].get<std::vector<std::string>>();
    const std::size_t n = c.layout.sensors.size();
    if (n == 0 || n > kMaxGloveSensors) fail("\"sensors\" must name 1 to " + std::to_string(kMaxGloveSensors) + " sensors");
    if (c.layout.gain.size() != n) c.layout.gain.assign(n, 1.0);
    if (c.layout.offset.size() != n) c.layout.offset.assign(n, 0.0);
    if (c.layout.sensor_to_human.cols() != static_cast<Eigen::Index>(n)) {
      c.layout.sensor_to_human = Eigen::MatrixXd::Zero(hand::kHumanJoints, static_cast<Eigen::Index>(n));
    }
  }
  const std::size_t n = c.layout.sensors.size();
  if (j.contains("map")) {
    c.layout.sensor_to_human = Eigen::MatrixXd::Zero(hand::kHumanJoints, static_cast<Eigen::Index>(n));
    for (const auto& e : j["map"]) {
      const int h = hand::human_joint_index(e.value("human", ""));
      const int s = c.layout.sensor_index(e.value("sensor", ""));
      if (h < 0) fail("map: unknown human joint \"" + e.value("human", "") + "\"");
      if (s < 0) fail("map: unknown sensor \"" + e.value("sensor", "") + "\"");
      c.layout.sensor_to_human(h, s) += e.value("weight", 1.0);
    }
  }
  if (j.contains("poses")) {
    c.layout.poses.clear();
    for (const auto& [name, p] : j["poses"].items()) {
      std::vector<double> v(n, std::numeric_limits<double>::quiet_NaN());
      for (const auto& [sensor, a] : p.items()) {
        const int s = c.layout.sensor_index(sensor);
        if (s < 0) fail("pose " + name + ": unknown sensor \"" + sensor + "\"");
        v[s] = a.get<double>();
      }
      c.layout.poses.emplace_back(name, v);
    }
  }
  for (const char* k : {"gain", "offset"}) {
    if (!j.contains(k)) continue;
    std::vector<double> v(n);
    const json& jv = j[k];
    if (!jv.is_array() || jv.size() != n)
      fail(std::string("\"") + k + "\" must have one value per sensor (" + std::to_string(n) + ")");
    if (auto err = read_vector(jv, k, v.data(), n); !err.empty()) fail(err);
    (std::string(k) == "gain" ? c.layout.gain : c.layout.offset) = v;
  }
  if (j.contains("robot_hand")) {
    try {
      c.robot = robot_hand_from_json(j["robot_hand"]);
      c.robot_given = true;
    } catch (const std::runtime_error& e) {
      fail(e.what());
    }
  }
  if (j.contains("calibration")) c.calibration = checked_calibration(j["calibration"]);
  return c;
}

std::string parse_glove_raw(const json& j, std::size_t n, std::vector<double>& raw) {
  if (!j.is_object()) return "expected an object {\"glove_raw\": [...]}";
  const auto it = j.find("glove_raw");
  if (it == j.end()) return "needs \"glove_raw\" (one raw value per sensor)";
  if (!it->is_array() || it->size() != n) {
    return "\"glove_raw\" must have " + std::to_string(n) + " values (one per sensor), got " +
           (it->is_array() ? std::to_string(it->size()) : std::string("no array"));
  }
  raw.resize(n);
  return read_vector(*it, "glove_raw", raw.data(), n);
}

GloveConfig read_glove_config(const std::string& path) {
  const json j = read_json_file(path, "glove configuration");
  try {
    return glove_config_from_json(j);
  } catch (const json::exception& e) {  // a value of the wrong type somewhere
    throw std::runtime_error(path + ": glove configuration: unexpected value: " + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace ulna::io
