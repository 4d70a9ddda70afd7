// ulna — reading an arm chain (include/ulna/arm_chain.hpp) out of a MuJoCo model: MJCF, or
// URDF through MuJoCo's own loader (docs/arm_chains.md).
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <map>
#include <string>
#include <vector>

#include "sim/mujoco_model.hpp"
#include "ulna/arm_chain.hpp"

namespace ulna::sim {

/// What to read, per side; empty fields: found by name.
struct ChainSpec {
  std::vector<std::string> joints;  ///< the chain's joints, torso to forearm, in order
  std::string tracker_body;         ///< the body whose frame is the tracker frame
};

/// Reads `side`'s arm. By name (docs/arm_chains.md): the elbow is the hinge joint of that
/// side named like an elbow (`right_elbow`, `r_elbow_joint`, `RElbowRoll`, ...); the chain
/// is every hinge joint from where the two arms part down to it, then the forearm roll (the
/// next joint, if its axis runs along the forearm); the tracker frame is that joint's body
/// (the elbow's without a roll) or a site `{side}_tracker` on it; the joints after it up to
/// the hand are the wrist. Frames: the model's world, every other joint at qpos0.
/// Throws std::runtime_error naming what was looked for and not found.
ArmChain read_arm_chain(const mjModel* m, Side side, const ChainSpec& spec = {});

/// Both arms ([0] right, [1] left).
std::array<ArmChain, 2> read_arm_chains(const mjModel* m, const std::array<ChainSpec, 2>& specs = {});

/// `right=J1,J2,...` / `left=...` (CLI's --chain) and `right=BODY` (--tracker-body) into specs.
void parse_chain_option(const std::string& text, std::array<ChainSpec, 2>& specs, bool tracker_body);

/// The tracker frame's pose and the elbow point in the model's world for the chain's joints
/// q (every other joint at qpos0), by MuJoCo's own kinematics: the reference that the chain's
/// product of exponentials is checked against.
struct MujocoChainPose {
  Pose X_WT;
  Eigen::Vector3d p_WE;
};
MujocoChainPose mujoco_chain_pose(const mjModel* m, mjData* d, const ArmChain& c, const ChainAngles& q);

/// Both arms of a robot as the controller drives them: the seed's arm where the model has it
/// (arm_model), else each side's chain (read_arm_chain) with its map from the seed's roles
/// (seed_map): q1..q3 the shoulder joints, q4 the elbow, q5 the forearm roll (-1 without),
/// q6 the first wrist joint after the tracker body and the wrist yaw the second (-1 without).
/// Throws std::runtime_error with both reasons when neither reading works.
std::array<ArmModel, 2> robot_arm_models(const mjModel* m, const std::array<ChainSpec, 2>& specs = {});

}  // namespace ulna::sim
