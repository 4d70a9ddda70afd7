// ulna — a Unitree robot behind Unitree's low-level interface as ulna's Robot
// (docs/unitree.md): G1 over the hg messages, H1 over the go ones (Board). Its motors run
// their own PD loop, so the controller's torques go out split into per-joint kp, kd scheduled
// from the geometric simulator's mass properties and a feed-forward tau
// (control::Controller::motor_commands), on rt/arm_sdk (the arms, blended with the robot's own
// balance controller) or rt/lowcmd, CRC-sealed, at the robot's 500 Hz; G1's Dex3 hands on
// rt/dex3/{left,right}/cmd. The state comes from rt/lowstate (positions, velocities,
// estimated torques, the IMU; CRC checked) and rt/dex3/{left,right}/state.
//
// The safety logic is unitree::Supervisor (plain code, tested on a fake clock): the weight
// ramp, damping within state_timeout of a lost LowState, the limits.
//
// step() does the robot's I/O (Fast DDS take and write); the control cycle itself stays the
// controller's, real-time as before.
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ulna/robot.hpp"
#include "unitree/dex3_touch.hpp"
#include "unitree/supervisor.hpp"

namespace unitree_hg::msg::dds_ {
class HandState_;  // idl/unitree_hg.idl
}  // namespace unitree_hg::msg::dds_

namespace ulna::unitree {

struct UnitreeRobotOptions {
  SupervisorConfig supervisor;
  Family family = Family::kHg;       ///< the messages, and with them the robot: hg G1, go H1
  int domain = 0;                    ///< the robot's DDS domain (G1: 0)
  double period = 0.002;             ///< one step(): the robot's 500 Hz [s]
  double first_state_timeout = 5.0;  ///< the constructor waits this long for rt/lowstate [s]
  bool dry_run = false;              ///< compute and log every command, publish none
  std::string command_log;           ///< JSON Lines of the commands (every log_every-th); empty: none
  int log_every = 10;                ///< 50 Hz at 500 Hz
  bool hands = true;                 ///< the Dex3 hands' topics, when the model has their joints
  double release_hold = 0.1;         ///< [s] the released command repeated after the ramp out
  /// [s] arm_sdk: weight-0 commands (the robot keeps its own controller) from when ulna's writer
  /// has matched the robot's reader until the weight starts to ramp. Discovery is not
  /// symmetric: the robot's (best-effort) reader may learn of ulna's writer later, and drops
  /// what comes before; what it loses then is these, never the start of the ramp.
  double discovery_grace = 1.5;
  Dex3TouchConfig dex3;  ///< the Dex3's pressure arrays as the model's touch sensors
};

class UnitreeRobot final : public Robot {
 public:
  /// `info`: the model's joints (command order, limits). Joins the DDS domain, waits for the
  /// first LowState (throws std::runtime_error naming the domain and what to check if none
  /// comes); no command is sent before engage, which the first step() does.
  /// Refuses (std::invalid_argument) a model that is not the family's robot (joint_motors).
  UnitreeRobot(RobotInfo info, UnitreeRobotOptions options);
  ~UnitreeRobot() override;

  const RobotInfo& info() const noexcept override { return info_; }
  /// Seconds since construction (the host's steady clock).
  double time() const noexcept override;
  std::span<const double> joint_positions() const noexcept override { return q_; }
  std::span<const double> joint_velocities() const noexcept override { return qd_; }
  /// The model's hand touch sensors from the Dex3's pressure arrays (dex3_touch.hpp) [N]; zero
  /// where no hand state came, and on a model or robot without them.
  std::span<const double> touch() const noexcept override { return touch_; }
  /// Pure torques (kp = kd = 0).
  void command_torques(std::span<const double> tau) noexcept override;
  /// Position targets through the motors' PD at hold gains (kp 40, kd 1 N m s/rad; hands 1.5, 0.1).
  void command_positions(std::span<const double> q) noexcept override;
  bool takes_motor_commands() const noexcept override { return true; }
  void command_motors(const MotorCommands& c) noexcept override;
  /// Publishes the command built from the last one given, in the supervisor's phase (engaging
  /// on the first call), and takes the states that arrived.
  void step() noexcept override;
  bool render(std::string_view camera, Image& out, std::string* error = nullptr) override;
  /// Faulted (damping) and, on arm_sdk, the weight ramped out: the robot's own controller has
  /// the arms. On lowcmd never: the damping goes on until the run's end (the robot hangs).
  bool faulted_and_released() const noexcept override { return sup_.phase() == Phase::kDamping && sup_.handed_back(time()); }

  /// The end of the run: the arm_sdk weight ramps out over weight_ramp holding the last
  /// command (lowcmd: nothing to ramp), then the released command (weight 0) goes on for
  /// release_hold, paced at the period. In damping (a fault) on arm_sdk: the damping goes on
  /// until the weight has ramped out (Supervisor::weight), then the same release_hold. Blocks
  /// for up to damping_hold + weight_ramp + release_hold.
  void release();

  /// The motors' estimated torques [N m] (robot order), the IMU (w, x, y, z; rad/s; m/s^2).
  std::span<const double> estimated_torques() const noexcept { return tau_est_; }
  const std::array<double, 4>& imu_quaternion() const noexcept { return imu_q_; }
  const Supervisor& supervisor() const noexcept { return sup_; }
  /// What happened: the counts, the phase and fault, the state gaps (docs/unitree.md).
  nlohmann::json report() const;
  /// release(), with `cut_short` asked before every command: true ends the release there, the
  /// ramp unfinished (a second stop request: docs/teleoperation.md, "How a run ends"). Returns
  /// whether it was done to the end.
  bool release(const std::function<bool()>& cut_short);

 private:
  struct Dds;
  void create_endpoints();
  void await_robot();
  void preroll();
  void take_states(double now) noexcept;
  void on_hand_state(double now, int hand, const unitree_hg::msg::dds_::HandState_& h) noexcept;
  template <class State>
  void on_body_state(double now, const State& m) noexcept;
  /// hg: a driven motor's error code (motorstate) is a fault (`hand` -1 body, 0/1 a Dex3's).
  template <class MotorStates>
  void check_motor_faults(const MotorStates& ms, int hand) noexcept;
  nlohmann::json motor_fault_json() const;
  void publish(double now) noexcept;

  RobotInfo info_;
  UnitreeRobotOptions o_;
  Supervisor sup_;
  const Board& board_;
  std::vector<JointMotor> motors_;
  std::vector<HeldMotor> held_;  ///< the board's held motors the model lacks, at their engagement position
  std::unique_ptr<Dds> dds_;
  std::vector<double> q_, qd_, touch_, tau_est_;
  std::vector<double> cmd_q_, cmd_qd_, cmd_kp_, cmd_kd_, cmd_ff_;  ///< the last command (robot order)
  std::vector<MotorFields> fields_;
  std::array<double, 4> imu_q_{1, 0, 0, 0};
  std::uint8_t mode_machine_ = 0;
  std::array<bool, 2> hand_present_{false, false};
  std::array<long, 2> hand_states_{0, 0};
  std::array<Dex3TouchSlots, 2> touch_slots_{};
  std::array<long, 2> pressure_rejected_{0, 0};  ///< taxels rejected (non-finite, out of range)
  std::array<long, 2> pressure_arrays_{0, 0};    ///< arrays in the last accepted hand state
  long hand_commands_ = 0, published_ = 0, steps_ = 0;
  long preroll_published_ = 0;                    ///< weight-0 commands of the discovery grace (in published_)
  bool preroll_ = false;                          ///< in the discovery grace: publish() sends the body's weight-0 command
  double max_kp_sent_ = 0.0, max_kd_sent_ = 0.0;  ///< the body's driven motors [N m/rad], [N m s/rad]
  int first_warning_motor_ = -1;                  ///< the JointMotor index of the first warning bit (-1 none)
  std::uint32_t first_warning_code_ = 0;
  std::ofstream log_;
  std::string dds_threads_;         ///< the DDS threads' scheduling
  const char* second_writer_ = "";  ///< the first topic seen with two writers at once ("": none)
  double t0_ = 0.0;
};

}  // namespace ulna::unitree
