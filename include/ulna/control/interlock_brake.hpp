// ulna — the control cycle's interlock brake: when an external supervisor stops the arms
// (the control node, when the geometry node is lost), each arm stops along its path as fast
// as its actuators allow. A braking reference starts at the measured state and decelerates
// without turning, as hard as the derated effort limits permit (with the tracking law's own
// torque included; at most `deceleration`); a stiff computed-torque law follows it and holds
// where it ends; the torque moves there within `torque_rise` (bumpless). The wrist yaw holds
// the hand against gravity and the arm's deceleration. And "speed limited by stopping": with
// stop_within > 0 each arm's speed is kept to what such a stop ends within stop_within of its
// cause (docs/distributed.md).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <span>

#include "ulna/control/shaping.hpp"
#include "ulna/control/side.hpp"
#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::control {

using Vec6 = Eigen::Matrix<double, 6, 1>;

struct InterlockConfig {
  double deceleration = 1000.0;    ///< the largest braking deceleration [rad/s^2]
  double effort_fraction = 0.9;    ///< arm: the braking torque stays within this fraction of the effort limits
  double torque_rise = 0.002;      ///< arm: the torque moves to braking over this time (bumpless) [s]
  double wrist_yaw_damping = 2.0;  ///< wrist yaw while braking: its kd times this
  double bandwidth_hz = 40.0;      ///< arm servo bandwidth following the braking reference [Hz]
  /// Speed limited by stopping: > 0, each arm's speed is kept to what the interlock could stop
  /// within stop_within [s] of its cause, stop_detection [s] of which the supervisor needs to
  /// notice it; never below stop_min_speed. 0: off (one process, where the check cannot be lost).
  double stop_within = 0.0;
  double stop_detection = 0.0;
  double stop_min_speed = 0.2;   ///< [rad/s]
  double short_duration = 0.25;  ///< released sooner, tracking resumes at once; later, after a new velocity ramp [s]
};

/// One arm's braking state.
struct BrakeState {
  bool braking = false;         ///< the arm follows its braking reference
  int cycle = 0;                ///< cycles since braking began
  double stop_alpha = 1e3;      ///< how hard the arm could brake along its commanded direction [rad/s^2]
  Vec6 offset = Vec6::Zero();   ///< the torque the arm had when braking began, beyond the braking law's [N m]
  double yaw_offset = 0.0;      ///< the wrist yaw's torque then, beyond holding the hand [N m]
  double fade = 0.0;            ///< 1 -> 0 over the torque rise: how much of those offsets is left
  Vec6 a_brake = Vec6::Zero();  ///< the arm's braking acceleration this cycle [rad/s^2]
};

/// The interval of decelerations alpha along u (|u|_inf = 1) for which the torques
/// f - alpha m (m = M u) stay within [t_lo, t_hi], intersected with [0, cap]; lo > hi when no
/// alpha does (a joint beyond its window whatever the others do).
struct AlphaRange {
  double lo = 0.0, hi = 0.0;
  double best() const noexcept { return lo <= hi ? hi : lo; }  // infeasible: the least that helps
};
template <class V>
AlphaRange path_deceleration(const V& m, const V& f, const V& t_lo, const V& t_hi, double cap) noexcept {
  AlphaRange r{0.0, cap};
  for (int k = 0; k < static_cast<int>(m.size()); ++k) {
    if (std::abs(m[k]) < 1e-12) continue;
    const double x = (f[k] - t_hi[k]) / m[k], y = (f[k] - t_lo[k]) / m[k];
    r.lo = std::max(r.lo, std::min(x, y));
    r.hi = std::min(r.hi, std::max(x, y));
  }
  r.lo = std::min(r.lo, cap);
  return r;
}

/// The arm's dynamics at the measured state.
struct ArmDynamics {
  const geometry::ArmMassProperties& mp;  ///< M (6x6), gravity
  const Vec6& h;                          ///< Coriolis and centrifugal torques [N m]
};

/// What the arm's brake needs of this cycle (robot-order vectors; J the side's joints).
struct BrakeInputs {
  std::span<const double> q, qd, tau_prev;  ///< measured [rad], [rad/s]; last torques [N m]
  const Vec6& limit;                        ///< the derated effort limits [N m]
  double kp, kd;                            ///< the braking servo's gains [1/s^2], [1/s]
  double yaw_hold0;                         ///< the wrist yaw's holding torque at rest [N m]
};

/// Under the interlock, after shaping: the arm's commands go back to the last cycle's (its
/// braking reference advances in brake_arm), the wrist's and hand's commanded velocities go to
/// 0 at `deceleration`.
void brake_commands(const InterlockConfig& c, const SideJoints& J, double period, CommandVectors& cmd) noexcept;

/// The arm's torques under the interlock [N m]; advances the braking reference (the arm's
/// commands in cmd) by one period. On the first braking cycle the reference starts at the
/// measured state (arm and wrist yaw).
Vec6 brake_arm(const InterlockConfig& c, BrakeState& b, const ArmDynamics& d, const SideJoints& J, const BrakeInputs& in,
               double period, CommandVectors& cmd) noexcept;

/// How hard the arm could brake now along its commanded velocity u [rad/s^2]: the speed
/// limit of the next cycle (stop_speed).
double stop_deceleration(const InterlockConfig& c, const ArmDynamics& d, const Vec6& u, const Vec6& limit) noexcept;

/// The arm speed an interlock can stop in time [rad/s]: detection, the torque's rise and
/// ease-out, a cycle of transport each way, then braking at `alpha`.
inline double stop_speed(const InterlockConfig& c, double alpha, double period) noexcept {
  const double braking = c.stop_within - c.stop_detection - 2.0 * c.torque_rise - 2.0 * period;
  return std::max(alpha * braking, c.stop_min_speed);
}

}  // namespace ulna::control
