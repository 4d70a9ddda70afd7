// ulna — the run's metrics as a loop tap (src/teleop/loop.hpp): tracking, distances,
// contacts, the controller's counters and series (RunMetrics), the interlock's stops
// (StopMeter), the objects lifted (ObjectMeter), the session's input counts.
#pragma once

#include "teleop/loop.hpp"
#include "teleop/object_meter.hpp"
#include "teleop/run_metrics.hpp"
#include "ulna/scenarios.hpp"

namespace ulna::teleop {

class MetricsTap final : public Tap {
 public:
  /// `geometry`, `ctl` and `session` outlive the tap; `config0` as RunMetrics takes it.
  MetricsTap(const geometry::GeometryModel& geometry, std::vector<double> config0, const control::ControlSetup& setup,
             std::size_t series_points, double period, const Robot& robot, const control::Controller& ctl,
             const Session& session);
  void on_sample(const SampleView& s) noexcept override;
  void on_cycle(const CycleView& v) override;
  void report(RunReport& report) const override;

  /// The measured configuration's geometry of the latest cycle (the viewer draws it).
  const geometry::GeometryData& actual() const noexcept { return metrics_.actual(); }
  long self_contact_steps() const noexcept { return metrics_.self_contact_steps(); }

 private:
  RunMetrics metrics_;
  StopMeter stops_;
  ObjectMeter objects_;
  double period_;
  const control::Controller& ctl_;
  const Session& session_;
};

}  // namespace ulna::teleop
