// ulna — the robot's neck as the operator's head aims it (docs/xr.md, "The neck").
//
// The operator's head orientation in the torso reference C (HeadSample: identity looking
// straight ahead, level) is the rotation the robot's head should have from its rest
// orientation, in the robot's torso frame B. A neck is one to three hinge joints in one
// chain from the torso out (any axes), found by name (neck_yaw, neck_pitch, neck_roll or
// head_*, with or without "_joint"). With its axes u_k at rest, in B, the head turns by
//   R(θ) = exp([u_1] θ_1) exp([u_2] θ_2) exp([u_3] θ_3)     (product of exponentials)
// A three-joint neck follows the whole orientation; one of one or two joints aims the head's
// forward axis (B's X at rest: where the cameras look), which is exact for a yaw-pitch neck
// (the head's roll is what it cannot follow). Solved by damped Gauss-Newton from the last
// solution within the joints' limits: a few iterations of a 3 x 3 system, no allocation.
//
// Validation as for every operator input (docs/hardening.md): a sample is finite, a unit
// quaternion, within max_gaze of straight ahead (the operator turned away: rejected, counted,
// the neck holds), time moving on, at a plausible turn rate (a lone jump rejected, a jump
// that jump_confirm consistent samples confirm re-anchors).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <span>

#include "ulna/control/input_gate.hpp"
#include "ulna/control/retarget.hpp"
#include "ulna/operator_input.hpp"

namespace ulna::control {

/// A neck has at most this many joints.
inline constexpr int kMaxNeckJoints = 3;

struct NeckConfig {
  double max_velocity = 3.0;       ///< [rad/s]
  double max_acceleration = 30.0;  ///< [rad/s^2]
  double kp = 20.0, kd = 1.0;      ///< the servo about the head's gravity hold [N m/rad], [N m s/rad]
  double max_gaze = 1.75;          ///< a head looking further than this from straight ahead is rejected [rad] (100 degrees)
  double turn_rate = 15.0;         ///< fastest plausible head rotation [rad/s]
  double jump_angle = 0.5;         ///< allowed beyond what turn_rate explains [rad]
  int jump_confirm = 5;            ///< consistent samples after a jump that re-anchor the track
};

/// The neck's joints in chain order (the torso's side first): their axes at rest in the
/// torso frame B (unit), their limits [rad].
struct NeckChain {
  int n = 0;
  std::array<Eigen::Vector3d, kMaxNeckJoints> axis_B{};
  std::array<double, kMaxNeckJoints> lower{}, upper{};
};

/// The head's rotation from rest at joint angles theta (n of them) [rad].
Eigen::Matrix3d neck_rotation(const NeckChain& chain, std::span<const double> theta) noexcept;

/// The joint angles (within the limits) that turn the head to R_target: its orientation for a
/// three-joint neck, its forward axis for one of one or two; `theta` is the start and the
/// result. Returns the residual: the angle between the head's forward axis and the target's
/// (n <= 2) or between the two orientations (n = 3) [rad].
double solve_neck(const NeckChain& chain, const Eigen::Matrix3d& R_target, std::array<double, kMaxNeckJoints>& theta) noexcept;

/// The head input's track: the last accepted orientation, a pending jump.
struct HeadTrack {
  bool have = false, stale = false;
  double t_seen = -1e9;   ///< controller time the last accepted sample arrived [s]
  double t_stamp = -1e9;  ///< its time stamp [s]
  Eigen::Quaterniond last = Eigen::Quaterniond::Identity(), candidate = Eigen::Quaterniond::Identity();
  JumpConfirm jump;
};

/// Checks a head sample arriving at controller time t against the track (updated when it is accepted).
InputVerdict check_head(const NeckConfig& c, HeadTrack& track, const HeadSample& sample, double t) noexcept;

/// The neck's input stage, as the arms' input gate and retargeting are theirs: its state.
struct NeckInput {
  HeadTrack track;                             ///< the head input, gated (check_head)
  PoseFilter filter;                           ///< its orientation, One Euro filtered as a tracker's
  std::uint64_t version = 0;                   ///< the head slot's last version read
  std::array<double, kMaxNeckJoints> theta{};  ///< the joint angles the head asks for [rad]
  double residual = 0.0;                       ///< what the last solve left [rad] (solve_neck)
  double t_ramp = -1e9;                        ///< when the neck last began to follow (its velocity ramp restarts) [s]
  bool following() const noexcept { return track.have && !track.stale; }
};

/// The head slot read at controller time t: a new sample gated (counted in `counts`), filtered
/// (a re-anchored track starts the filter afresh) and solved to `in.theta`. The input goes stale
/// `stale_hold` [s] after its last accepted sample (the neck holds where it is commanded, the
/// head's weight held); it follows again once samples come back, at once after a short gap,
/// its velocity limit ramped up from 0 (`in.t_ramp` = t) after the first sample or a gap longer
/// than `stale_stop` [s] (an arm's safe stop). Returns whether the neck follows the head now.
bool read_head(const NeckConfig& c, const FilterConfig& filter, double stale_hold, double stale_stop, const NeckChain& chain,
               LatestValue<HeadSample>& slot, double t, NeckInput& in, InputCounts& counts) noexcept;

}  // namespace ulna::control
