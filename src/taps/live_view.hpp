// ulna — the live viewer of a run as a loop tap (src/teleop/loop.hpp; docs/viewer.md): the state
// at 40 Hz of the run's time (10 Hz for a second after a missed deadline: the stream gives way),
// the stereo stream; its pause and e-stop hold the operator's input; once the report is final,
// the page shows the run finished.
#pragma once

#include <memory>

#include <nlohmann/json.hpp>

#include "teleop/loop.hpp"
#include "taps/metrics_tap.hpp"
#include "taps/viewer_feed.hpp"
#include "taps/xr_latency.hpp"
#include "teleop/teleop.hpp"
#include "teleop/xr_source.hpp"

namespace ulna::teleop {

class LiveViewTap final : public Tap {
 public:
  /// Starts the viewer at o.serve (o.on_serving called with its URL). `elbow`: the robot joint
  /// whose target and measurement the page plots; `xr`: the headset's input source (its control
  /// session's messages go there) and `latency` its meter, or null; `metrics` the run's (the
  /// measured geometry drawn). All outlive the tap; `metrics` and `latency` come before it in the taps.
  LiveViewTap(const RunOptions& o, const sim::RobotContext& ctx, sim::SimRobot& robot, int elbow, const MetricsTap& metrics,
              XrSource* xr, const XrLatencyTap* latency);
  ~LiveViewTap() override;
  bool holds_input() const noexcept override { return server_->pause_requested || server_->estop_requested; }
  void on_cycle(const CycleView& v) override;
  /// The last state again, marked finished, with the report's headline numbers (every page,
  /// also one opened later, shows them: the server keeps the latest state); then o.on_finished.
  void on_finished(const RunReport& report) override;

 private:
  void publish(const CycleView& v);

  const sim::RobotContext& ctx_;
  sim::SimRobot& robot_;
  int elbow_;
  const MetricsTap& metrics_;
  XrSource* xr_;
  const XrLatencyTap* latency_;
  std::function<void(const RunReport&)> on_finished_;
  std::unique_ptr<viewer::ViewerServer> server_;
  std::unique_ptr<StereoFeed> stereo_;
  nlohmann::json last_;  ///< the latest state published
};

}  // namespace ulna::teleop
