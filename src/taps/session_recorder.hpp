// ulna — `ulna run --record FILE` as a loop tap (src/teleop/loop.hpp): every operator sample
// the run received, as a session file (docs/formats.md), and the force feedback it sent at
// 100 Hz; written by a thread of its own (taps/line_writer.hpp).
#pragma once

#include <array>
#include <memory>
#include <string>

#include "teleop/loop.hpp"
#include "taps/line_writer.hpp"

namespace ulna::teleop {

class SessionRecorderTap final : public Tap {
 public:
  /// One line of the file: a sample (a session's event as it came; a headset's tracker in the
  /// robot's shoulder frame, its glove already mapped, stamped when the run took it, so that
  /// `ulna run --session` replays what the controller took) or both sides' feedback.
  struct Line {
    bool feedback = false;
    OperatorEvent event{};
    double t = 0.0;
    std::array<hand::FeedbackCommand, 2> fb{};
  };
  using Writer = LineWriter<Line, void (*)(std::ostream&, const Line&)>;

  /// Creates the file (throws std::runtime_error "cannot write PATH"); `block_when_full`: a
  /// headless run waits for the writer, a real-time one drops lines (the report's record.dropped).
  SessionRecorderTap(const std::string& path, bool block_when_full);
  void on_sample(const SampleView& s) noexcept override;
  void on_cycle(const CycleView& v) override;
  /// The file closed, complete on disk; a failed write is the run's error.
  void on_end(RunEnd& end) override;
  void report(RunReport& report) const override;

 private:
  std::unique_ptr<Writer> writer_;
};

}  // namespace ulna::teleop
