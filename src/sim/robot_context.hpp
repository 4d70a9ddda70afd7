// ulna — one robot, described once: everything ulna derives from the robot's description
// (MJCF), built once and shared by `ulna run`, every node, the benches and the tests.
//
//   description (MJCF) ─▶ RobotContext: the MuJoCo model, the robot's joints and sensors,
//                         the geometric simulator's model, each arm, the maps between them
//
// It is where any robot plugs in: a model whose joints, arms and sensors can be read out of it.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/mujoco_model.hpp"
#include "ulna/control/controller.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/hand/glove.hpp"
#include "ulna/robot.hpp"

namespace ulna::sim {

struct RobotContext {
  std::string model_path;              ///< the description it was read from
  ModelPtr model;                      ///< the MuJoCo model (the simulator steps its own copy)
  RobotInfo info;                      ///< the robot's joints (command order), touch sensors, cameras
  geometry::GeometryModel geometry;    ///< the geometric simulator's model
  std::vector<double> config0;         ///< the geometric configuration of everything that is not a robot joint (qpos0)
  std::vector<int> robot_to_config;    ///< robot joint i -> its index in a geometric configuration
  std::array<ArmModel, 2> arm_models;  ///< [0] right, [1] left, as the model describes them
  std::array<ArmParams, 2> arms;       ///< their parameters (the IK's)
  /// The robot's hand when it is not ulna's (Unitree's Dex3-1): the map from the operator's
  /// hand to its joints, read from hand.json beside the model (docs/hands.md); empty: ulna's
  /// hand, driven one to one.
  std::optional<hand::RobotHandMap> hand_map;
  std::string hand_map_path;

  /// True when both arms are the seed's (solved in closed form); false for any other robot's
  /// arms, driven as chains (docs/arm_chains.md).
  bool seed_arms() const noexcept { return !arm_models[0].chain && !arm_models[1].chain; }

  /// The controller's joint maps and limits for this robot.
  control::ControlSetup control_setup() const;
  /// Joint positions for a named pose (ulna::named_pose): for arms that are not the seed's, the
  /// arm joints are those that put the elbow and forearm where the seed's arm has them in
  /// that pose. Empty for an unknown name.
  std::vector<double> pose(std::string_view name) const;
  /// Robot joint positions into a geometric configuration (config0 elsewhere): the one
  /// robot-to-configuration map.
  void write_configuration(std::span<const double> q, std::span<double> config) const noexcept {
    geometry::write_robot_joints(robot_to_config, q, config);
  }
};

/// Reads a robot description (empty: the default scene). Throws std::runtime_error naming the
/// file and what is missing.
RobotContext load_robot(const std::string& model_path = {});

}  // namespace ulna::sim
