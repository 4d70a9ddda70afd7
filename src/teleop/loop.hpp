// ulna — the teleoperation loop's core: source -> controller -> robot -> pacer, and taps.
//
// Every control period the core takes the operator samples due from its source into the
// controller's slots, steps the controller, commands the robot, steps it and waits for the
// period's end (real time) or not (headless). Everything else — the run's metrics, the live
// viewer, the episode and session recorders, the headset's meters, the progress lines — is a
// Tap: it sees plain data (a SampleView for each sample, a CommandView inside the cycle's
// timing, a CycleView after the robot's step) and adds its part to the report. The core knows
// no tap: the caller makes them and hands them in (src/taps/, docs/architecture.md).
//
// Real time: the core's cycle allocates nothing, locks nothing and does no I/O; so must every
// tap's on_sample, before_cycle and on_command (noexcept). on_cycle runs after the robot's
// step, outside the cycle's timing; a tap that writes files hands its rows to a thread of its
// own there (the episode and session recorders do).
#pragma once

#include <array>
#include <chrono>
#include <span>
#include <string>
#include <string_view>

#include "teleop/run_report.hpp"
#include "ulna/control/controller.hpp"
#include "ulna/hand/glove.hpp"
#include "ulna/operator_input.hpp"
#include "ulna/robot.hpp"
#include "ulna/scenarios.hpp"
#include "ulna/stop_request.hpp"

namespace ulna::teleop {

/// How a run ended: the report's `ended` (and the episode's attribute of that name).
struct RunEnd {
  enum How { kInputDone, kInterrupted, kFault, kError, kOperatorEnded };
  How how = kInputDone;
  std::string error;  ///< kError: what went wrong
  /// A failure after the loop (a file that could not be written): the run's error, unless
  /// it already has one.
  void fail(std::string what) {
    if (how == kError) return;
    how = kError;
    error = std::move(what);
  }
};
/// "input_done", "interrupted", "fault", "error", "operator_ended" (the headset's operator ended
/// the session: the stop held, or the page's "end session"; docs/xr.md).
const char* to_string(RunEnd::How how) noexcept;
/// The report's `ended`, and `signal` (interrupted: the stop's signal's name, null if none) or
/// `error` (kError: what went wrong).
void write_run_end(RunReport& report, const RunEnd& end, const StopRequest* stop);

/// One operator sample, as the source put it into its slot (valid during the call).
struct SampleView {
  enum Kind { kTracker, kGlove, kHead, kTorso, kHandPose };
  Kind kind = kTracker;
  double t = 0.0;                          ///< the run's time of the cycle that took it [s]
  int side = -1;                           ///< 0 right, 1 left (-1: the head)
  const OperatorEvent* event = nullptr;    ///< a session's sample: its whole event (null: a live source's)
  const TrackerSample* tracker = nullptr;  ///< kTracker
  const GloveSample* glove = nullptr;      ///< kGlove
  const HeadSample* head = nullptr;        ///< kHead
  /// A live source's: when this process received the sample, and the sender's clock when it
  /// sent it [s since the epoch]; stamped false: neither known.
  bool stamped = false;
  std::chrono::steady_clock::time_point received{};
  double t_sent = 0.0;
  /// kHandPose (a calibration pose held, docs/xr.md): its name and the raw hand.
  std::string_view pose;
  const std::array<double, hand::kHumanJoints>* raw = nullptr;
};

/// Inside the cycle's timing, after the controller's step, before the robot's (spans robot order).
struct CommandView {
  double t;  ///< the robot's time at the cycle [s]
  const control::Controller& controller;
  const Robot& robot;
  std::span<const double> effort;  ///< the torques acting while the cycle ran (the previous command) [N m]
  std::span<const double> tau;     ///< the torques this cycle commands [N m]
};

/// After the cycle: the robot stepped, outside the cycle's timing.
struct CycleView {
  double t;  ///< the robot's time after its step [s]
  const control::Controller& controller;
  const Robot& robot;                  ///< the robot the loop drives (a sim::SimRobot for `run`)
  long k = 0;                          ///< the cycle's index (0 first)
  double cycle_us = 0.0;               ///< the cycle's compute time [us]
  long deadline_misses = -1;           ///< real time: the periods missed so far (-1 headless)
  long last_miss = -1000000;           ///< the cycle of the last missed deadline
  double t_command = 0.0;              ///< the robot's time when the cycle commanded [s]
  std::span<const double> qd_command;  ///< the measured velocities it commanded from [rad/s]
  std::span<const double> tau;         ///< the torques it commanded [N m]
  /// When the cycle's commands existed, on the steady clock and in seconds since the epoch.
  std::chrono::steady_clock::time_point commanded{};
  double commanded_epoch_s = 0.0;
};

/// Where a source shows each sample it delivers (the core passes it on to every tap).
class SampleSink {
 public:
  virtual void on_sample(const SampleView& s) noexcept = 0;

 protected:
  ~SampleSink() = default;
};

/// The operator: every sample due by the run's time into its slot (the latest one wins).
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  /// In the cycle: no allocation, locks or I/O. Each sample delivered is shown to `sink`.
  virtual void due(double t, OperatorSlots& slots, SampleSink& sink) noexcept = 0;
  /// The operator ended the session (the run ends as at its end: RunEnd::kOperatorEnded).
  virtual bool end_requested() const noexcept { return false; }
  /// The source's part of the report (after every tap's).
  virtual void report(RunReport&) const {}
};

/// The loop as the core saw it start.
struct LoopStart {
  long cycles = 0;
  double period = 0.0;  ///< [s]
  bool headless = true;
};

/// Something that watches the loop. Hooks in the cycle are noexcept and real-time (above).
class Tap {
 public:
  virtual ~Tap() = default;
  virtual void on_start(const LoopStart&) {}
  /// True: the source is not read this cycle (the viewer's pause or e-stop: hold, then the safe stop).
  virtual bool holds_input() const noexcept { return false; }
  virtual void on_sample(const SampleView&) noexcept {}
  /// Before the cycle's timing (a headless recorder waits for its writer here).
  virtual void before_cycle() noexcept {}
  /// Inside the cycle's timing: a hand-off here is the cycle's cost.
  virtual void on_command(const CommandView&) noexcept {}
  /// After the robot's step. An exception ends the run (RunEnd::kError), the robot held.
  virtual void on_cycle(const CycleView&) {}
  /// The loop is over: close what the tap wrote; a failed write is the run's error (end.fail).
  virtual void on_end(RunEnd&) {}
  /// The tap's part of the report.
  virtual void report(RunReport&) const {}
  /// The report is made (not yet `ended`): a tap that stores it (the episode) does so here.
  virtual void on_report(RunReport&, RunEnd&) {}
  /// The report is final.
  virtual void on_finished(const RunReport&) {}
};

/// What the core runs.
struct LoopConfig {
  double period = 0.001;  ///< the control period [s]
  long cycles = 0;
  bool headless = true;   ///< simulated time as fast as possible; else paced in real time
  bool progress = false;  ///< say on stderr why the loop ended early
  /// The controller's interlock engaged from interlock_at for interlock_for [s] (< 0: never).
  double interlock_at = -1.0, interlock_for = 0.5;
  const StopRequest* stop = nullptr;  ///< polled every cycle (null: none)
};

/// How the loop went: how it ended, how long it took, its pacing.
struct LoopResult {
  RunEnd end;
  double wall_s = 0.0;
  long deadline_misses = 0;
  std::string priority;  ///< real time: the loop thread's priority (LoopPriority)
};

/// Runs the loop: engaged where the robot is (the controller reset), `cycles` periods, every
/// tap in its order; ends early on a stop request, a robot's fault or the source's end. An
/// exception in the loop ends it (kError) with the robot holding where it is. Then on_end.
LoopResult run_cycles(const LoopConfig& config, Robot& robot, control::Controller& ctl, SampleSource& source,
                      std::span<Tap* const> taps);

/// The report: `head` with mode, wall_s (and deadline_misses, loop_priority in real time),
/// every tap's part, the source's; then on_report, `ended`, on_finished.
RunReport finish_report(RunReport head, LoopResult& result, const LoopConfig& config, const SampleSource& source,
                        std::span<Tap* const> taps);

}  // namespace ulna::teleop
