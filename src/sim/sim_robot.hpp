// ulna — the robot simulated in MuJoCo: the Robot interface on a MuJoCo model.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "ulna/robot.hpp"
#include "sim/mujoco_model.hpp"

namespace ulna::sim {

class OffscreenRenderer;

struct SimRobotOptions {
  std::string model_path;         ///< MJCF scene; empty = default_model_path()
  double control_period = 0.001;  ///< one step() [s]; a whole number of model timesteps
  int image_width = 640;          ///< camera images [px]
  int image_height = 480;
};

/// The robot's joints are the model's actuated hinge joints (one motor each); everything
/// else in the model (objects with free joints, the table) is scene.
class SimRobot final : public Robot {
 public:
  /// Loads the model; throws std::runtime_error on any problem (file, MJCF, missing parts).
  explicit SimRobot(const SimRobotOptions& options = {});
  ~SimRobot() override;

  const RobotInfo& info() const noexcept override { return info_; }
  double time() const noexcept override { return data_->time; }
  std::span<const double> joint_positions() const noexcept override { return q_; }
  std::span<const double> joint_velocities() const noexcept override { return qd_; }
  std::span<const double> touch() const noexcept override { return touch_; }
  void command_torques(std::span<const double> tau) noexcept override;
  void command_positions(std::span<const double> q) noexcept override;
  void step() noexcept override;
  bool render(std::string_view camera, Image& out, std::string* error = nullptr) override;
  int self_contacts() const noexcept override { return self_contact_count(); }
  /// Robot-table contacts now (0 or 1: touching or not; -1 when the scene has no body "table").
  int table_contacts() const noexcept override { return table_body_ < 0 ? -1 : touches_body(table_body_) ? 1 : 0; }
  /// Every body with a free joint (the cube, the cylinder).
  std::span<const SceneObject> objects() const noexcept override { return objects_; }

  /// Both head cameras side by side (2 width x height), one read-back.
  bool render_stereo(Image& side_by_side, std::string* error = nullptr);

  /// Puts the robot at joint positions q (at rest) and recomputes everything derived.
  void set_joint_positions(std::span<const double> q);
  /// Puts the whole simulation (robot and free objects) in a recorded state: MuJoCo's qpos
  /// (nq) and qvel (nv) at time t, and recomputes everything derived (an episode's replay).
  /// Throws std::invalid_argument on a size mismatch.
  void set_state(std::span<const double> qpos, std::span<const double> qvel, double t);
  /// Servo gains used by command_positions (per joint) [N m/rad], [N m s/rad].
  std::vector<double>& servo_kp() noexcept { return kp_; }
  std::vector<double>& servo_kd() noexcept { return kd_; }

  /// Contacts in the current state between two robot bodies that are not parent and
  /// child (self-collisions).
  int self_contact_count() const noexcept;
  /// Whether MuJoCo contact c (index into data()->contact) is such a self-collision.
  bool is_self_contact(int c) const noexcept;
  /// Whether any robot body is in contact with MuJoCo body `body` (the table, an object).
  bool touches_body(int body) const noexcept;

  /// The torques that hold the robot still against gravity (and velocity terms) in the
  /// current state: MuJoCo's qfrc_bias at the robot's joints [N m].
  void bias_torques(std::span<double> tau) const noexcept;

  const mjModel* model() const noexcept { return model_.get(); }
  mjData* data() noexcept { return data_.get(); }
  const mjData* data() const noexcept { return data_.get(); }
  const std::string& model_path() const noexcept { return path_; }
  /// MuJoCo joint id / qpos address / dof address / actuator id of robot joint i.
  int joint_id(int i) const noexcept { return jnt_[i]; }
  int qpos_adr(int i) const noexcept { return qadr_[i]; }
  int dof_adr(int i) const noexcept { return vadr_[i]; }

  OffscreenRenderer* renderer(std::string* error = nullptr);

 private:
  void read_state() noexcept;

  std::string path_;
  ModelPtr model_;
  DataPtr data_;
  RobotInfo info_;
  int substeps_ = 1;
  std::vector<int> jnt_, qadr_, vadr_, act_, touch_adr_, cam_;
  std::vector<char> robot_body_;  // (nbody) 1 where the body belongs to the robot
  int table_body_ = -1;
  std::vector<SceneObject> objects_;
  std::vector<int> object_body_;  // per object: its body id
  std::vector<double> q_, qd_, touch_, tau_, q_target_, kp_, kd_;
  bool position_mode_ = false;
  std::unique_ptr<OffscreenRenderer> renderer_;
  std::string renderer_error_;
  SimRobotOptions options_;
};

}  // namespace ulna::sim
