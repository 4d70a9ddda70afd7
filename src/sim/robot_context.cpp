#include "sim/robot_context.hpp"

#include <algorithm>
#include <filesystem>

#include "io/glove_json.hpp"
#include "sim/arm_chain_mujoco.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "ulna/robot_poses.hpp"

namespace ulna::sim {

RobotContext load_robot(const std::string& model_path) {
  RobotContext c;
  c.model_path = model_path.empty() ? default_model_path() : model_path;
  c.model = load_model(c.model_path);
  const mjModel* m = c.model.get();
  try {
    c.info = robot_joints(m).info;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(c.model_path + ": " + e.what());
  }
  c.info.control_period = 0.001;
  c.geometry = geometry_model_from_mujoco(m);
  c.config0 = default_configuration(m);
  c.robot_to_config = c.geometry.config_indices(c.info.joints);
  try {
    c.arm_models = robot_arm_models(m);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(c.model_path + ": " + e.what());
  }
  c.arms = {c.arm_models[0].params, c.arm_models[1].params};
  const std::filesystem::path hand = std::filesystem::path(c.model_path).parent_path() / "hand.json";
  if (std::filesystem::exists(hand)) {
    c.hand_map = io::read_robot_hand(hand.string());
    c.hand_map_path = hand.string();
    for (const auto& name : c.hand_map->joints) {                  // every joint it names is the robot's (on both sides)
      if (name == "wrist_pitch" || name == "wrist_yaw") continue;  // the arm's wrist joints
      for (const char* side : {"right_", "left_"}) {
        if (c.info.joint_index(side + name) < 0) {
          throw std::runtime_error(c.hand_map_path + ": the robot has no joint \"" + side + name + "\"");
        }
      }
    }
  }
  return c;
}

control::ControlSetup RobotContext::control_setup() const {
  if (seed_arms()) return control::make_setup(info, geometry, arms, config0);
  const mjModel* m = model.get();
  std::array<control::SideJointNames, 2> names;
  for (int s = 0; s < 2; ++s) {
    const ArmModel& a = arm_models[s];
    // the arm's joints by id; the hand's where the robot names them as ulna does
    names[s] = control::seed_joint_names(s == 0 ? Side::kRight : Side::kLeft);
    for (int k = 0; k < kArmDof; ++k) names[s][k] = a.joint_ids[k] >= 0 ? joint_name(m, a.joint_ids[k]) : "";
    names[s][kArmDof] = a.wrist_yaw_id >= 0 ? joint_name(m, a.wrist_yaw_id) : "";
    for (int k = kArmDof + 1; k < control::kSideJoints; ++k) {
      if (hand_map || info.joint_index(names[s][k]) < 0) names[s][k].clear();
    }
    if (hand_map) {  // the hand's joints in the map's slots (hand::sample_slots)
      const std::vector<int> slot = hand::sample_slots(*hand_map);
      const std::string side = s == 0 ? "right_" : "left_";
      for (std::size_t j = 0; j < hand_map->joints.size(); ++j) {
        if (slot[j] >= 2) names[s][static_cast<std::size_t>(kArmDof + 1 + slot[j] - 2)] = side + hand_map->joints[j];
      }
    }
  }
  control::ControlSetup setup = control::make_setup(info, geometry, arms, config0, names);
  for (int s = 0; s < 2; ++s) {
    setup.chains[s] = arm_models[s].chain;
    setup.seed_maps[s] = arm_models[s].seed;
  }
  return setup;
}

std::vector<double> RobotContext::pose(std::string_view name) const {
  std::vector<double> q = named_pose(info, name);
  if (q.empty() || seed_arms()) return q;
  // the seed's arm angles of the pose, on an arm of ulna's names
  RobotInfo seed_info;
  for (int s = 0; s < 2; ++s) {
    for (const auto& n : control::seed_joint_names(s == 0 ? Side::kRight : Side::kLeft))
      seed_info.joints.push_back({n, -10, 10, 0});
  }
  const std::vector<double> seed_q = named_pose(seed_info, name);
  for (int s = 0; s < 2; ++s) {
    const ArmModel& a = arm_models[s];
    if (!a.chain) continue;
    ArmAngles qs{};
    for (int k = 0; k < kArmDof; ++k) qs[k] = seed_q[static_cast<std::size_t>(s * control::kSideJoints + k)];
    ChainIkSolver ik(*a.chain);
    ik.reset(zero_configuration(*a.chain));
    const ChainIkResult r = ik.solve(chain_tracker_target(*a.chain, a.seed, tracker_pose(a.params, qs)));
    for (int i = 0; i < a.chain->size(); ++i) {
      const int j = info.joint_index(a.chain->joints[static_cast<std::size_t>(i)].name);
      if (j >= 0) q[static_cast<std::size_t>(j)] = std::clamp(r.q[i], info.joints[j].lower, info.joints[j].upper);
    }
    // the wrist pitch as the seed's
    if (a.joint_ids[kWristPitch] >= 0) {
      const int j = info.joint_index(joint_name(model.get(), a.joint_ids[kWristPitch]));
      if (j >= 0) q[static_cast<std::size_t>(j)] = std::clamp(qs[kWristPitch], info.joints[j].lower, info.joints[j].upper);
    }
  }
  return q;
}

}  // namespace ulna::sim
