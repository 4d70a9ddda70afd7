// ulna — loading the robot description (MJCF) and reading the seed's arm out of it.
//
// One description feeds everything: the simulator, the geometric simulator, the arm
// parameters of the IK and the viewer. Nothing is copied from it by hand.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <optional>

#include "ulna/arm_chain.hpp"
#include "ulna/arm_kinematics.hpp"
#include "ulna/robot.hpp"

namespace ulna::sim {

struct MjModelDeleter {
  void operator()(mjModel* m) const noexcept { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const noexcept { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using DataPtr = std::unique_ptr<mjData, MjDataDeleter>;

/// Loads an MJCF file. Throws std::runtime_error with MuJoCo's message on failure; compiler
/// warnings (which MuJoCo reports and continues) are appended to `warnings` if given.
ModelPtr load_model(const std::string& path, std::vector<std::string>* warnings = nullptr);

/// The default scene: $ULNA_MODEL_DIR/scene.xml, else ./models/scene.xml, else the
/// installed share/ulna/models/scene.xml, else the source tree's models/scene.xml.
std::string default_model_path();
/// A bundled robot's scene beside the default one: bundled_model_path("unitree_g1") is
/// models/unitree_g1/scene.xml wherever default_model_path() finds models/.
std::string bundled_model_path(const std::string& robot);

/// A joint's name, or "joint<id>" for an unnamed one: the one name every part of ulna gives it.
std::string joint_name(const mjModel* m, int joint);

/// Id of a named MuJoCo object, or throws std::runtime_error naming what is missing.
int require_id(const mjModel* m, mjtObj type, const std::string& name);

/// One side's arm as the model describes it: the seed's arm (docs/kinematics.md), or any
/// robot's chain driven through the seed's roles (docs/arm_chains.md).
struct ArmModel {
  Side side = Side::kRight;
  ArmParams params;                                            ///< e1, e2 and joint limits, from the model
  Eigen::Vector3d p_BS_B = Eigen::Vector3d::Zero();            ///< shoulder centre in the robot base frame [m]
  std::array<int, kArmDof> joint_ids{};                        ///< MuJoCo joint ids of q1..q6 (-1: the arm has no such joint)
  int wrist_yaw_id = -1;                                       ///< the optional wrist yaw joint, or -1
  int upper_arm_body = -1, forearm_body = -1, hand_body = -1;  ///< the first arm body, the tracker's, the hand's (-1: none)
  /// A robot whose arm is not the seed's: its chain and how the seed's targets map onto it
  /// (the IK is then the chain's); empty for the seed's arm.
  std::optional<ArmChain> chain;
  SeedMap seed;
};

/// Reads the arm of `side` from the model: joint names `{side}_shoulder_pitch` ... and bodies
/// `{side}_upper_arm`, `{side}_forearm`, `{side}_hand`. Throws std::runtime_error if the
/// model's arm does not have the seed's structure (joint axes, link offsets along -z, the
/// shoulder frame aligned with the base).
ArmModel arm_model(const mjModel* m, Side side);

/// The robot in a MuJoCo model: its joints are the actuated hinge joints of robot bodies, in
/// actuator order (one motor each); its touch sensors and cameras in model order.
struct RobotJoints {
  RobotInfo info;                                          ///< names, limits, effort limits; touch sensors; cameras
  std::vector<int> joint_id, qpos_adr, dof_adr, actuator;  ///< per robot joint
  std::vector<int> touch_adr;                              ///< per touch sensor: its sensordata address
  std::vector<int> camera_id;                              ///< per camera
};
/// Reads the robot's joints, sensors and cameras; throws std::runtime_error if it has no
/// actuated joint. info.control_period is left as it is (the caller's).
RobotJoints robot_joints(const mjModel* m);

/// The robot base body: the body named "torso", else the top-level body with the most
/// actuated hinge joints below it (a Menagerie humanoid's pelvis); every robot body descends
/// from it. Throws when the model has neither.
int robot_root_body(const mjModel* m);

/// True when body b belongs to the robot (descends from its base body). Looks the base up: for
/// set-up, not for loops.
bool is_robot_body(const mjModel* m, int b) noexcept;

/// For every body (m->nbody), 1 when it belongs to the robot (is_robot_body), the base looked up once.
std::vector<char> robot_bodies(const mjModel* m);

}  // namespace ulna::sim
