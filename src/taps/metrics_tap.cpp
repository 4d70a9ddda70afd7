#include "taps/metrics_tap.hpp"

namespace ulna::teleop {

MetricsTap::MetricsTap(const geometry::GeometryModel& geometry, std::vector<double> config0, const control::ControlSetup& setup,
                       std::size_t series_points, double period, const Robot& robot, const control::Controller& ctl,
                       const Session& session)
    : metrics_(geometry, std::move(config0), setup, series_points),
      stops_(setup, period),
      objects_(robot),
      period_(period),
      ctl_(ctl),
      session_(session) {}

void MetricsTap::on_sample(const SampleView& s) noexcept {
  if (s.kind == SampleView::kTracker) metrics_.operator_sample(s.side, *s.tracker);
}

void MetricsTap::on_cycle(const CycleView& v) {
  // the interlock's stops from the state the cycle commanded from
  stops_.add(v.t_command, v.controller.interlock(), v.t_command, v.controller.commands(), v.qd_command, v.tau);
  const Robot& robot = v.robot;
  metrics_.add(
      {robot.time(), robot.joint_positions(), robot.self_contacts() > 0 ? 1 : 0, robot.table_contacts() > 0 ? 1 : 0, v.cycle_us},
      v.controller);
  objects_.add(robot, period_);
}

void MetricsTap::report(RunReport& report) const {
  metrics_.report(ctl_, report);
  // the input: the session's lines read and skipped (with the first reasons), the head's
  // rejected samples beside the trackers' and the gloves', and their sum
  InputReport& in = *report.input;
  in.session_lines = session_.lines_read;
  in.session_lines_skipped = session_.lines_skipped;
  in.session_skip_reasons = session_.skip_reasons;
  const long head = report.neck ? report.neck->head_rejected.value_or(0) : 0;
  in.head_rejected = head;
  in.rejected_total = in.rejected.value_or(0) + in.glove_rejected.value_or(0) + head;
  if (stops_.episodes() > 0) {
    report.interlock_stops.emplace();
    teleop::read_report_part(stops_.report("after_interlock_ms"), *report.interlock_stops, "the interlock's stops");
  }
  objects_.report(report);
}

}  // namespace ulna::teleop
