// Data gloves: layouts, calibration, mapping (include/ulna/hand/glove.hpp).
#include "ulna/hand/glove.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace ulna::hand {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* kFingers4[] = {"index", "middle", "ring", "little"};

std::vector<std::string> make_human_names() {
  std::vector<std::string> n = {"wrist_pitch", "wrist_yaw"};
  for (int f = 0; f < 5; ++f) {
    for (int k = 0; k < 4; ++k) {
      n.push_back(std::string(kFingerNames[f]) + "_" + (f == 0 ? kThumbJointNames[k] : kFingerJointNames[k]));
    }
  }
  return n;
}

/// Builds a layout from sensor names, sparse (human, sensor, weight) entries and poses given
/// as sparse sensor angles (unnamed sensors 0, or NaN where `free_others`).
struct Builder {
  GloveLayout g;
  explicit Builder(std::string name, std::vector<std::string> sensors) {
    g.name = std::move(name);
    g.sensors = std::move(sensors);
    g.gain.assign(g.sensors.size(), 1.0);
    g.offset.assign(g.sensors.size(), 0.0);
    g.sensor_to_human = Eigen::MatrixXd::Zero(kHumanJoints, static_cast<Eigen::Index>(g.sensors.size()));
  }
  void map(const std::string& human, const std::string& sensor, double w) {
    const int h = human_joint_index(human), s = g.sensor_index(sensor);
    if (h < 0 || s < 0) throw std::logic_error("layout " + g.name + ": bad map entry " + human + " <- " + sensor);
    g.sensor_to_human(h, s) += w;
  }
  void pose(const std::string& name, const std::map<std::string, double>& angles, bool free_others = false) {
    std::vector<double> v(g.sensors.size(), free_others ? kNaN : 0.0);
    for (const auto& [sensor, a] : angles) {
      const int s = g.sensor_index(sensor);
      if (s >= 0) v[s] = a;  // a pose may name sensors a smaller glove does not have
    }
    g.poses.emplace_back(name, v);
  }
};

void standard_poses(Builder& b) {
  // The calibration sequence (docs/hands.md): each pose's sensor angles [rad].
  b.pose("flat", {});
  std::map<std::string, double> fist = {
      {"thumb_rotation", 0.4}, {"thumb_mcp", 0.5}, {"thumb_ip", 0.7}, {"thumb_abduction", 0.2}, {"palm_arch", 0.3}};
  for (const char* f : kFingers4) {
    fist[std::string(f) + "_mcp"] = 1.4;
    fist[std::string(f) + "_pip"] = 1.5;
    fist[std::string(f) + "_dip"] = 1.0;
  }
  b.pose("fist", fist);
  b.pose("spread", {{"thumb_abduction", 0.9},
                    {"thumb_rotation", 0.1},
                    {"middle_index_abduction", 0.35},
                    {"ring_middle_abduction", 0.25},
                    {"little_ring_abduction", 0.35}});
  b.pose("opposition", {{"thumb_rotation", 1.2},
                        {"thumb_abduction", 0.6},
                        {"thumb_mcp", 0.5},
                        {"thumb_ip", 0.4},
                        {"little_mcp", 0.6},
                        {"little_pip", 0.6},
                        {"little_dip", 0.3},
                        {"palm_arch", 0.6}});
  b.pose("wrist_flexion", {{"wrist_pitch", 0.8}, {"wrist_yaw", 0.0}}, true);
  b.pose("wrist_extension", {{"wrist_pitch", -0.6}, {"wrist_yaw", 0.0}}, true);
  b.pose("wrist_radial", {{"wrist_yaw", 0.3}, {"wrist_pitch", 0.0}}, true);
  b.pose("wrist_ulnar", {{"wrist_yaw", -0.4}, {"wrist_pitch", 0.0}}, true);
}

GloveLayout cyberglove(bool dip) {
  std::vector<std::string> s = {"thumb_rotation", "thumb_mcp", "thumb_ip", "thumb_abduction", "index_mcp", "index_pip"};
  if (dip) s.push_back("index_dip");
  for (const char* f : {"middle", "ring", "little"}) {
    s.push_back(std::string(f) + "_mcp");
    s.push_back(std::string(f) + "_pip");
    if (dip) s.push_back(std::string(f) + "_dip");
    s.push_back(std::string(f) == "middle" ? "middle_index_abduction"
                : std::string(f) == "ring" ? "ring_middle_abduction"
                                           : "little_ring_abduction");
  }
  for (const char* w : {"palm_arch", "wrist_pitch", "wrist_yaw"}) s.push_back(w);
  Builder b(dip ? "cyberglove-22" : "cyberglove-18", s);
  b.map("thumb_cmc_abduction", "thumb_abduction", 1.0);
  b.map("thumb_cmc_flexion", "thumb_rotation", 1.0);
  b.map("thumb_mcp", "thumb_mcp", 1.0);
  b.map("thumb_ip", "thumb_ip", 1.0);
  for (const char* f : kFingers4) {
    const std::string n(f);
    b.map(n + "_mcp_flexion", n + "_mcp", 1.0);
    b.map(n + "_pip", n + "_pip", 1.0);
    if (dip) {
      b.map(n + "_dip", n + "_dip", 1.0);
    } else {
      b.map(n + "_dip", n + "_pip", 2.0 / 3.0);  // no DIP sensor: a human DIP follows the PIP
    }
  }
  // Abduction is measured between neighbours; the middle finger is the reference. Positive
  // abduction moves a finger toward the thumb (ulna's convention for both hands).
  b.map("index_mcp_abduction", "middle_index_abduction", 1.0);
  b.map("ring_mcp_abduction", "ring_middle_abduction", -1.0);
  b.map("little_mcp_abduction", "ring_middle_abduction", -1.0);
  b.map("little_mcp_abduction", "little_ring_abduction", -1.0);
  b.map("wrist_pitch", "wrist_pitch", 1.0);
  b.map("wrist_yaw", "wrist_yaw", 1.0);
  // palm_arch: ulna's hand has no palm joint; the sensor is calibrated but drives nothing.
  standard_poses(b);
  // A raw CyberGlove reads about 0..255 over its range: default gain 1/150 rad per unit.
  for (std::size_t i = 0; i < b.g.sensors.size(); ++i) {
    b.g.gain[i] = 1.0 / 150.0;
    b.g.offset[i] = 40.0;
  }
  return b.g;
}

GloveLayout joint_angle_layout(const char* name = "joint-angles") {
  Builder b(name, human_joint_names());
  b.g.gain_known = true;
  for (const auto& n : human_joint_names()) b.map(n, n, 1.0);
  // The same sequence, in human joint angles (from the 22-sensor glove's poses).
  const GloveLayout cg = cyberglove(true);
  for (const auto& [name, sensor_angles] : cg.poses) {
    std::vector<double> v(kHumanJoints, 0.0);
    for (int h = 0; h < kHumanJoints; ++h) {
      double sum = 0.0;
      bool free = false;
      for (int s = 0; s < static_cast<int>(cg.sensors.size()); ++s) {
        const double w = cg.sensor_to_human(h, s);
        if (w == 0.0) continue;
        if (std::isnan(sensor_angles[s])) free = true;
        sum += w * sensor_angles[s];
      }
      v[h] = free ? kNaN : sum;
    }
    b.g.poses.emplace_back(name, v);
  }
  return b.g;
}

}  // namespace

const std::vector<std::string>& human_joint_names() {
  static const std::vector<std::string> names = make_human_names();
  return names;
}

int human_joint_index(const std::string& name) noexcept {
  const auto& n = human_joint_names();
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (n[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int GloveLayout::sensor_index(const std::string& name) const noexcept {
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    if (sensors[i] == name) return static_cast<int>(i);
  }
  return -1;
}

/// A tracked hand (include/ulna/hand/webxr_hand.hpp): the angles measured from the joint poses,
/// gain 1; offset 0 but for the thumb's CMC, whose metacarpal lies out of the palm's distal axis
/// and plane in a flat hand (its nominal rest angles [rad]; a calibration fits the operator's).
GloveLayout webxr_hand_layout() {
  GloveLayout g = joint_angle_layout("webxr-hand");
  g.gain_known = true;
  g.offset[static_cast<std::size_t>(g.sensor_index("thumb_cmc_abduction"))] = kWebXrThumbRest[0];
  g.offset[static_cast<std::size_t>(g.sensor_index("thumb_cmc_flexion"))] = kWebXrThumbRest[1];
  return g;
}

std::vector<std::string> builtin_layout_names() { return {"cyberglove-22", "cyberglove-18", "joint-angles", "webxr-hand"}; }

GloveLayout builtin_layout(const std::string& name) {
  if (name == "cyberglove-22") return cyberglove(true);
  if (name == "cyberglove-18") return cyberglove(false);
  if (name == "joint-angles") return joint_angle_layout();
  if (name == "webxr-hand") return webxr_hand_layout();
  throw std::invalid_argument("unknown glove layout \"" + name + "\" (cyberglove-22, cyberglove-18, joint-angles, webxr-hand)");
}

RobotHandMap ulna_hand_map() {
  RobotHandMap r;
  r.joints = human_joint_names();
  r.human_to_robot = Eigen::MatrixXd::Identity(kHumanJoints, kHumanJoints);
  r.offset = Eigen::VectorXd::Zero(kHumanJoints);
  r.lower.assign(kHumanJoints, -1e9);
  r.upper.assign(kHumanJoints, 1e9);
  return r;
}

std::vector<int> sample_slots(const RobotHandMap& robot) {
  std::vector<int> slot(robot.joints.size(), -1);
  std::vector<bool> taken(kHumanJoints, false);
  for (std::size_t j = 0; j < robot.joints.size(); ++j) {
    slot[j] = human_joint_index(robot.joints[j]);
    if (slot[j] >= 0) taken[static_cast<std::size_t>(slot[j])] = true;
  }
  int next = 2;
  for (std::size_t j = 0; j < robot.joints.size(); ++j) {
    if (slot[j] >= 0) continue;
    while (next < kHumanJoints && taken[static_cast<std::size_t>(next)]) ++next;
    if (next < kHumanJoints) {
      slot[j] = next;
      taken[static_cast<std::size_t>(next)] = true;
    }
  }
  return slot;
}

GloveMapper::GloveMapper(GloveLayout layout, RobotHandMap robot) : layout_(std::move(layout)), robot_(std::move(robot)) {
  const auto n = static_cast<Eigen::Index>(layout_.sensors.size());
  const auto m = static_cast<Eigen::Index>(robot_.joints.size());
  if (static_cast<Eigen::Index>(layout_.gain.size()) != n || static_cast<Eigen::Index>(layout_.offset.size()) != n ||
      layout_.sensor_to_human.rows() != kHumanJoints || layout_.sensor_to_human.cols() != n) {
    throw std::invalid_argument("glove layout " + layout_.name + ": sizes do not match its sensors");
  }
  if (robot_.human_to_robot.rows() != m || robot_.human_to_robot.cols() != kHumanJoints || robot_.offset.size() != m ||
      static_cast<Eigen::Index>(robot_.lower.size()) != m || static_cast<Eigen::Index>(robot_.upper.size()) != m) {
    throw std::invalid_argument("robot hand map: sizes do not match its joints");
  }
  if (robot_.human_to_robot_left.size() != 0 &&
      (robot_.human_to_robot_left.rows() != m || robot_.human_to_robot_left.cols() != kHumanJoints)) {
    throw std::invalid_argument("robot hand map: the left hand's map does not match its joints");
  }
  sample_slot_ = sample_slots(robot_);
  angles_ = Eigen::VectorXd::Zero(n);
  human_ = Eigen::VectorXd::Zero(kHumanJoints);
  target_ = Eigen::VectorXd::Zero(m);
}

void GloveMapper::human_angles(std::span<const double> raw, std::span<double> human) const noexcept {
  const std::size_t n = layout_.sensors.size();
  for (std::size_t i = 0; i < n; ++i) angles_[i] = i < raw.size() ? layout_.gain[i] * (raw[i] - layout_.offset[i]) : 0.0;
  human_.noalias() = layout_.sensor_to_human * angles_;
  for (int h = 0; h < kHumanJoints && h < static_cast<int>(human.size()); ++h) human[h] = human_[h];
}

void GloveMapper::robot_targets(std::span<const double> human, std::span<double> robot, bool clamp) const noexcept {
  for (int h = 0; h < kHumanJoints; ++h) human_[h] = h < static_cast<int>(human.size()) ? human[h] : 0.0;
  target_.noalias() = robot_.human_to_robot * human_;
  target_ += robot_.offset;
  for (std::size_t j = 0; j < robot_.joints.size() && j < robot.size(); ++j) {
    robot[j] = clamp ? std::clamp(target_[j], robot_.lower[j], robot_.upper[j]) : target_[j];
  }
}

GloveSample GloveMapper::map(double t, std::span<const double> raw, bool left) const noexcept {
  GloveSample g;
  g.t = t;
  human_angles(raw, std::span<double>());  // fills human_
  if (left && robot_.human_to_robot_left.size() != 0) {
    target_.noalias() = robot_.human_to_robot_left * human_;
  } else {
    target_.noalias() = robot_.human_to_robot * human_;
  }
  target_ += robot_.offset;
  for (std::size_t j = 0; j < robot_.joints.size(); ++j) {
    const double v = std::clamp(target_[j], robot_.lower[j], robot_.upper[j]);
    const int slot = sample_slot_[j];
    if (slot == 0) {
      g.wrist_pitch = v;
    } else if (slot == 1) {
      g.wrist_yaw = v;
    } else if (slot >= 2) {
      g.hand[slot - 2] = v;
    }
  }
  return g;
}

CalibrationResult calibrate(const GloveLayout& layout, const std::vector<CalibrationSample>& samples) {
  const std::size_t n = layout.sensors.size();
  CalibrationResult r;
  r.gain = layout.gain;
  r.offset = layout.offset;
  r.residual.assign(n, kNaN);
  r.samples.assign(n, 0);
  std::map<std::string, const std::vector<double>*> poses;
  for (const auto& [name, angles] : layout.poses) poses[name] = &angles;
  for (const auto& s : samples) {
    if (!poses.count(s.pose)) r.problems.push_back("unknown pose \"" + s.pose + "\"");
    if (s.raw.size() != n) {
      r.problems.push_back("a sample has " + std::to_string(s.raw.size()) + " values, the layout " + std::to_string(n));
      return r;
    }
  }
  // sensor i's labelled readings: fn(raw, the pose's angle) for each sample of a known pose that
  // holds the sensor at an angle, with a finite reading
  auto each = [&](std::size_t i, auto&& fn) {
    for (const auto& s : samples) {
      auto it = poses.find(s.pose);
      if (it == poses.end()) continue;
      const double y = (*it->second)[i], x = s.raw[i];
      if (std::isnan(y) || !std::isfinite(x)) continue;
      fn(x, y);
    }
  };
  auto residual = [&](std::size_t i, double gain, double offset, int count, const char* why) {
    double e2 = 0;
    each(i, [&](double x, double y) {
      const double e = gain * (x - offset) - y;
      e2 += e * e;
    });
    r.residual[i] = std::sqrt(e2 / count);
    if (!(r.residual[i] <= 5.0 * M_PI / 180.0)) {  // NaN too
      r.problems.push_back("sensor " + layout.sensors[i] + ": residual " + std::to_string(r.residual[i] * 180.0 / M_PI) +
                           " deg (" + why + ")");
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, lo = 1e300, hi = -1e300;
    int count = 0;
    each(i, [&](double x, double y) {
      sx += x, sy += y, sxx += x * x, sxy += x * y;
      lo = std::min(lo, y), hi = std::max(hi, y);
      ++count;
    });
    r.samples[i] = count;
    const double den = count * sxx - sx * sx;
    if (layout.gain_known && count >= 1 && hi - lo < 1e-3) {  // one angle: the offset alone, the gain the layout's
      const double g = layout.gain[i];
      double so = 0.0;
      each(i, [&](double x, double y) { so += x - y / g; });
      r.offset[i] = so / count;
      residual(i, g, r.offset[i], count, "the pose was not held");
      continue;
    }
    if (count < 2 || hi - lo < 1e-3 || std::abs(den) < 1e-12) {
      r.problems.push_back("sensor " + layout.sensors[i] +
                           ": the sequence does not move it (it needs poses with different angles)");
      continue;
    }
    const double a = (count * sxy - sx * sy) / den, b = (sy - a * sx) / count;
    if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(den)) {
      r.problems.push_back("sensor " + layout.sensors[i] +
                           ": the fit is not finite (its raw values are out of any glove's range)");
      continue;
    }
    if (std::abs(a) < 1e-9) {
      r.problems.push_back("sensor " + layout.sensors[i] + ": its readings do not change with the pose");
      continue;
    }
    r.gain[i] = a;
    r.offset[i] = -b / a;
    residual(i, a, r.offset[i], count, "the poses were not held, or the sensor is broken");
  }
  r.ok = r.problems.empty();
  return r;
}

std::vector<double> raw_for_sensor_angles(const GloveLayout& layout, std::span<const double> sensor_angles) {
  std::vector<double> raw(layout.sensors.size(), 0.0);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const double a = i < sensor_angles.size() && std::isfinite(sensor_angles[i]) ? sensor_angles[i] : 0.0;
    raw[i] = a / layout.gain[i] + layout.offset[i];
  }
  return raw;
}

}  // namespace ulna::hand
