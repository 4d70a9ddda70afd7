// ulna — the control device (the seed's 30): one control cycle.
//
//   latest samples -> validated -> filtered -> elbow-first IK / glove -> joint limits ->
//   velocity, acceleration and start-up limits -> interference prediction on the commanded
//   next configuration (avoidance) -> inertia-scheduled torques -> the robot
//
// (the stages, each a file, in the order step() runs them: stages.hpp).
//
// step() is the real-time cycle: no allocation, no exceptions, no locks, no I/O
// (tests/control/test_realtime_cycle.cpp proves it). Everything is allocated in the
// constructor. Units: SI; frames: each arm's tracker pose in its shoulder frame.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ulna/arm_chain.hpp"
#include "ulna/arm_kinematics.hpp"
#include "ulna/control/avoidance.hpp"
#include "ulna/control/input_check.hpp"
#include "ulna/control/interlock_brake.hpp"
#include "ulna/control/mode_machine.hpp"
#include "ulna/control/neck.hpp"
#include "ulna/control/retarget.hpp"
#include "ulna/control/shaping.hpp"
#include "ulna/control/side.hpp"
#include "ulna/control/stages.hpp"
#include "ulna/control/targets.hpp"
#include "ulna/control/torque_laws.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/hand/force_feedback.hpp"
#include "ulna/operator_input.hpp"
#include "ulna/robot.hpp"

namespace ulna::control {

/// The cycle's configuration: one block per stage, in the order the cycle runs them.
struct ControlConfig {
  double period = 0.001;          ///< control period [s]
  ModeConfig mode;                ///< Stage::kModeMachine: each side's mode from the freshness of its input
  TrackerCheckConfig tracker;     ///< Stage::kInputGate: tracker samples validated
  GloveCheckConfig glove;         ///< ... glove samples validated
  FilterConfig filter;            ///< Stage::kRetarget: One Euro filter, then the elbow-first IK
  ShapingConfig shaping;          ///< Stage::kTargets, kShaping: targets within the limits, shaped commands
  AvoidanceConfig avoidance;      ///< Stage::kAvoidance: interference avoidance on the commanded configuration
  InterlockConfig interlock;      ///< the interlock brake, and speed limited by stopping
  TorqueConfig torque;            ///< Stage::kTorqueLaws: the torque laws
  NeckConfig neck;                ///< Stage::kNeck, a robot with a neck: the head samples' checks, its shaping and servo
  hand::FeedbackConfig feedback;  ///< touch -> glove force feedback
};

/// Counts of everything that happened, since reset().
struct ControlCounters {
  long cycles = 0;
  InputCounts tracker;        ///< tracker samples (input_gate.hpp); their staleness is the mode machine's
  long stale_holds = 0;       ///< episodes of holding for stale input
  long safe_stops = 0;        ///< episodes of safe stop
  InputCounts glove;          ///< glove samples; a dropout: stale for mode.stale_stop (the hand opens after a safe stop)
  InputCounts head;           ///< head samples (a robot with a neck); a dropout: stale for mode.stale_hold (the neck holds)
  long avoidance_stops = 0;   ///< episodes of avoidance stopping an approaching motion (an arm's or the neck's)
  long slowed_cycles = 0;     ///< cycles with an approaching motion scaled down
  long stopped_cycles = 0;    ///< cycles with an approaching motion stopped
  long nan_commands = 0;      ///< non-finite torques computed (should stay 0); never sent: the side holds instead
  long command_faults = 0;    ///< episodes of a side's command turning non-finite: it holds, then resumes as after a safe stop
  long state_invalid = 0;     ///< cycles whose measured state (q, qd, the robot's time) was not finite or time ran back
  long interlocks = 0;        ///< episodes of the external interlock (set_interlock)
  long interlock_cycles = 0;  ///< cycles under the interlock
  double max_step_rad = 0;    ///< largest change of a joint command in one cycle [rad]
  double max_step_nm = 0;     ///< largest change of a joint torque in one cycle [N m]
};

/// The robot's neck: its joints' robot indices in chain order, and the chain (chain.n = 0: none).
struct NeckSetup {
  NeckChain chain;
  std::array<int, kMaxNeckJoints> joints{};
  /// Joints named as a neck's that are not one (more than three, not one chain): why, and
  /// chain.n = 0 (the robot loads; its neck is not driven).
  std::string problem;
};

/// Where the controller's joints are in the robot's joint vector, and the model.
///
/// A side joint the robot does not have (H1's forearm roll, wrist and hand; G1's fourth and
/// fifth fingers) has the index joint_info.size(): the controller keeps a virtual joint there,
/// fixed at 0, of unit inertia, that no torque reaches.
struct ControlSetup {
  std::array<ArmParams, 2> arms;     ///< [0] right, [1] left (from the model)
  std::array<SideJoints, 2> joints;  ///< robot joint index of each side joint (joint_info.size(): none)
  /// Arms that are not the seed's: each side's chain and how the seed's targets map onto it
  /// (include/ulna/arm_chain.hpp); empty: the seed's arm, solved in closed form.
  std::array<std::optional<ArmChain>, 2> chains;
  std::array<SeedMap, 2> seed_maps;
  std::vector<JointInfo> joint_info;                  ///< the robot's joints (limits, effort)
  const geometry::GeometryModel* geometry = nullptr;  ///< outlives the controller
  std::vector<int> robot_to_config;                   ///< robot joint -> geometry configuration index
  std::vector<double> config0;                        ///< the configuration of everything else
  /// Robot touch-sensor index per side: thumb, index, middle, ring, little, palm (-1: none).
  std::array<std::array<int, hand::kFingers + 1>, 2> touch{};
  /// The neck, where the robot has one (find_neck): the head samples aim it.
  NeckSetup neck;
};

class Controller {
 public:
  /// Allocates everything; tunes the fixed-gain baseline for the worst case (the smallest
  /// joint inertia over sampled configurations). Throws std::invalid_argument on a bad setup.
  Controller(const ControlConfig& config, ControlSetup setup);

  /// Engages from the robot's current joint positions q (robot order): commands start there.
  void reset(std::span<const double> q, double t) noexcept;
  /// As reset(), keeping the counters: a robot that came back (rejoin) after being lost.
  void reengage(std::span<const double> q, double t) noexcept;

  /// One control cycle at time t: reads the operator slots and the robot's state and touch
  /// sensors [N], writes torques (robot order, [N m]) and the force feedback slots.
  void step(double t, std::span<const double> q, std::span<const double> qd, std::span<const double> touch, OperatorSlots& slots,
            std::span<double> tau) noexcept;

  /// The torque laws alone (Stage::kTorqueLaws): the torques (robot order, [N m]) that track given shaped commands (robot
  /// order: q_cmd [rad], v_cmd [rad/s], a_cmd [rad/s²]) at the measured state, by the same laws
  /// and limits as step(): an episode's recorded commands re-applied (ulna episode replay).
  /// The operator stages, the avoidance and the interlock do not run; a non-finite command or
  /// torque holds the side as in step(). Real-time like step().
  void follow(double t, std::span<const double> q, std::span<const double> qd, std::span<const double> q_cmd,
              std::span<const double> v_cmd, std::span<const double> a_cmd, std::span<double> tau) noexcept;

  /// An external supervisor's stop (include/ulna/control/interlock_brake.hpp): while engaged,
  /// each arm stops along its path at the effort limits and then holds, the wrist yaw and hand
  /// joints' commanded velocities go to 0 at `interlock.deceleration`, whatever the operator
  /// does (counted in `interlocks`). The sides' modes go on following the input underneath; on
  /// release tracking resumes at once, after a new velocity ramp if the interlock lasted longer
  /// than `interlock.short_duration` (the operator may have moved far meanwhile). Used by the
  /// control node when the geometry node, which checks the measured configuration for
  /// interference, is lost or reports interference.
  void set_interlock(bool engaged) noexcept;
  bool interlock() const noexcept { return interlock_; }

  /// This cycle's torques split for motors that run their own PD loop (a real robot's motor
  /// boards, ulna::MotorCommands): per joint the gains kp [N m/rad], kd [N m s/rad] of the law
  /// that computed its torque (the scheduled law's diagonal, kp M_kk and kd M_kk: the seed's
  /// claim 2 on the motor; the fixed gains; the servos' gains) and the feed-forward
  /// tau_ff = tau - kp (q_cmd - q) - kd (v_cmd - qd) [N m] (gravity, Coriolis, the inertia's
  /// coupling), so that at the measured state q, qd the motor applies exactly `tau`; between
  /// commands its own PD keeps the stiffness. A braking or holding side (the interlock, a
  /// command fault) gets kp = kd = 0 and tau_ff = tau. All spans robot order (n); `tau` is what
  /// step() or follow() wrote. Real-time.
  void motor_commands(std::span<const double> q, std::span<const double> qd, std::span<const double> tau, std::span<double> kp,
                      std::span<double> kd, std::span<double> tau_ff) const noexcept;

  /// The scheduled law's gains per unit inertia, kp [1/s²] and kd [1/s]: the bandwidth's, or
  /// lower where config.torque caps the motors' gains.
  double scheduled_kp() const noexcept { return kp_; }
  double scheduled_kd() const noexcept { return kd_; }
  const ControlCounters& counters() const noexcept { return counters_; }
  const ControlConfig& config() const noexcept { return config_; }
  /// The retargeted operator target and the shaped command, robot order [rad].
  std::span<const double> targets() const noexcept { return std::span<const double>(target_).first(n_); }
  std::span<const double> commands() const noexcept { return std::span<const double>(q_cmd_).first(n_); }
  /// The shaped command's velocity and acceleration, robot order [rad/s], [rad/s²].
  std::span<const double> command_velocities() const noexcept { return std::span<const double>(v_cmd_).first(n_); }
  std::span<const double> command_accelerations() const noexcept { return std::span<const double>(a_cmd_).first(n_); }
  SideMode mode(int side) const noexcept { return side_[side].mode.mode; }
  /// What a side in its safe stop still waits for (the mode machine's resume count).
  ResumeNeed resume_need(int side) const noexcept { return control::resume_need(config_.mode, side_[side].mode); }
  bool latched(int side) const noexcept { return side_[side].mode.latched; }
  /// The avoidance scale applied to each side this cycle (1 free, 0 stopped).
  double avoidance_scale(int side) const noexcept { return avoidance_.scale(side); }
  /// Predicted minimum distance per category at the commanded configuration [m].
  const std::array<double, geometry::kCategories>& predicted_min_distance() const noexcept {
    return avoidance_.predicted_min_distance();
  }
  /// Fixed-gain baseline stiffness and damping of the arm joints, per side [N m/rad], [N m s/rad].
  const std::array<std::array<double, kArmDof>, 2>& fixed_kp() const noexcept { return fixed_kp_; }
  const geometry::GeometryData& predicted() const noexcept { return avoidance_.predicted(); }
  /// Whether a sample was accepted for side this cycle, and the last accepted (filtered) pose.
  const Pose& tracker_pose(int side) const noexcept { return side_[side].arm.filtered; }
  bool has_tracker(int side) const noexcept { return side_[side].tracker.have_good; }
  /// The force feedback sent to side's glove this cycle.
  const hand::FeedbackCommand& feedback(int side) const noexcept { return feedback_[side].command(); }
  /// The neck (chain.n = 0: none); whether it follows the head now (an accepted sample, not
  /// stale, no interlock), and the head's residual the last solve left [rad].
  const NeckSetup& neck() const noexcept { return setup_.neck; }
  /// A robot joint's name (robot order).
  const std::string& joint_name(int i) const noexcept { return setup_.joint_info[static_cast<std::size_t>(i)].name; }
  bool neck_following() const noexcept { return neck_.following() && !interlock_; }
  double neck_residual() const noexcept { return neck_.residual; }

 private:
  /// One side's state: each stage's own.
  struct SideState {
    ModeState mode;                                        ///< Stage::kModeMachine
    std::uint64_t tracker_version = 0, glove_version = 0;  ///< the slots' last versions read
    TrackerTrack tracker;                                  ///< Stage::kInputGate
    GloveTrack glove;                                      ///< Stage::kInputGate, and the glove's targets
    ArmTarget arm;                                         ///< Stage::kRetarget
    BrakeState brake;                                      ///< the interlock brake
    bool faulted = false;                                  ///< in a command-fault episode (ends when the side tracks again)
    int fault_episodes = 0;                                ///< since engaging
  };

  void read_tracker(int s, OperatorSlots& slots, double t, bool& good_now) noexcept;
  void read_glove(int s, OperatorSlots& slots, double t) noexcept;
  /// The input gate to shaping (Stage::kInputGate .. kShaping) for one side: its mode, targets and shaped commands.
  void side_commands(int s, double t, OperatorSlots& slots) noexcept;
  /// Stage::kTorqueLaws for one side: the arm's law (or its brake), the wrist yaw, the hand.
  void side_torques(int s, std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept;
  void arm_torques(int s, const ArmDynamics& d, std::span<const double> q, std::span<const double> qd,
                   std::span<double> tau) noexcept;
  /// A side whose computed torques or commands are not finite: the commands re-anchor at the
  /// measured position (else the last finite command, within the limits), a moving joint's
  /// stop starts from its measured velocity, the side enters a safe stop, and it holds with
  /// the fixed-gain law plus gravity at the held configuration; a joint without a finite
  /// measurement gets gravity only (arm) or its last finite torque (never zero torque).
  void fault_hold(int s, std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept;
  /// The last checks before the robot: limits, steps, the last finite torques.
  void finish_torques(std::span<double> tau) noexcept;
  void feedback_out(double t, std::span<const double> touch, OperatorSlots& slots) noexcept;
  /// The neck: its head sample validated and solved, its commands shaped (Stage::kNeck).
  void neck_commands(double t, OperatorSlots& slots) noexcept;
  /// The neck's servo about its gravity hold (Stage::kTorqueLaws), or its hold on a non-finite value.
  void neck_torques(std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept;
  /// The wrist yaw's torque holding the hand while the arm accelerates at a_arm [N m]
  /// (the measured configuration).
  double wrist_yaw_braking_torque(int s, const Vec6& a_arm) const noexcept;
  /// Lowers kp_, kd_ until the scheduled gains kp M_kk, kd M_kk stay within the motor caps at
  /// the largest sampled M_kk (TorqueConfig::motor_kp_max).
  void cap_motor_gains(const std::array<Vec6, 2>& m_max) noexcept;
  void write_config(std::span<const double> robot_q, std::vector<double>& config) const noexcept;
  /// The robot's values (n) into buf (n + 1, the virtual joint 0).
  std::span<const double> extended(std::span<const double> v, std::vector<double>& buf) const noexcept;
  CommandVectors commands_view() noexcept { return {q_cmd_, v_cmd_, a_cmd_, q_prev_, v_prev_}; }

  ControlConfig config_;
  ControlSetup setup_;
  std::array<SideState, 2> side_;
  ControlCounters counters_;
  double t_engage_ = 0.0, t_last_ = 0.0;
  bool interlock_ = false;
  std::array<int, 2> yaw_joint_{-1, -1};  ///< each wrist yaw in the geometric model
  std::array<Vec6, 2> brake_limit_{};     ///< the arm joints' derated effort limits [N m]
  std::array<std::array<double, kGloveValues>, 2> glove_lower_{}, glove_upper_{};  ///< each glove value's joint range [rad]
  double interlock_since_ = 0.0;
  std::vector<double> target_, tvel_, q_cmd_, v_cmd_, a_cmd_, q_prev_, v_prev_, tau_prev_;
  std::vector<double> q_safe_;                  ///< each joint's last finite command (fault_hold's fallback) [rad]
  std::vector<double> q_in_, qd_in_, tau_out_;  ///< the robot's q, qd and the torques, plus the virtual joint (n + 1)
  std::vector<double> pd_kp_, pd_kd_;           ///< each joint's gains in this cycle's law (motor_commands; n + 1)
  std::size_t n_ = 0;                           ///< the robot's joints
  std::vector<double> config_buf_;
  geometry::GeometryData geo_meas_;
  Avoidance avoidance_;
  std::array<std::array<double, kArmDof>, 2> fixed_kp_{}, fixed_kd_{};
  double kp_ = 0, kd_ = 0, kp_brake_ = 0, kd_brake_ = 0;
  std::array<hand::ForceFeedback, 2> feedback_;
  NeckInput neck_;                                         ///< the head's input stage (neck.hpp)
  std::array<int, kMaxNeckJoints> neck_geometry_joint_{};  ///< each neck joint in the geometric model
  bool neck_faulted_ = false;
};

/// The robot joint of each side joint by name (kSideJoints: q1..q6, the wrist yaw, the 20 hand
/// joints in ulna::kHandJoints order); empty: the robot has no such joint.
using SideJointNames = std::array<std::string, kSideJoints>;
/// ulna's own names: "{side}_shoulder_pitch", ..., "{side}_wrist_yaw", "{side}_thumb_cmc_abduction", ...
SideJointNames seed_joint_names(Side side);

/// The setup for a robot and its geometric model, by joint names. `arms` come from the robot
/// model. Throws std::invalid_argument naming a joint that is named and missing.
ControlSetup make_setup(const RobotInfo& robot, const geometry::GeometryModel& geometry, const std::array<ArmParams, 2>& arms,
                        std::span<const double> config0, const std::array<SideJointNames, 2>& names);
/// ... with ulna's own names (seed_joint_names).
ControlSetup make_setup(const RobotInfo& robot, const geometry::GeometryModel& geometry, const std::array<ArmParams, 2>& arms,
                        std::span<const double> config0);

/// The robot's neck by name: joints whose names end in {neck,head}_{yaw,pan,pitch,tilt,roll}
/// (any case and prefix, with or without "_joint": neck_yaw, head_tilt, Booster T1's
/// AAHead_yaw), ordered from the torso out; their axes at rest (`config0`, the neck at 0) in B.
/// None found: chain.n = 0; more than three or not one chain: chain.n = 0 and `problem` says
/// so. Throws std::invalid_argument only for a joint the geometric model lacks.
NeckSetup find_neck(const RobotInfo& robot, const geometry::GeometryModel& geometry, std::span<const double> config0);

}  // namespace ulna::control
