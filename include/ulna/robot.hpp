// ulna — the robot as the rest of ulna sees it: the seed's arm-hand unit (01).
//
// The interface a simulated robot (SimRobot, on MuJoCo) and a real one implement alike.
// The core does not depend on any implementation.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ulna {

/// One actuated joint of the robot.
struct JointInfo {
  std::string name;           ///< e.g. "right_elbow", "left_index_pip"
  double lower = 0.0;         ///< position limit [rad]
  double upper = 0.0;         ///< position limit [rad]
  double effort_limit = 0.0;  ///< |torque| limit [N m]
};

/// What a robot has: joints in command order, touch sensors, cameras.
struct RobotInfo {
  std::vector<JointInfo> joints;
  std::vector<std::string> touch_sensors;  ///< e.g. "right_index_touch", in reading order
  std::vector<std::string> cameras;        ///< e.g. "head_left", "head_right"
  double control_period = 0.001;           ///< one step() [s]

  /// Index of a joint by name, or -1.
  int joint_index(std::string_view name) const noexcept;
  /// Index of a touch sensor by name, or -1.
  int touch_index(std::string_view name) const noexcept;
};

/// An RGB image, 8 bits per channel, row 0 at the top (rgb.size() = 3 * width * height).
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

/// A free object in the robot's scene (a simulator knows them; a real robot does not).
struct SceneObject {
  std::string name;
  Eigen::Vector3d p_WO = Eigen::Vector3d::Zero();  ///< its position in the world [m]
  bool touched = false;                            ///< the robot touches it now
};

/// Per-joint commands for motors that close their own PD loop (a real robot's motor boards,
/// e.g. Unitree's): each joint's motor applies tau_ff + kp (q - q_m) + kd (qd - qd_m) at its own
/// rate, q_m and qd_m its measurements. Spans of info().joints.size().
struct MotorCommands {
  std::span<const double> q;       ///< [rad]
  std::span<const double> qd;      ///< [rad/s]
  std::span<const double> kp;      ///< [N m/rad]
  std::span<const double> kd;      ///< [N m s/rad]
  std::span<const double> tau_ff;  ///< [N m]
};

/// The robot: state in, commands out, one control period per step().
///
/// State and command methods are real-time safe (no allocation, no exceptions, no locks);
/// rendering is not.
class Robot {
 public:
  virtual ~Robot() = default;

  virtual const RobotInfo& info() const noexcept = 0;

  /// Robot time [s].
  virtual double time() const noexcept = 0;
  /// Joint positions [rad] (info().joints.size()).
  virtual std::span<const double> joint_positions() const noexcept = 0;
  /// Joint velocities [rad/s] (info().joints.size()).
  virtual std::span<const double> joint_velocities() const noexcept = 0;
  /// Touch sensor readings: normal force on each sensor's pad [N] (info().touch_sensors.size()).
  virtual std::span<const double> touch() const noexcept = 0;

  /// Joint torques [N m] (info().joints.size()), clamped to each effort limit; they act
  /// from the next step() until replaced.
  virtual void command_torques(std::span<const double> tau) noexcept = 0;
  /// Position targets [rad] for the robot's own joint servo (PD plus its own gravity
  /// compensation), clamped to the joint limits; replaces any torque command.
  virtual void command_positions(std::span<const double> q) noexcept = 0;

  /// Whether the robot takes MotorCommands (its motors close their own PD loop): then the
  /// teleoperation loop sends the controller's torques split into gains and feed-forward
  /// (control::Controller::motor_commands) instead of torques alone.
  virtual bool takes_motor_commands() const noexcept { return false; }
  /// Commands for the motors' own PD loops, clamped to the joint and effort limits; replaces
  /// any torque or position command. Ignored by a robot that does not take them.
  virtual void command_motors(const MotorCommands& c) noexcept { (void)c; }

  /// Advances one control period.
  virtual void step() noexcept = 0;

  /// Renders a named camera into `out` (resized as needed). Returns false with a reason in
  /// `error` when the robot has no such camera or cannot render.
  virtual bool render(std::string_view camera, Image& out, std::string* error = nullptr) = 0;
  /// The robot has ended the run on its own: a real robot whose supervisor faulted and has
  /// handed the arms back to the robot's own controller (unitree::UnitreeRobot). The loop then
  /// ends, marked "fault" (docs/teleoperation.md, "How a run ends"). Real-time.
  virtual bool faulted_and_released() const noexcept { return false; }

  // --- what a simulator knows and a real robot does not: the run's report measures it -----
  /// Contacts between robot bodies that are not parent and child now (self-collisions); -1 unknown.
  virtual int self_contacts() const noexcept { return -1; }
  /// Contacts between the robot and the table now; -1 unknown.
  virtual int table_contacts() const noexcept { return -1; }
  /// The scene's free objects, as of the last step() (none known: empty).
  virtual std::span<const SceneObject> objects() const noexcept { return {}; }
};

}  // namespace ulna
