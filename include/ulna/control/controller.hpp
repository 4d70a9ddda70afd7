// ulna — the control device (the seed's 30): one control cycle.
//
//   latest samples -> validated -> filtered -> elbow-first IK / glove -> joint limits ->
//   velocity, acceleration and start-up limits -> interference prediction on the commanded
//   next configuration (avoidance) -> inertia-scheduled torques -> the robot.
//
// step() is the real-time cycle: no allocation, no exceptions, no locks, no I/O
// (tests/control/test_realtime_cycle.cpp proves it). Everything is allocated in the
// constructor. Units: SI; frames: each arm's tracker pose in its shoulder frame.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "ulna/arm_kinematics.hpp"
#include "ulna/control/one_euro.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/operator_input.hpp"
#include "ulna/robot.hpp"

namespace ulna::control {

/// Joints of one side, in the controller's per-side order (kSideJoints): q1..q6, wrist yaw,
/// the 20 hand joints (ulna::kHandJoints order).
inline constexpr int kSideJoints = kArmDof + 1 + kHandJoints;

enum class Gains : std::uint8_t { kFixed, kScheduled };

struct ControlConfig {
  double period = 0.001;             ///< control period [s]
  // --- input validation ---
  double stale_hold = 0.05;          ///< no good tracker sample for this long: hold [s]
  double stale_stop = 0.5;           ///< ... for this long: safe stop [s]
  double jump_distance = 0.05;       ///< allowed beyond what the operator's speed explains [m]
  double jump_angle = 0.5;           ///< ... in orientation [rad]
  double operator_speed = 3.0;       ///< fastest plausible forearm motion [m/s]
  double operator_turn_rate = 15.0;  ///< fastest plausible forearm rotation [rad/s]
  int jump_confirm = 5;              ///< consistent samples after a jump that re-anchor the track
  double workspace_margin = 0.10;    ///< a tracker further than e1 + e2 + this is rejected [m]
  double max_residual = 0.10;        ///< | |elbow| - e1 | beyond this is rejected [m]
  double resume_after = 0.3;         ///< good samples needed to leave a safe stop [s]
  // --- glove validation (the same rules as the tracker's: finite, in range, plausible rate) ---
  double glove_range_margin = 0.5;   ///< a glove value further than this outside its robot joint's limits is rejected [rad]
  double glove_max_rate = 40.0;      ///< fastest plausible finger or wrist motion [rad/s]
  double glove_jump = 0.5;           ///< allowed beyond what glove_max_rate explains [rad]
  int fault_latch = 3;               ///< after this many command-fault episodes a side stays in its safe stop until re-engaged
  bool filter = true;                ///< One Euro filtering of the tracker
  PoseFilter::Params filter_params;
  // --- command shaping ---
  double arm_max_velocity = 6.0;         ///< [rad/s]
  double arm_max_acceleration = 60.0;    ///< [rad/s^2]
  double hand_max_velocity = 6.0;        ///< [rad/s]
  double hand_max_acceleration = 80.0;   ///< [rad/s^2]
  double ramp_time = 1.0;                ///< from a side's first sample and after a safe stop: the velocity limit ramps from 0 [s]
  double shaping_hz = 8.0;               ///< the command follows the target critically damped at this [Hz]
  double limit_margin = 0.01;            ///< targets stay this far inside the joint limits [rad]
  // --- avoidance ---
  bool avoidance = true;
  double d_stop = 0.01;                  ///< approaching motion stops below this distance [m]
  double d_slow = 0.05;                  ///< ... is scaled down smoothly below this [m]
  double release_time = 0.05;            ///< the scale returns from 0 to 1 over at least this [s]
  // --- interlock (an external supervisor, e.g. a lost geometry node: set_interlock) ---
  // The arm joints stop along their path as fast as the actuators allow: a braking reference
  // from the measured state decelerates without turning, as hard as the effort limits permit
  // (at most interlock_deceleration), followed and then held by a stiff computed-torque law.
  // The wrist yaw holds the hand against gravity and against the arm's deceleration (its
  // coupling inertia), damped while the arm decelerates, then holds where it is. Hand joints:
  // their commanded velocity goes to 0 at interlock_deceleration.
  double interlock_deceleration = 1000.0; ///< the largest braking deceleration [rad/s^2]
  double interlock_effort_fraction = 0.9; ///< arm: the braking torque stays within this fraction of the effort limits
  double interlock_torque_rise = 0.002;   ///< arm: the torque moves to braking over this time (bumpless; at most the limit per this time) [s]
  double interlock_wrist_yaw_damping = 2.0;  ///< wrist yaw while braking: its kd times this
  double interlock_bandwidth_hz = 40.0;  ///< arm servo bandwidth following the braking reference [Hz]
  // Speed limited by stopping: > 0, each arm's speed is kept to what an interlock could stop
  // within stop_within [s] of its cause, stop_detection [s] of which the supervisor needs to
  // notice it (the control node: its geometry watchdog); the arm's braking deceleration is
  // estimated every cycle from the mass properties and effort limits. Never below
  // stop_min_speed. 0: off (one process, where the geometry check cannot be lost).
  double stop_within = 0.0;
  double stop_detection = 0.0;
  double stop_min_speed = 0.2;           ///< [rad/s]
  double interlock_short = 0.25;         ///< released sooner, tracking resumes at once; later, after a new velocity ramp [s]
  // --- control law ---
  Gains gains = Gains::kScheduled;
  double bandwidth_hz = 6.0;             ///< closed-loop natural frequency of the arm joints [Hz]
  double acceleration_feedforward = 0.0; ///< scheduled mode: weight of M(q) times the commanded acceleration
  double damping_ratio = 1.0;
  double wrist_yaw_kp = 20.0, wrist_yaw_kd = 0.6;  ///< [N m/rad], [N m s/rad]
  double finger_kp = 3.0, finger_kd = 0.04;
  // --- hands ---
  hand::FeedbackConfig feedback;         ///< touch -> glove force feedback
  double hand_open_rate = 0.2;           ///< after a safe stop with the glove lost, the hand opens this slowly [rad/s]
};

enum class SideMode : std::uint8_t { kWaiting, kTracking, kHolding, kSafeStop };
/// "waiting", "tracking", "holding", "safe_stop".
constexpr const char* to_string(SideMode m) noexcept {
  switch (m) {
    case SideMode::kWaiting: return "waiting";
    case SideMode::kTracking: return "tracking";
    case SideMode::kHolding: return "holding";
    case SideMode::kSafeStop: return "safe_stop";
  }
  return "?";
}

/// Counts of everything that happened, since reset().
struct ControlCounters {
  long cycles = 0;
  long samples = 0;          ///< tracker samples received
  long rejected = 0;         ///< tracker samples rejected (invalid + jumps + outside the workspace)
  long invalid = 0;          ///< NaN/Inf, not a rotation
  long outside = 0;          ///< outside the workspace or an impossible elbow
  long jumps = 0;            ///< jumps beyond the threshold
  long reanchors = 0;        ///< jumps confirmed by consistent samples (track re-anchored)
  long frozen = 0;           ///< samples whose time stamp did not advance (a stalled tracker)
  long stale_holds = 0;      ///< episodes of holding for stale input
  long safe_stops = 0;       ///< episodes of safe stop
  long glove_rejected = 0;   ///< glove samples rejected (invalid + outside + jumps)
  long glove_invalid = 0;    ///< NaN/Inf values or time stamp
  long glove_outside = 0;    ///< a value further than glove_range_margin outside its joint's limits
  long glove_jumps = 0;      ///< a value moved faster than glove_max_rate (+ glove_jump)
  long glove_frozen = 0;     ///< samples whose time stamp did not advance (a stalled glove)
  long glove_dropouts = 0;   ///< episodes of the glove going stale
  long avoidance_stops = 0;  ///< episodes of avoidance stopping an approaching motion
  long slowed_cycles = 0;    ///< cycles with an approaching motion scaled down
  long stopped_cycles = 0;   ///< cycles with an approaching motion stopped
  long nan_commands = 0;     ///< non-finite torques computed (should stay 0); never sent: the side holds instead
  long command_faults = 0;   ///< episodes of a side's command turning non-finite: it holds, then resumes as after a safe stop
  long state_invalid = 0;    ///< cycles whose measured state (q, qd, the robot's time) was not finite or time ran back
  long interlocks = 0;       ///< episodes of the external interlock (set_interlock)
  long interlock_cycles = 0; ///< cycles under the interlock
  double max_step_rad = 0;   ///< largest change of a joint command in one cycle [rad]
  double max_step_nm = 0;    ///< largest change of a joint torque in one cycle [N m]
};

/// Where the controller's joints are in the robot's joint vector, and the model.
struct ControlSetup {
  std::array<ArmParams, 2> arms;                         ///< [0] right, [1] left (from the model)
  std::array<std::array<int, kSideJoints>, 2> joints;    ///< robot joint index of each side joint
  std::vector<JointInfo> joint_info;                     ///< the robot's joints (limits, effort)
  const geometry::GeometryModel* geometry = nullptr;     ///< outlives the controller
  std::vector<int> robot_to_config;                      ///< robot joint -> geometry configuration index
  std::vector<double> config0;                           ///< the configuration of everything else
  /// Robot touch-sensor index per side: thumb, index, middle, ring, little, palm (-1: none).
  std::array<std::array<int, hand::kFingers + 1>, 2> touch{};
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
  void step(double t, std::span<const double> q, std::span<const double> qd, std::span<const double> touch,
            OperatorSlots& slots, std::span<double> tau) noexcept;

  /// An external supervisor's stop: while engaged, each arm stops along its path at the
  /// effort limits and then holds, the wrist yaw and hand joints' commanded velocities go to 0
  /// at `interlock_deceleration`, whatever the operator does (counted in `interlocks`). The sides' modes go on following the input underneath; on release
  /// tracking resumes at once, after a new velocity ramp if the interlock lasted longer than
  /// `interlock_short` (the operator may have moved far meanwhile). Used by the control node when the geometry node, which checks the
  /// measured configuration for interference, is lost or reports interference.
  void set_interlock(bool engaged) noexcept;
  bool interlock() const noexcept { return interlock_; }

  const ControlCounters& counters() const noexcept { return counters_; }
  const ControlConfig& config() const noexcept { return config_; }
  /// The retargeted operator target and the shaped command, robot order [rad].
  std::span<const double> targets() const noexcept { return target_; }
  std::span<const double> commands() const noexcept { return q_cmd_; }
  SideMode mode(int side) const noexcept { return side_[side].mode; }
  /// The avoidance scale applied to each side this cycle (1 free, 0 stopped).
  double avoidance_scale(int side) const noexcept { return side_[side].scale; }
  /// Predicted minimum distance per category at the commanded configuration [m].
  const std::array<double, geometry::kCategories>& predicted_min_distance() const noexcept { return predicted_min_; }
  /// Fixed-gain baseline stiffness and damping of the arm joints, per side [N m/rad], [N m s/rad].
  const std::array<std::array<double, kArmDof>, 2>& fixed_kp() const noexcept { return fixed_kp_; }
  const geometry::GeometryData& predicted() const noexcept { return geo_next_; }
  /// Whether a sample was accepted for side this cycle, and the last accepted (filtered) pose.
  const Pose& tracker_pose(int side) const noexcept { return side_[side].filtered; }
  bool has_tracker(int side) const noexcept { return side_[side].have_good; }
  /// The force feedback sent to side's glove this cycle.
  const hand::FeedbackCommand& feedback(int side) const noexcept { return feedback_[side].command(); }

 private:
  struct SideState {
    SideMode mode = SideMode::kWaiting;
    ArmIkSolver ik{ArmParams{}};
    PoseFilter filter;
    std::uint64_t tracker_version = 0, glove_version = 0;
    bool have_good = false, have_glove = false, glove_stale = false;
    double t_good = -1e9;          ///< time of the last accepted tracker sample (stamp)
    double t_seen = -1e9;          ///< controller time the last accepted sample arrived
    double t_resume_start = -1;    ///< first good sample after a safe stop
    double t_ramp = -1e9;          ///< when the side started tracking or left its last safe stop (the velocity ramp restarts)
    double t_glove = -1e9;
    Pose last_accepted, filtered;
    Pose jump_candidate;
    int jump_count = 0;
    std::array<double, 2 + kHandJoints> glove_candidate{};  ///< a glove jump waiting to be confirmed
    int glove_jump_count = 0;
    bool faulted = false;    ///< in a command-fault episode (ends when the side tracks again)
    int fault_episodes = 0;  ///< since engaging
    bool latched = false;    ///< fault_latch episodes: held in the safe stop until re-engaged
    double scale = 1.0;
    bool stopped = false;
    std::array<double, kArmDof> arm_target{}, arm_velocity{};      ///< IK target and its rate
    std::array<double, 2 + kHandJoints> glove_target{}, glove_velocity{};  ///< wrist pitch, yaw, hand
    double t_glove_stamp = -1e9;
    bool opening = false;  ///< the hand is opening after a safe stop with the glove lost
    bool braking = false;  ///< under the interlock, the arm follows its braking reference
    int brake_cycle = 0;   ///< cycles since braking began
    double stop_alpha = 1e3;  ///< how hard the arm could brake along its commanded direction [rad/s^2]
    std::array<double, kArmDof> brake_offset{};  ///< the torque the arm had then, beyond the braking law's [N m]
    double yaw_offset = 0.0;  ///< the wrist yaw's torque then, beyond holding the hand [N m]
    double fade = 0.0;        ///< 1 -> 0 over the torque rise: how much of those offsets is left
    Eigen::Matrix<double, 6, 1> a_brake = Eigen::Matrix<double, 6, 1>::Zero();  ///< the arm's braking acceleration this cycle [rad/s^2]
  };

  bool accept_tracker(int s, const TrackerSample& sample, double t) noexcept;
  bool accept_glove(int s, const GloveSample& sample, double t) noexcept;
  /// A side whose computed torques or commands are not finite: the commands re-anchor at the
  /// measured position (else the last finite command, within the limits), a moving joint's
  /// stop starts from its measured velocity, the side enters a safe stop, and it holds with
  /// the fixed-gain law plus gravity at the held configuration; a joint without a finite
  /// measurement gets gravity only (arm) or its last finite torque (never zero torque).
  void fault_hold(int s, std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept;
  void shape(int s, double ramp) noexcept;
  void avoid() noexcept;
  void brake(int s) noexcept;
  double stop_speed(int s) const noexcept;
  /// The wrist yaw's torque holding the hand while the arm accelerates at a_arm [N m]
  /// (the measured configuration, torques()).
  double wrist_yaw_braking_torque(int s, const Eigen::Matrix<double, 6, 1>& a_arm) const noexcept;  ///< the arm speed an interlock can stop in time [rad/s]
  void torques(std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept;
  void write_config(std::span<const double> robot_q, std::vector<double>& config) const noexcept;

  ControlConfig config_;
  ControlSetup setup_;
  std::array<SideState, 2> side_;
  ControlCounters counters_;
  double t_engage_ = 0.0, t_last_ = 0.0;
  bool interlock_ = false;
  std::array<int, 2> yaw_joint_{-1, -1};  ///< each wrist yaw in the geometric model
  std::array<Eigen::Matrix<double, 6, 1>, 2> brake_limit_{};  ///< the arm joints' derated effort limits [N m]
  double interlock_since_ = 0.0;
  std::vector<double> target_, tvel_, q_cmd_, v_cmd_, a_cmd_, q_prev_, v_prev_, tau_prev_;
  std::vector<double> q_safe_;  ///< each joint's last finite command (fault_hold's fallback) [rad]
  double shaping_w_ = 0.0;
  std::vector<double> config_buf_;
  geometry::GeometryData geo_next_, geo_meas_;
  std::vector<double> prev_distance_;
  std::vector<char> prev_exact_;
  std::array<double, geometry::kCategories> predicted_min_{};
  std::array<std::array<double, kArmDof>, 2> fixed_kp_{}, fixed_kd_{};
  double kp_ = 0, kd_ = 0, kp_brake_ = 0, kd_brake_ = 0;
  std::array<hand::ForceFeedback, 2> feedback_;
};

/// The setup for a robot and its geometric model, by joint names ("{side}_shoulder_pitch", ...).
/// `arms` come from the robot model. Throws std::invalid_argument naming a missing joint.
ControlSetup make_setup(const RobotInfo& robot, const geometry::GeometryModel& geometry,
                        const std::array<ArmParams, 2>& arms, std::span<const double> config0);

}  // namespace ulna::control
