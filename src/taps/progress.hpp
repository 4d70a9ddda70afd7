// ulna — `ulna run`'s progress lines on stderr as a loop tap (src/teleop/loop.hpp): every 20 %
// of a run of at least 2000 cycles, the time, the sides' modes and the self-contact steps.
#pragma once

#include "teleop/loop.hpp"
#include "taps/metrics_tap.hpp"

namespace ulna::teleop {

class ProgressTap final : public Tap {
 public:
  /// `metrics` (its self-contact steps) outlives the tap and comes before it in the taps.
  explicit ProgressTap(const MetricsTap& metrics) : metrics_(metrics) {}
  void on_start(const LoopStart& s) override { cycles_ = s.cycles; }
  void on_cycle(const CycleView& v) override;

 private:
  const MetricsTap& metrics_;
  long cycles_ = 0;
  int step_ = 0;  ///< the last 20 % step said
};

}  // namespace ulna::teleop
