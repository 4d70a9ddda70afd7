// ulna — the seed's arm: forward kinematics and the elbow-first inverse.
//
// Frames (docs/kinematics.md has the derivation):
//   S  shoulder frame of one arm, origin at the shoulder joint centre; X forward,
//      Y from the right shoulder toward the left shoulder, Z up. Both arms use the
//      same axis directions; only the origin differs.
//   E  elbow joint centre.
//   T  tracker (sensor) frame = forearm frame placed at the wrist end; its z axis
//      points from the wrist back toward the elbow.
//
// Right arm, joint angles q1..q5 [rad], upper-arm length e1, forearm length e2 [m]:
//   R_ST   = Ry(q1) Rx(q2) Rz(q3) Ry(q4) Rz(q5)
//   p_SE_S = Ry(q1) Rx(q2) (0, 0, -e1)
//   p_ST_S = p_SE_S + Ry(q1) Rx(q2) Rz(q3) Ry(q4) (0, 0, -e2)
// The left arm is the mirror image across the XZ plane: with M = diag(1, -1, 1),
//   p_left(q) = M p_right(q),  R_left(q) = M R_right(q) M.
//
// Everything in this header is fixed-size, allocation-free and noexcept.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <string_view>

namespace ulna {

enum class Side : std::uint8_t { kRight = 0, kLeft = 1 };

constexpr std::string_view to_string(Side s) noexcept { return s == Side::kRight ? "right" : "left"; }

/// Number of arm joints: q1..q5 from the tracker, q6 (wrist pitch) from the glove.
inline constexpr int kArmDof = 6;
/// Number of arm joints the forearm tracker determines (q1..q5).
inline constexpr int kTrackedDof = 5;

/// Joint indices into an ArmAngles vector.
enum ArmJoint : int {
  kShoulderPitch = 0,  // q1, about Y
  kShoulderRoll = 1,   // q2, about X (right arm; -X on the left)
  kShoulderYaw = 2,    // q3, about the upper arm (Z; -Z on the left)
  kElbow = 3,          // q4, about Y; 0 = straight, negative = bent
  kForearmRoll = 4,    // q5, about the forearm (Z; -Z on the left)
  kWristPitch = 5,     // q6, about Y of the forearm frame at the wrist
};

/// Joint name suffixes; the full name is "{right,left}_" + suffix, used everywhere in ulna.
inline constexpr std::array<std::string_view, kArmDof> kArmJointSuffix = {"shoulder_pitch", "shoulder_roll", "shoulder_yaw",
                                                                          "elbow",          "forearm_roll",  "wrist_pitch"};

/// Arm joint angles q1..q6 [rad] (6).
using ArmAngles = std::array<double, kArmDof>;

/// Rigid pose of a frame B in a frame A: R_AB (3x3, orthonormal) and p_AB_A [m].
struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

/// Joint limits [rad]. The default is the seed's unique branch with no further
/// restriction: q1, q3, q5, q6 in [-pi, pi], q2 in [-pi/2, pi/2], q4 in [-pi, 0].
struct JointLimits {
  ArmAngles lower;
  ArmAngles upper;

  /// The mathematical branch of docs/kinematics.md; clamps nothing the IK can return.
  static JointLimits branch() noexcept;
  /// Human-like limits (degrees in docs/kinematics.md), for an arm without a model file.
  static JointLimits human() noexcept;
};

/// Parameters of one arm.
struct ArmParams {
  double upper_arm = 0.30;  ///< e1: shoulder centre to elbow centre [m]
  double forearm = 0.25;    ///< e2: elbow centre to the tracker origin / wrist centre [m]
  Side side = Side::kRight;
  JointLimits limits = JointLimits::branch();
  /// |elbow| may differ from e1 by this much before the input is called inconsistent [m].
  double length_tolerance = 1e-6;
  /// Below this sine of the singular angle (elbow straight, cos q2 = 0) the undetermined
  /// angle is taken from the previous solution [-].
  double singular_tolerance = 1e-10;
};

/// Every frame of the arm in the shoulder frame S (7 poses).
struct ArmFrames {
  Pose shoulder_pitch;  ///< after q1, origin at the shoulder
  Pose shoulder_roll;   ///< after q2
  Pose upper_arm;       ///< after q3 (shoulder yaw); its -z axis points to the elbow
  Pose elbow;           ///< after q4, origin at the elbow centre
  Pose forearm;         ///< after q5, origin at the elbow centre
  Pose tracker;         ///< forearm orientation at the wrist end (the tracker frame T)
  Pose hand;            ///< after q6 (wrist pitch), origin at the wrist centre
};

/// Forward kinematics of every joint frame, in the shoulder frame. noexcept, no allocation.
ArmFrames forward_kinematics(const ArmParams& arm, const ArmAngles& q) noexcept;

/// The tracker pose X_ST only (the seed's equation 2).
Pose tracker_pose(const ArmParams& arm, const ArmAngles& q) noexcept;

/// Elbow position p_SE_S [m] for q1, q2 (q[0], q[1]).
Eigen::Vector3d elbow_position(const ArmParams& arm, const ArmAngles& q) noexcept;

// ---------------------------------------------------------------------------------------
// Inverse kinematics
// ---------------------------------------------------------------------------------------

/// Outcome of one solve, most severe last. `flags` holds every condition that applied.
enum class IkStatus : std::uint8_t {
  kOk = 0,            ///< exact and unique
  kSingular = 1,      ///< a singular configuration; the free angle came from the previous solve
  kClamped = 2,       ///< at least one joint was clamped to its limits (see clamped_mask)
  kInconsistent = 3,  ///< |elbow| != e1: no arm of lengths e1, e2 takes this pose (see residual)
  kInvalidInput = 4,  ///< NaN/Inf, a non-orthonormal rotation or a position whose norm overflows: nothing was solved
  kNotConverged = 5,  ///< (chains, include/ulna/arm_chain.hpp) no start converged within the iteration bound
};

std::string_view to_string(IkStatus s) noexcept;

/// Bit flags, one per IkStatus other than kOk.
enum IkFlag : std::uint8_t {
  kFlagSingularElbow = 1u << 0,     ///< elbow straight (or fully folded): only q3 +- q5 defined
  kFlagSingularShoulder = 1u << 1,  ///< upper arm along +-Y (cos q2 = 0): q1 undetermined
  kFlagClamped = 1u << 2,
  kFlagInconsistent = 1u << 3,
  kFlagInvalid = 1u << 4,
};

struct IkResult {
  ArmAngles q{};                                     ///< q1..q5 solved; q6 copied from the input [rad]
  Eigen::Vector3d p_SE_S = Eigen::Vector3d::Zero();  ///< elbow used (on the sphere of radius e1) [m]
  double residual = 0.0;                             ///< |measured elbow| - e1 [m]; 0 for a pose the arm can take
  double sin_elbow = 0.0;                            ///< |sin q4| [-]: distance from the straight-elbow singularity
  double cos_shoulder = 0.0;                         ///< cos q2 [-]: distance from the shoulder singularity
  IkStatus status = IkStatus::kOk;
  std::uint8_t flags = 0;         ///< IkFlag bits
  std::uint8_t clamped_mask = 0;  ///< bit i set: joint i was clamped

  bool ok() const noexcept { return status != IkStatus::kInvalidInput; }
};

/// The elbow-first closed-form inverse, stateless (docs/kinematics.md).
///
/// X_ST is the tracker pose in the shoulder frame of `arm.side`. `previous` supplies the
/// undetermined angle at singular configurations and, when a joint's limits span more
/// than 2 pi, the representative nearest to it; q6 is copied from it. On invalid input
/// the result holds `previous` unchanged.
IkResult solve_ik(const ArmParams& arm, const Pose& X_ST, const ArmAngles& previous) noexcept;

/// Stateful solver: carries the previous solution for continuity through singularities.
class ArmIkSolver {
 public:
  explicit ArmIkSolver(const ArmParams& arm, const ArmAngles& initial = {}) noexcept : arm_(arm), previous_(initial) {}

  /// Solves for X_ST; on success the result becomes the previous solution.
  IkResult solve(const Pose& X_ST) noexcept {
    IkResult r = solve_ik(arm_, X_ST, previous_);
    if (r.ok()) previous_ = r.q;
    return r;
  }

  void reset(const ArmAngles& q) noexcept { previous_ = q; }
  const ArmAngles& previous() const noexcept { return previous_; }
  const ArmParams& params() const noexcept { return arm_; }

 private:
  ArmParams arm_;
  ArmAngles previous_;
};

// ---------------------------------------------------------------------------------------
// Helpers shared with the rest of ulna
// ---------------------------------------------------------------------------------------

/// The mirror M = diag(1, -1, 1) across the robot's XZ plane.
inline Eigen::Matrix3d mirror_xz() noexcept { return Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal(); }

/// Elementary rotations [rad].
Eigen::Matrix3d rot_x(double a) noexcept;
Eigen::Matrix3d rot_y(double a) noexcept;
Eigen::Matrix3d rot_z(double a) noexcept;

/// Checks that every entry is finite and R is a rotation (|R^T R - I| <= tol, det > 0).
/// Returns nullptr when valid, otherwise a static message saying why not.
const char* validate_pose(const Pose& X, double orthonormal_tol = 1e-6) noexcept;

/// Angle error between two rotations [rad] (the angle of R_a^T R_b).
double rotation_distance(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) noexcept;

}  // namespace ulna
