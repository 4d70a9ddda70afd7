// ulna — the data glove (the seed's 20): sensor layouts, calibration, and the map from raw
// sensor values to human hand joint angles to robot hand joint targets.
//
//   raw (n sensors) --gain, offset--> sensor angles --sensor_to_human--> human joints (22)
//   --human_to_robot (linear, with coupling)--> robot joint targets, clamped to the limits
//
// Every stage is data (GloveLayout, RobotHandMap), so another glove (an 18-sensor glove,
// joint angles from a hand tracker) or another robot hand (four fingers, a coupled DIP) is
// a configuration, not code: docs/hands.md.
#pragma once

#include <Eigen/Core>

#include <span>
#include <string>
#include <vector>

#include "ulna/operator_input.hpp"

namespace ulna::hand {

/// Human hand joints: wrist pitch, wrist yaw, then the 20 joints in ulna::kHandJoints order.
inline constexpr int kHumanJoints = 2 + kHandJoints;
/// Names: "wrist_pitch", "wrist_yaw", "thumb_cmc_abduction", ..., "little_dip".
const std::vector<std::string>& human_joint_names();
int human_joint_index(const std::string& name) noexcept;

struct GloveLayout {
  std::string name;
  std::vector<std::string> sensors;  ///< (n)
  std::vector<double> gain;          ///< (n) sensor angle per raw unit [rad/unit]
  std::vector<double> offset;        ///< (n) raw value at zero angle [unit]
  Eigen::MatrixXd sensor_to_human;   ///< (kHumanJoints x n)
  /// Calibration poses: name -> the sensor angles [rad] that pose produces (n; NaN = free).
  std::vector<std::pair<std::string, std::vector<double>>> poses;
  /// The sensors read angles (a hand tracker's): their gain is known, so a sensor the poses hold
  /// at one angle only still gets its offset fitted (a raw glove's needs two angles).
  bool gain_known = false;

  int sensor_index(const std::string& name) const noexcept;
};

/// The built-in layouts: "cyberglove-22" (per finger MCP, PIP, DIP; abduction between
/// neighbouring fingers; thumb rotation, MCP, IP, abduction; palm arch; wrist pitch and
/// yaw), "cyberglove-18" (no DIP sensors: DIP follows PIP by 2/3), "joint-angles" (22 human
/// joint angles straight from a hand tracker, gain 1, offset 0), "webxr-hand" (the same 22 angles
/// measured from a WebXR tracked hand's 25 joint poses: include/ulna/hand/webxr_hand.hpp).
GloveLayout builtin_layout(const std::string& name);
/// The "webxr-hand" layout's thumb CMC rest angles (abduction, flexion) [rad]: its offsets.
inline constexpr double kWebXrThumbRest[2] = {0.45, 0.35};
std::vector<std::string> builtin_layout_names();

/// The robot hand a glove drives: robot joint names (without the side prefix), the linear map
/// from human joints, and the joint limits. A joint named as a human joint ("wrist_pitch",
/// "index_pip", ...) drives that slot of the GloveSample; the others ("hand_thumb_0_joint" on
/// Unitree's Dex3-1) take the hand slots left free, in the map's order: the controller drives
/// the robot joints "{side}_" + name in the same order (docs/hands.md).
struct RobotHandMap {
  std::vector<std::string> joints;  ///< (m) e.g. "wrist_pitch", "index_pip"
  Eigen::MatrixXd human_to_robot;   ///< (m x kHumanJoints), the right hand's
  /// (m x kHumanJoints) the left hand's where it differs (a mirrored hand whose joints close the
  /// other way); empty: the same as the right's.
  Eigen::MatrixXd human_to_robot_left;
  Eigen::VectorXd offset;            ///< (m) [rad]
  std::vector<double> lower, upper;  ///< (m) [rad]
};

/// ulna's hand: the wrist pitch and yaw and all 20 joints driven one to one.
RobotHandMap ulna_hand_map();

/// Each robot joint's GloveSample slot (0 wrist pitch, 1 wrist yaw, 2.. the hand; -1 none): by
/// its human name, else the next hand slot left free, in order (RobotHandMap).
std::vector<int> sample_slots(const RobotHandMap& robot);

/// Raw glove values to robot hand targets. map() is allocation-free and noexcept.
class GloveMapper {
 public:
  /// Throws std::invalid_argument when the sizes do not fit. The robot map must drive
  /// "wrist_pitch", "wrist_yaw" and the 20 hand joints of ulna's GloveSample (any it does
  /// not name stay 0).
  GloveMapper(GloveLayout layout, RobotHandMap robot);

  /// Human joint angles (kHumanJoints) for raw values (layout.sensors.size()).
  void human_angles(std::span<const double> raw, std::span<double> human) const noexcept;
  /// The robot targets for raw values, as the GloveSample the controller takes (`left`: the
  /// left hand's map).
  GloveSample map(double t, std::span<const double> raw, bool left = false) const noexcept;
  /// The robot targets before clamping (m) for human angles; and clamped.
  void robot_targets(std::span<const double> human, std::span<double> robot, bool clamp = true) const noexcept;

  const GloveLayout& layout() const noexcept { return layout_; }
  const RobotHandMap& robot() const noexcept { return robot_; }

 private:
  GloveLayout layout_;
  RobotHandMap robot_;
  std::vector<int> sample_slot_;  ///< robot joint -> 0 wrist pitch, 1 wrist yaw, 2.. hand, -1 none
  mutable Eigen::VectorXd angles_, human_, target_;
};

/// One labelled sample of a calibration sequence.
struct CalibrationSample {
  std::string pose;         ///< a pose the layout knows ("flat", "fist", ...)
  std::vector<double> raw;  ///< (n)
};

struct CalibrationResult {
  std::vector<double> gain, offset;   ///< (n) fitted (or the layout's, where a sensor could not be fitted)
  std::vector<double> residual;       ///< (n) RMS of the fitted angle against the pose's [rad]
  std::vector<int> samples;           ///< (n) samples used per sensor
  std::vector<std::string> problems;  ///< why the sequence is not good enough, per sensor
  bool ok = false;                    ///< every sensor fitted with residual below 5 degrees
};

/// Least-squares gain and offset per sensor from labelled poses: angle = gain (raw - offset).
/// A sensor needs samples from at least two poses with different angles (one, where the layout's
/// gain is known: its offset alone).
CalibrationResult calibrate(const GloveLayout& layout, const std::vector<CalibrationSample>& samples);

/// Raw values a glove of this layout (with its gain and offset) reads for human angles, for
/// synthetic sequences and tests: the least-squares inverse of the map (NaN-free).
std::vector<double> raw_for_sensor_angles(const GloveLayout& layout, std::span<const double> sensor_angles);

}  // namespace ulna::hand
