// `ulna node robot`: the simulated robot as a node (docs/distributed.md): behind the command
// gate (src/nodes/robot_gate.hpp: signed, newer, well-formed commands only; hold when they
// stop) on ulna's protocol, or behind Unitree's low-level interface (docs/unitree.md).
#pragma once

#include <string>

namespace ulna::programs {

struct RobotNodeOptions {
  std::string key;
  std::string model;
  double duration = 0.0;         // [s] simulated; 0 = until SIGINT/SIGTERM
  double stale = 0.05;           // [s] without an accepted position command -> hold
  double torque_timeout = 0.01;  // [s] without an accepted torque command -> hold
  double state_rate = 1000;      // [Hz]
  std::string start_pose = "ready";
  int domain = -1;
  std::string protocol = "ulna";  // or unitree-hg (G1), unitree-go (H1): Unitree's interface (docs/unitree.md)
  bool scene_state = false;       // also publish the whole simulator state (a recorder node's episode)
};

/// ulna's protocol: the robot publishing its state after every step, paced in real time,
/// until the duration or a stop signal; the report on stdout. Exit code 0, 1 (a second
/// controller: the arms held).
int run_robot_node(const RobotNodeOptions& o);
/// `protocol` unitree-hg (G1) or unitree-go (H1): software written against Unitree's SDK
/// drives the MuJoCo robot over rt/arm_sdk or rt/lowcmd, rt/lowstate out at 500 Hz.
int run_unitree_robot_node(const RobotNodeOptions& o);

}  // namespace ulna::programs
