// ulna — the control cycle's last stage: the commands become joint torques. The arm: the
// seed's claim 2, inertia-scheduled computed torque (the geometric simulator's mass
// properties set the gains: the same closed-loop bandwidth in every configuration), or a
// fixed-gain PD plus gravity tuned for the worst case; the wrist yaw and the hand: servos.
#pragma once

#include <cstdint>
#include <limits>

#include "ulna/control/interlock_brake.hpp"

namespace ulna::control {

enum class Gains : std::uint8_t { kFixed, kScheduled };

struct TorqueConfig {
  Gains gains = Gains::kScheduled;
  double bandwidth_hz = 6.0;              ///< closed-loop natural frequency of the arm joints [Hz]
  double acceleration_feedforward = 0.0;  ///< scheduled: weight of M(q) times the commanded acceleration
  double damping_ratio = 1.0;
  /// Motors that close their own PD loop on these gains (a real robot's, e.g. Unitree's;
  /// docs/unitree.md, "Gains"): the scheduled law's per-joint stiffness kp M_kk [N m/rad] stays
  /// within motor_kp_max over the arm's joint ranges (the largest M_kk of the configurations
  /// sampled), and each joint's stiffness times stiffness_error [rad] within its effort limit:
  /// the bandwidth is lowered until they hold, at the same damping ratio; the law keeps its
  /// shape, M(q) (kp e + kd ė). The gains sent to a motor are within motor_kp_max and
  /// motor_kd_max [N m s/rad], the rest of the law's damping through the feed-forward at each
  /// measured state (Controller::motor_commands). Infinite: no cap.
  double motor_kp_max = std::numeric_limits<double>::infinity();
  double motor_kd_max = std::numeric_limits<double>::infinity();
  double stiffness_error = 0.1;
  double wrist_yaw_kp = 20.0, wrist_yaw_kd = 0.6;  ///< [N m/rad], [N m s/rad]
  double finger_kp = 3.0, finger_kd = 0.04;
};

/// The arm's errors this cycle: e = q_cmd - q, ed = v_cmd - qd, the commanded acceleration.
struct ArmErrors {
  Vec6 e, ed, acc;
};

/// Inertia-scheduled computed torque: M(q) (ff acc + kp e + kd ed) + h + g [N m].
inline Vec6 scheduled_torque(const TorqueConfig& c, double kp, double kd, const ArmDynamics& d, const ArmErrors& x) noexcept {
  return d.mp.M * (c.acceleration_feedforward * x.acc + kp * x.e + kd * x.ed) + d.h + d.mp.gravity;
}

/// Fixed-gain PD plus gravity [N m].
inline Vec6 fixed_torque(const std::array<double, kArmDof>& kp, const std::array<double, kArmDof>& kd, const ArmDynamics& d,
                         const ArmErrors& x) noexcept {
  Vec6 t;
  for (int k = 0; k < kArmDof; ++k) t[k] = kp[k] * x.e[k] + kd[k] * x.ed[k];
  t += d.mp.gravity;
  return t;
}

/// A joint servo (the wrist yaw, a finger) [N m].
constexpr double servo(double kp, double kd, double e, double ed) noexcept { return kp * e + kd * ed; }

}  // namespace ulna::control
