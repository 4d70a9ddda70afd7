// ulna — the loop core's operator sources (src/teleop/loop.hpp): a session's samples on the
// run's clock, and the headset's (docs/xr.md).
#pragma once

#include <cstddef>

#include <nlohmann/json.hpp>

#include "teleop/loop.hpp"
#include "teleop/xr_source.hpp"
#include "ulna/scenarios.hpp"

namespace ulna::teleop {

/// A session's samples (a scenario's or a file's), delivered when the run's clock reaches
/// them; a looped session starts again one sample interval after its last sample.
class SessionSource final : public SampleSource {
 public:
  /// `s` outlives the source.
  SessionSource(const Session& s, bool loop);
  void due(double t, OperatorSlots& slots, SampleSink& sink) noexcept override;

 private:
  const Session& s_;
  bool loop_;
  std::size_t next_ = 0;
  double offset_ = 0.0, period_ = 0.0;  ///< the looped session's time shift, its period [s]
};

/// The headset as the operator (--xr): the samples its control session sent since the last
/// cycle, stamped with the cycle's time; the report's `xr` counters and calibration.
class HeadsetSource final : public SampleSource {
 public:
  /// `xr` outlives the source (the viewer feeds it from its I/O thread).
  explicit HeadsetSource(XrSource& xr) : xr_(xr) {}
  void due(double t, OperatorSlots& slots, SampleSink& sink) noexcept override;
  bool end_requested() const noexcept override { return xr_.end_requested(); }
  void report(RunReport& report) const override;

 private:
  XrSource& xr_;
};

}  // namespace ulna::teleop
