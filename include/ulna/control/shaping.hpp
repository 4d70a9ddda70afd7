// ulna — the control cycle's shaping (Stage::kShaping, stages.hpp): the joint targets become smooth commands. Each joint
// follows its target critically damped at shaping_hz, within velocity and acceleration
// limits; the velocity limit ramps up from 0 at a side's start and after a safe stop.
#pragma once

#include <algorithm>
#include <span>

#include "ulna/control/side.hpp"
#include "ulna/robot.hpp"

namespace ulna::control {

struct ShapingConfig {
  double arm_max_velocity = 6.0;        ///< [rad/s]
  double arm_max_acceleration = 60.0;   ///< [rad/s^2]
  double hand_max_velocity = 6.0;       ///< [rad/s]
  double hand_max_acceleration = 80.0;  ///< [rad/s^2]
  double ramp_time = 1.0;               ///< from a side's first sample and after a safe stop: the velocity limit ramps from 0 [s]
  double shaping_hz = 8.0;              ///< the command follows the target critically damped at this [Hz]
  double limit_margin = 0.01;           ///< targets stay this far inside the joint limits [rad]
  double hand_open_rate = 0.2;          ///< after a safe stop with the glove lost, the hand opens this slowly [rad/s]
};

/// The velocity limit's ramp at t, in [0, 1]: from 0 at `since` (a start, a safe stop's end) to
/// 1 ramp_time later.
inline double velocity_ramp(const ShapingConfig& c, double t, double since) noexcept {
  return std::clamp((t - since) / std::max(c.ramp_time, 1e-9), 0.0, 1.0);
}

/// A target within its joint's limits, limit_margin inside them (a quarter of the range at most).
inline double within_limits(const ShapingConfig& c, const JointInfo& j, double x) noexcept {
  const double m = std::min(c.limit_margin, 0.25 * (j.upper - j.lower));
  return std::clamp(x, j.lower + m, j.upper - m);
}

/// Follows a moving target (position x_t, velocity v_t) with a critically damped
/// second-order response of natural frequency w, within velocity and acceleration limits:
/// a = w^2 (x_t - q) + 2 w (v_t - v). Continuous velocity, bounded acceleration, no lag for a
/// target moving at constant velocity, no overshoot for a step within the limits (a step so
/// large that it saturates amax overshoots a little). A velocity limit lowered below the
/// current velocity is reached within amax.
inline void shape_joint(double x_t, double v_t, double& q, double& v, double& a, double w, double vmax, double amax,
                        double dt) noexcept {
  a = std::clamp(w * w * (x_t - q) + 2.0 * w * (v_t - v), -amax, amax);
  const double v_new = std::clamp(v + a * dt, std::min(-vmax, v + amax * dt), std::max(vmax, v - amax * dt));
  a = (v_new - v) / dt;
  q += v_new * dt;
  v = v_new;
}

/// The joint commands of one side (robot-order vectors; J its joints), one period on: the
/// previous commands saved in q_prev, v_prev; `ramp` in [0, 1] scales the velocity limits,
/// `arm_speed_cap` caps the arm joints' (the speed an interlock could stop) [rad/s].
struct CommandVectors {
  std::span<double> q, v, a, q_prev, v_prev;  ///< commands [rad], [rad/s], [rad/s^2] and the last cycle's
};
void shape_side(const ShapingConfig& c, const SideJoints& J, std::span<const double> target, std::span<const double> tvel,
                double ramp, double arm_speed_cap, double period, CommandVectors cmd) noexcept;

}  // namespace ulna::control
