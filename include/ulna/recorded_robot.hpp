// ulna — a robot that replays recorded states: the second implementation of ulna::Robot.
//
// It proves the seam (the teleoperation loop drives any Robot, not only the MuJoCo one) and
// serves tests: fed the states a run measured, the loop and its controller reproduce that
// run's commands bit for bit, with no simulator. Its commands are kept, not acted on.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "ulna/robot.hpp"

namespace ulna {

/// One recorded state (robot order; sizes info.joints.size(), info.touch_sensors.size()).
struct RecordedState {
  double t = 0.0;                               ///< [s]
  std::vector<double> q;                        ///< [rad]
  std::vector<double> qd;                       ///< [rad/s]
  std::vector<double> touch;                    ///< [N]
  int self_contacts = -1, table_contacts = -1;  ///< as the recording knew them (-1 unknown)
};

class RecordedRobot final : public Robot {
 public:
  /// Throws std::invalid_argument when there are no states or a state's sizes do not match `info`.
  RecordedRobot(RobotInfo info, std::vector<RecordedState> states);

  const RobotInfo& info() const noexcept override { return info_; }
  double time() const noexcept override { return states_[k_].t; }
  std::span<const double> joint_positions() const noexcept override { return states_[k_].q; }
  std::span<const double> joint_velocities() const noexcept override { return states_[k_].qd; }
  std::span<const double> touch() const noexcept override { return states_[k_].touch; }
  /// Kept (the last one), not acted on.
  void command_torques(std::span<const double> tau) noexcept override;
  void command_positions(std::span<const double> q) noexcept override;
  /// The next recorded state; the last one repeats once the recording ends.
  void step() noexcept override;
  bool render(std::string_view camera, Image& out, std::string* error = nullptr) override;
  int self_contacts() const noexcept override { return states_[k_].self_contacts; }
  int table_contacts() const noexcept override { return states_[k_].table_contacts; }

  std::span<const double> last_torques() const noexcept { return tau_; }
  std::size_t index() const noexcept { return k_; }
  bool finished() const noexcept { return k_ + 1 >= states_.size(); }

 private:
  RobotInfo info_;
  std::vector<RecordedState> states_;
  std::size_t k_ = 0;
  std::vector<double> tau_, q_target_;
};

}  // namespace ulna
