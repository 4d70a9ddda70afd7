// ulna — the headset's input to command latency as a loop tap (src/teleop/loop.hpp; docs/xr.md):
// the report's xr.input_to_command_ms, receipt_to_command_ms, latency_unmeasured, samples_superseded.
#pragma once

#include <array>
#include <chrono>

#include "teleop/loop.hpp"
#include "teleop/xr_source.hpp"
#include "ulna/stats.hpp"

namespace ulna::teleop {

/// XR input to joint command, for every sample a cycle took (per side the newest it delivered:
/// the one its controller takes): the page's clock (epoch seconds; the same machine's clock on
/// loopback) to when the cycle's commands existed, and the server's share alone.
class XrLatencyTap final : public Tap {
 public:
  void on_sample(const SampleView& s) noexcept override;
  void on_cycle(const CycleView& v) override;
  void report(RunReport& report) const override;
  /// The last sample's input to command [ms] (-1: none yet), for the live viewer.
  double last_ms() const noexcept { return last_ms_; }

 private:
  struct Stamp {
    std::chrono::steady_clock::time_point received;
    double t_page = 0.0;
  };
  std::array<Stamp, 2> stamps_{};
  std::array<bool, 2> stamped_{};
  LogHistogram input_to_command_, receipt_to_command_;  // [ms]
  double last_ms_ = -1.0;
  long unmeasured_ = 0, superseded_ = 0;  // no latency value (a foreign page clock); superseded in a cycle
};

}  // namespace ulna::teleop
