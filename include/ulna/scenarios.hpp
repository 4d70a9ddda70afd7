// ulna — scripted operators: named scenarios generated in code, and the session type that
// session files (docs/formats.md) and scenarios share.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "ulna/operator_input.hpp"

namespace ulna {

/// One sample from the operator unit.
struct OperatorEvent {
  enum class Type : std::uint8_t { kTracker, kGlove, kTorso };
  double t = 0.0;  ///< when it arrives [s]
  Type type = Type::kTracker;
  int side = 0;  ///< 0 right, 1 left
  TrackerSample tracker;
  GloveSample glove;
  /// The tracker pose is in the tracker system's world frame W (an operator calibration
  /// retargets it), not in the robot's shoulder frame.
  bool world = false;
  Pose torso;  ///< kTorso: the chest reference X_WC
  /// kTorso: the shoulder centres measured in C at this sample ([0] right, [1] left; a
  /// motion-capture skeleton's, or a body tracker's), which then replace the calibration's
  /// fixed ones for this sample's arms; false: none measured.
  bool has_shoulders = false;
  std::array<Eigen::Vector3d, 2> shoulders_C{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
};

/// The shoulder centre of `side` that a torso sample measured, or nullptr (use the calibration's).
inline const Eigen::Vector3d* measured_shoulder(const OperatorEvent* torso, int side) noexcept {
  return torso && torso->has_shoulders ? &torso->shoulders_C[static_cast<std::size_t>(side)] : nullptr;
}

/// A recorded or scripted operator: events in time order.
struct Session {
  std::string name;
  std::string description;
  double duration = 0.0;  ///< [s]
  std::vector<OperatorEvent> events;
  /// Read from a file (io::read_session): its samples' lines, the lines skipped (bad ones) and
  /// the first reasons ("line n: why", at most kSessionSkipReasons); 0 for a scenario.
  long lines_read = 0;
  long lines_skipped = 0;
  std::vector<std::string> skip_reasons;
};
inline constexpr std::size_t kSessionSkipReasons = 10;

struct ScenarioOptions {
  double tracker_rate = 100.0;  ///< [Hz]
  double glove_rate = 100.0;    ///< [Hz]
  double position_noise = 0.0;  ///< tracker noise, standard deviation per axis [m]
  double rotation_noise = 0.0;  ///< tracker noise, standard deviation of the angle [rad]
  unsigned seed = 1;
  /// grasp: the operator's right-arm postures (q1..q6 and the wrist yaw [rad], the seed's arm)
  /// above the object, at it and lifting it, solved for the robot's own hand and scene
  /// (sim::grasp_postures); empty: solved for ulna's hand and the bundled scene's cube.
  std::vector<std::array<double, 7>> grasp;
};

/// The scenarios: reach, wave, cross-arms, clap, fast-reach, grasp, glitch.
std::vector<std::string> scenario_names();
/// A one-line description of a scenario.
std::string scenario_description(std::string_view name);

/// Generates a scenario for an operator whose arms are `arms` (robot-sized: the tracker
/// poses are the forward kinematics of the operator's joint motion, plus noise). Throws
/// std::invalid_argument for an unknown name.
Session make_scenario(std::string_view name, const std::array<ArmParams, 2>& arms, const ScenarioOptions& options = {});

/// The glove's hand joint angles for a hand closure c in [0, 1] (0 open, 1 fist).
std::array<double, kHandJoints> hand_closure(double c) noexcept;

}  // namespace ulna
