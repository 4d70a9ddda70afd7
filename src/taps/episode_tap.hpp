// ulna — the demonstration episode as a loop tap (src/teleop/loop.hpp; docs/episodes.md): each
// cycle's row handed to the recorder's threads inside the cycle's timing (its cost is the
// cycle's), the latest operator samples beside it; closed with the run's report in it.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "teleop/loop.hpp"
#include "taps/episode_recorder.hpp"

namespace ulna::sim {
class SimRobot;
}

namespace ulna::teleop {

class EpisodeTap final : public Tap {
 public:
  /// The recorder made (its file created; throws as EpisodeRecorder does); `sim` is the robot
  /// the loop drives, `stop` the run's (the report's `signal`), both outliving the tap.
  EpisodeTap(const EpisodeOptions& options, const sim::SimRobot& sim, const sim::RobotContext& ctx, double period,
             const EpisodeMeta& meta, const StopRequest* stop);
  void on_sample(const SampleView& s) noexcept override;
  void before_cycle() noexcept override;
  void on_command(const CommandView& c) noexcept override;
  /// The episode closed complete, marked how the run ended, the report stored in it; a
  /// failed write is the run's error and the report's `episode.error` (naming the file).
  void on_report(RunReport& report, RunEnd& end) override;

 private:
  std::string path_;
  const sim::SimRobot& sim_;
  const StopRequest* stop_;
  std::unique_ptr<EpisodeRecorder> recorder_;
  std::array<TrackerSample, 2> last_tracker_{};
  std::array<GloveSample, 2> last_glove_{};
  std::array<bool, 2> have_tracker_{false, false}, have_glove_{false, false};
};

}  // namespace ulna::teleop
