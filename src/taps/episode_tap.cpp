#include "taps/episode_tap.hpp"

#include "sim/sim_robot.hpp"

namespace ulna::teleop {

EpisodeTap::EpisodeTap(const EpisodeOptions& options, const sim::SimRobot& sim, const sim::RobotContext& ctx, double period,
                       const EpisodeMeta& meta, const StopRequest* stop)
    : path_(options.path),
      sim_(sim),
      stop_(stop),
      recorder_(std::make_unique<EpisodeRecorder>(options, sim.model(), ctx, period, meta)) {}

void EpisodeTap::on_sample(const SampleView& s) noexcept {
  if (s.side < 0 || s.side > 1) return;
  const auto side = static_cast<std::size_t>(s.side);
  if (s.kind == SampleView::kTracker) {
    last_tracker_[side] = *s.tracker;
    have_tracker_[side] = true;
  } else if (s.kind == SampleView::kGlove) {
    last_glove_[side] = *s.glove;
    have_glove_[side] = true;
  }
}

void EpisodeTap::before_cycle() noexcept {
  recorder_->wait_for_room();  // headless: the simulation waits for the episode's writer (not timed)
}

void EpisodeTap::on_command(const CommandView& c) noexcept {
  CycleRecord rec = CycleRecord::of(c.robot, sim_.data(), c.effort, c.tau, c.controller);
  for (std::size_t s = 0; s < 2; ++s) {
    rec.tracker[s] = have_tracker_[s] ? &last_tracker_[s] : nullptr;
    rec.glove[s] = have_glove_[s] ? &last_glove_[s] : nullptr;
  }
  recorder_->on_cycle(rec);
}

void EpisodeTap::on_report(RunReport& report, RunEnd& end) {
  write_run_end(report, end, stop_);  // the report stored in the episode says it too
  try {
    report.add_section("episode") = recorder_->close(to_json(report), to_string(end.how));
  } catch (const std::exception& e) {
    report.add_section("episode") = {{"path", path_}, {"error", e.what()}};
    end.fail(e.what());
  }
}

}  // namespace ulna::teleop
