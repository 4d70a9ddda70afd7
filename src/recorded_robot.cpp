// A robot that replays recorded states (include/ulna/recorded_robot.hpp).
#include "ulna/recorded_robot.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace ulna {

RecordedRobot::RecordedRobot(RobotInfo info, std::vector<RecordedState> states)
    : info_(std::move(info)), states_(std::move(states)), tau_(info_.joints.size(), 0.0), q_target_(info_.joints.size(), 0.0) {
  if (states_.empty()) throw std::invalid_argument("a recorded robot needs at least one state");
  for (std::size_t k = 0; k < states_.size(); ++k) {
    const auto& s = states_[k];
    if (s.q.size() != info_.joints.size() || s.qd.size() != info_.joints.size() || s.touch.size() != info_.touch_sensors.size()) {
      throw std::invalid_argument("recorded state " + std::to_string(k) + " does not match the robot's " +
                                  std::to_string(info_.joints.size()) + " joints and " +
                                  std::to_string(info_.touch_sensors.size()) + " touch sensors");
    }
  }
}

void RecordedRobot::command_torques(std::span<const double> tau) noexcept {
  std::copy_n(tau.begin(), std::min(tau.size(), tau_.size()), tau_.begin());
}

void RecordedRobot::command_positions(std::span<const double> q) noexcept {
  std::copy_n(q.begin(), std::min(q.size(), q_target_.size()), q_target_.begin());
}

void RecordedRobot::step() noexcept {
  if (k_ + 1 < states_.size()) ++k_;
}

bool RecordedRobot::render(std::string_view, Image&, std::string* error) {
  if (error) *error = "a recorded robot has no camera";
  return false;
}

}  // namespace ulna
