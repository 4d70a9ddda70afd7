// ulna — the headset's tracked hands against the robot's as a loop tap (src/teleop/loop.hpp;
// docs/xr.md): the report's xr.hands.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "teleop/loop.hpp"
#include "teleop/xr_source.hpp"

namespace ulna::teleop {

/// The hands: the glove's targets and the robot's joints in the 20 hand slots, at 10 Hz while
/// a hand is tracked (at most 4000 rows: t, side, 20 targets, 20 actual).
class XrHandsTap final : public Tap {
 public:
  /// `xr` outlives the tap; `setup` names the hand joints; `estimate` the forearm's estimate.
  XrHandsTap(const XrSource& xr, const control::ControlSetup& setup, std::string estimate);
  void on_sample(const SampleView& s) noexcept override;
  void on_cycle(const CycleView& v) override;
  void report(RunReport& report) const override;

 private:
  const XrSource& xr_;
  std::array<std::array<int, kHandJoints>, 2> joints_{};  ///< each side's hand joints (robot order; -1 none)
  std::string estimate_;
  std::array<GloveSample, 2> last_glove_{};
  std::array<double, 2> glove_t_{-1.0, -1.0};  ///< the run's time of each side's last glove sample [s]
  std::vector<std::array<double, 2 + 2 * kHandJoints>> rows_;
};

}  // namespace ulna::teleop
