// ulna — the simulated Unitree robot's own controller and rt/arm_sdk (docs/unitree.md, "The
// simulated G1 behind Unitree's interface"), as plain code on plain data with the time passed
// in: `ulna node robot --protocol unitree-hg|unitree-go` runs it, and
// tests/unitree/test_unitree_sim_arm_sdk.cpp drives it on a fake clock.
//
//   rt/arm_sdk (LowCmd_) ─▶ CRC checked; the weight (the board's weight slot's q) clamped to
//   0..1; a non-finite weight, or a non-finite field of a motor arm_sdk may command: the
//   command dropped, counted; a leg slot with a non-zero field: counted (leg_fields_ignored),
//   ignored. Per motor arm_sdk may command (G1: 12-28; H1: 6, 12-19), w the weight:
//       tau = w (tau_c + kp_c (q_c - q_m) + kd_c (dq_c - dq_m)) + (1 - w) own
//       own = bias + hold_kp (q_hold - q_m) - hold_kd dq_m
//   bias: the joint's gravity and velocity torques (MuJoCo's qfrc_bias); q_hold the measured
//   pose when the weight rose from 0, and again where it came back to 0 (it holds where it
//   took back). Every other motor (a leg): leg_kp (q_start - q_m) - leg_kd dq_m + bias, the
//   simulator's stand-in for a balance controller, never arm_sdk. No valid arm_sdk command for
//   command_timeout: the weight decays to 0 at release_rate (the controller takes back).
//
//   The first valid rt/lowcmd puts the robot in low-level mode to the end (SimulatedMotors):
//   the motor boards (motor_boards.hpp) run every motor, arm_sdk commands are counted and
//   ignored — a robot whose own controller is released takes no arm_sdk.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "unitree/motor_boards.hpp"
#include "unitree/supervisor.hpp"

namespace ulna::unitree {

struct OnBoardConfig {
  double command_timeout = 0.1;  ///< [s] without a valid arm_sdk command: the weight decays
  double release_rate = 2.0;     ///< [1/s] the weight's decay after command_timeout (1 → 0 in 0.5 s)
  double hold_kp = 60.0;         ///< [N m/rad] the arms' hold (the gains of Unitree's arm_sdk example)
  double hold_kd = 1.5;          ///< [N m s/rad]
  double leg_kp = 300.0;         ///< [N m/rad] the legs' stand-in hold at the start pose
  double leg_kd = 10.0;          ///< [N m s/rad]
};

struct OnBoardCounts {
  long received = 0;    ///< arm_sdk commands
  long crc_bad = 0;     ///< dropped for their CRC
  long non_finite = 0;  ///< dropped for a non-finite weight or arm_sdk motor field
  long applied = 0;
  long leg_fields_ignored = 0;  ///< applied commands with a non-zero field in a leg slot (ignored)
  long timeouts = 0;            ///< episodes of no valid arm_sdk command for command_timeout
  double weight_max = 0.0;      ///< the largest weight applied
  double weight_last = 0.0;     ///< the last command's weight (clamped)
};

class OnBoardController {
 public:
  /// `motor_to_joint`: robot joint per motor index (-1 none); `effort_limit` [N m] and
  /// `q_start` [rad]: per robot joint.
  OnBoardController(const Board& board, std::vector<int> motor_to_joint, std::vector<double> effort_limit,
                    std::span<const double> q_start, OnBoardConfig config = {});

  /// An arm_sdk command arrived at time t [s]; whether it was applied.
  bool on_command(double t, const LowCommand& m) noexcept;
  /// The weight acting at time t: the last valid command's, decaying after command_timeout.
  double weight(double t) const noexcept;
  /// The robot joints' torques at t for the measured q, dq and the bias torques (robot order).
  void torques(double t, std::span<const double> q, std::span<const double> dq, std::span<const double> bias,
               std::span<double> tau) noexcept;
  /// The pose the controller holds, per robot joint [rad].
  std::span<const double> hold() const noexcept { return hold_; }
  const OnBoardCounts& counts() const noexcept { return counts_; }

 private:
  bool leg_fields(const LowCommand& m) const noexcept;
  double motor_torque(std::size_t motor, std::size_t joint, double w, double q, double dq, double bias) const noexcept;

  const Board& board_;
  std::vector<int> map_;
  std::vector<double> limit_, hold_;
  OnBoardConfig config_;
  LowCommand last_;
  double w_cmd_ = 0.0, w_prev_ = 0.0, t_last_ = 0.0;
  bool have_ = false, in_timeout_ = false;
  OnBoardCounts counts_;
};

/// The simulated robot's motors behind both channels: its own controller serving rt/arm_sdk
/// until the first valid rt/lowcmd, the motor boards alone from then on (low-level mode; the
/// arm_sdk commands that come after are counted and ignored), damping latched on an alarm.
class SimulatedMotors {
 public:
  SimulatedMotors(const Board& board, const std::vector<int>& motor_to_joint, const std::vector<double>& effort_limit,
                  std::span<const double> q_start, MotorBoardConfig boards = {}, OnBoardConfig onboard = {});

  template <class Cmd>
  void on_lowcmd(double t, const Cmd& m) noexcept {
    boards_.on_command(t, low_command(m));
  }
  template <class Cmd>
  void on_arm_sdk(double t, const Cmd& m) noexcept {
    on_arm_sdk(t, low_command(m));
  }
  void on_arm_sdk(double t, const LowCommand& m) noexcept;
  void torques(double t, std::span<const double> q, std::span<const double> dq, std::span<const double> bias,
               std::span<double> tau) noexcept;
  /// Damping from now until the end, whatever commands arrive on either channel (an alarm).
  void latch_damping() noexcept {
    latched_ = true;
    boards_.latch_damping();
  }
  /// Whether the motor boards run every motor (a valid lowcmd came, or damping is latched).
  bool low_level() const noexcept { return latched_ || boards_.commanded(); }

  const MotorBoards& boards() const noexcept { return boards_; }
  const OnBoardController& onboard() const noexcept { return onboard_; }
  /// arm_sdk commands that came in low-level mode (ignored: the lowcmd drives every motor).
  long arm_sdk_ignored() const noexcept { return arm_sdk_ignored_; }

 private:
  MotorBoards boards_;
  OnBoardController onboard_;
  bool latched_ = false;
  long arm_sdk_ignored_ = 0;
};

}  // namespace ulna::unitree
