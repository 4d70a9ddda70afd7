// The robot node's command gate (src/nodes/robot_gate.hpp).
#include "nodes/robot_gate.hpp"

namespace ulna::nodes {

void RobotGate::accept(double t, bool torque, bool from_newest_state) noexcept {
  if (torque && !from_newest_state) ++late_;  // computed from an older state than the newest
  torque_mode_ = torque;
  last_accept_t_ = t;
  holding_ = false;
}

bool RobotGate::hold_due(double t) noexcept {
  if (holding_ || t - last_accept_t_ <= (torque_mode_ ? c_.torque_timeout : c_.position_timeout)) return false;
  holding_ = true;
  ++holds_;
  return true;
}

}  // namespace ulna::nodes
