// ulna — where the headset operator's elbows went as a loop tap (src/teleop/loop.hpp; docs/xr.md):
// the report's xr.elbows.
#pragma once

#include <array>
#include <vector>

#include "teleop/loop.hpp"

namespace ulna::sim {
struct RobotContext;
class SimRobot;
}  // namespace ulna::sim

namespace ulna::teleop {

/// Where the elbows went: the target (the retargeted tracker's elbow) and the robot's (its
/// elbow joint's anchor), in the world, at 10 Hz while the arm tracks (at most 4000 rows).
class XrElbowsTap final : public Tap {
 public:
  /// `ctx` and `sim` (the robot the loop drives) outlive the tap.
  XrElbowsTap(const sim::RobotContext& ctx, const sim::SimRobot& sim);
  void on_cycle(const CycleView& v) override;
  void report(RunReport& report) const override;

 private:
  const sim::RobotContext& ctx_;
  const sim::SimRobot& sim_;
  std::vector<std::array<double, 8>> rows_;  ///< t, side, target xyz, actual xyz [s], [m]
  std::array<double, 2> sq_{0.0, 0.0};
  std::array<long, 2> n_{0, 0};
};

}  // namespace ulna::teleop
