// ulna — real operators: the operator's arm is not the robot's. Calibration of the operator
// (shoulder centre, the tracker's mounting on the forearm, arm lengths) and retargeting of
// the operator's arm onto the robot's, both closed form (docs/operators.md).
//
// Frames: W the tracker system's world frame, with ulna's axes (X forward, Y left, Z up);
// C an optional torso reference (a chest tracker) — the shoulder centres are fixed in C,
// so they move with the operator; without one, C = W. T the forearm tracker; F the forearm
// frame (origin at the elbow centre, z along the forearm toward the elbow).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "ulna/arm_kinematics.hpp"

namespace ulna::op {

/// One operator arm, as calibrated.
struct OperatorArm {
  Eigen::Vector3d p_CS = Eigen::Vector3d::Zero();      ///< shoulder centre in C [m]
  Eigen::Vector3d p_TE = Eigen::Vector3d(0, 0, 0.25);  ///< elbow centre in the tracker frame [m]
  Eigen::Vector3d axis_T = Eigen::Vector3d::UnitZ();   ///< forearm axis (toward the elbow) in T
  /// The forearm frame's x in T: "forward" with the arm hanging, palm facing backward (the
  /// robot's q = 0), which sets the zero of the forearm roll.
  Eigen::Vector3d x_T = Eigen::Vector3d::UnitX();
  double upper_arm = 0.30;  ///< shoulder centre to elbow centre [m]

  /// Tracker origin to elbow centre [m] (the "forearm length").
  double forearm() const noexcept { return p_TE.norm(); }
  /// Elbow centre to the wrist point (the axis point level with the tracker) [m].
  double forearm_axial() const noexcept { return p_TE.dot(axis_T); }
  /// Distance of the tracker origin from the forearm axis [m].
  double mounting_offset() const noexcept { return (p_TE - p_TE.dot(axis_T) * axis_T).norm(); }
  /// R_TF: the forearm frame in the tracker frame (z = the axis, x = x_T made perpendicular
  /// to it).
  Eigen::Matrix3d R_TF() const noexcept;
};

struct OperatorModel {
  std::array<OperatorArm, 2> arms;  ///< [0] right, [1] left
  bool torso_reference = false;     ///< shoulders are given in a chest frame C, not in W
};

/// A human arm's plausible lengths [m]: the upper arm and the tracker-to-elbow distance.
inline constexpr double kMinArmLength = 0.05, kMaxArmLength = 1.0;
/// A calibration a person could have: finite, arm lengths within [kMinArmLength,
/// kMaxArmLength], shoulders within 1 m of the chest reference (or 3 m of the tracker
/// system's origin), forearm axes and roll references not zero nor parallel. Returns null, or
/// what is wrong ("right.upper_arm = 0 m is not ...").
const char* validate(const OperatorModel& m) noexcept;

/// One calibration sample of one arm: the tracker pose, and the torso pose if there is one.
struct CalibrationSample {
  Pose X_WT;
  std::optional<Pose> X_WC;
};

struct ArmCalibration {
  OperatorArm arm;
  double rms_m = 0.0;             ///< RMS of the elbow's distance from the fitted sphere [m]
  double conditioning = 0.0;      ///< condition number of the normal equations
  bool axis_from_twists = false;  ///< the forearm axis came from forearm twists (else: through the tracker)
  int samples = 0;
  std::vector<std::string> problems;  ///< why the sequence is not good enough
  bool ok = false;
};

/// Least squares: the elbow centre, fixed in the tracker frame, moves on a sphere about the
/// shoulder centre, fixed in C. Needs upper-arm rotations (the shoulder) and elbow bends
/// (the elbow); forearm twists give the forearm axis.
ArmCalibration calibrate_arm(const std::vector<CalibrationSample>& samples);

enum class RetargetMode : std::uint8_t { kPosture, kPosition };

struct RetargetOptions {
  RetargetMode mode = RetargetMode::kPosture;
  double scale = 0.0;  ///< position mode: operator-to-robot scale; 0 = the arm-length ratio
};

struct RetargetResult {
  Pose X_ST;               ///< the robot's tracker pose in its shoulder frame: exact for the robot arm
  bool clamped = false;    ///< position mode: the target was outside the robot's workspace
  Eigen::Vector3d p_SE_S;  ///< the robot elbow [m]
};

/// Retargets one tracker sample of arm `side` onto the robot arm `robot` (closed form).
///   posture:  the robot's upper arm points where the operator's does (shoulder -> elbow) and
///             its forearm has the operator forearm's orientation, whatever the size difference;
///   position: the robot's wrist goes to the operator's wrist (from the shoulder) times the
///             scale, the elbow on its swivel circle nearest the operator's elbow direction,
///             the forearm roll the operator's; a target out of reach is clamped to the
///             workspace boundary.
/// `p_CS_measured`: the shoulder centre this sample's torso reference measured (in C), used
/// instead of the calibration's fixed one when given.
RetargetResult retarget(const OperatorModel& op, int side, const ArmParams& robot, const Pose& X_WT,
                        const std::optional<Pose>& X_WC, const RetargetOptions& options,
                        const Eigen::Vector3d* p_CS_measured = nullptr) noexcept;

/// The operator's elbow centre and upper-arm direction (in C axes) for a sample.
Eigen::Vector3d operator_elbow_C(const OperatorArm& arm, const Pose& X_WT, const std::optional<Pose>& X_WC) noexcept;

}  // namespace ulna::op
