#include "teleop/loop.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "teleop/loop_priority.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// The run's stop, said on stderr when the loop sees it (the signal handler says nothing).
void say_stopped(const StopRequest& stop, double t) {
  const char* name = stop_signal_name(stop.signal.load());
  std::fprintf(stderr,
               "ulna run: %s at t = %.2f s: the run ends here as at its end; the report (and episode) are "
               "written\n",
               name ? name : "a stop request", t);
}

/// Every sample the source delivers, to every tap in order.
class TapSink final : public SampleSink {
 public:
  explicit TapSink(std::span<Tap* const> taps) : taps_(taps) {}
  void on_sample(const SampleView& s) noexcept override {
    for (Tap* tap : taps_) tap->on_sample(s);
  }

 private:
  std::span<Tap* const> taps_;
};

/// The loop's state across cycles; its buffers are allocated once, before the first cycle.
class Core {
 public:
  Core(const LoopConfig& c, Robot& robot, control::Controller& ctl, SampleSource& source, std::span<Tap* const> taps)
      : c_(c), robot_(robot), ctl_(ctl), source_(source), taps_(taps), sink_(taps) {
    const std::size_t n = robot.info().joints.size();
    tau_.assign(n, 0.0);
    effort_.assign(n, 0.0);
    qd_.assign(n, 0.0);
    motors_ = robot.takes_motor_commands();
    kp_.assign(n, 0.0), kd_.assign(n, 0.0), ff_.assign(n, 0.0);
  }
  /// Why the loop ends before cycle k, or false (it goes on).
  bool ends(RunEnd& end) const;
  /// One cycle: the samples due, the controller, the robot, the taps; then the period's end.
  void cycle(long k);

  Clock::time_point wall0;
  long deadline_misses = 0;

 private:
  void pace(long k);

  const LoopConfig& c_;
  Robot& robot_;
  control::Controller& ctl_;
  SampleSource& source_;
  std::span<Tap* const> taps_;
  TapSink sink_;
  OperatorSlots slots_;
  std::vector<double> tau_, effort_, qd_;  ///< robot order (n): this cycle's torques, the acting ones, the velocities
  bool motors_ = false;                    ///< the robot's motors close their own PD loop
  std::vector<double> kp_, kd_, ff_;       ///< their gains and feed-forward (n)
  long last_miss_ = -1000000;              ///< the cycle of the last missed deadline
};

bool Core::ends(RunEnd& end) const {
  if (c_.stop && c_.stop->requested()) {  // a stop request: the run ends here, as at its end
    end.how = RunEnd::kInterrupted;
    if (c_.progress) say_stopped(*c_.stop, robot_.time());
    return true;
  }
  if (robot_.faulted_and_released()) {  // a real robot's fault, the arms handed back: nothing left to command
    end.how = RunEnd::kFault;
    return true;
  }
  if (source_.end_requested()) {  // the operator ended the session (docs/xr.md)
    end.how = RunEnd::kOperatorEnded;
    if (c_.progress) std::fprintf(stderr, "ulna run: the operator ended the session at t = %.2f s\n", robot_.time());
    return true;
  }
  return false;
}

void Core::cycle(long k) {
  const double t = robot_.time();
  // the operator: every sample due by now, into its slot (the latest one wins), unless a tap
  // holds the input (the viewer's pause or e-stop: hold, then the safe stop after 0.5 s)
  const bool hold = std::any_of(taps_.begin(), taps_.end(), [](const Tap* tap) { return tap->holds_input(); });
  if (!hold) source_.due(t, slots_, sink_);
  if (c_.interlock_at >= 0) ctl_.set_interlock(t >= c_.interlock_at - 1e-9 && t < c_.interlock_at + c_.interlock_for - 1e-9);
  for (Tap* tap : taps_) tap->before_cycle();  // outside the cycle's timing
  std::copy(tau_.begin(), tau_.end(), effort_.begin());
  const auto c0 = Clock::now();
  ctl_.step(t, robot_.joint_positions(), robot_.joint_velocities(), robot_.touch(), slots_, tau_);
  const CommandView command{t, ctl_, robot_, effort_, tau_};
  for (Tap* tap : taps_) tap->on_command(command);
  const auto c1 = Clock::now();
  const double epoch = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const auto qd = robot_.joint_velocities();
  std::copy_n(qd.begin(), std::min(qd.size(), qd_.size()), qd_.begin());
  if (motors_) {  // the robot's motors close their own PD loop: gains and feed-forward
    ctl_.motor_commands(robot_.joint_positions(), robot_.joint_velocities(), tau_, kp_, kd_, ff_);
    robot_.command_motors(MotorCommands{ctl_.commands(), ctl_.command_velocities(), kp_, kd_, ff_});
  } else {
    robot_.command_torques(tau_);
  }
  robot_.step();
  const CycleView view{robot_.time(),
                       ctl_,
                       robot_,
                       k,
                       std::chrono::duration<double, std::micro>(c1 - c0).count(),
                       c_.headless ? -1 : deadline_misses,
                       last_miss_,
                       t,
                       qd_,
                       tau_,
                       c1,
                       epoch};
  for (Tap* tap : taps_) tap->on_cycle(view);
  pace(k);
}

void Core::pace(long k) {
  if (c_.headless) return;
  const auto deadline = wall0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>((k + 1) * c_.period));
  if (Clock::now() > deadline) {
    ++deadline_misses;
    last_miss_ = k;
  } else {
    std::this_thread::sleep_until(deadline);
  }
}

}  // namespace

const char* to_string(RunEnd::How how) noexcept {
  switch (how) {
    case RunEnd::kInterrupted:
      return "interrupted";
    case RunEnd::kFault:
      return "fault";
    case RunEnd::kError:
      return "error";
    case RunEnd::kOperatorEnded:
      return "operator_ended";
    case RunEnd::kInputDone:
      break;
  }
  return "input_done";
}

void write_run_end(RunReport& report, const RunEnd& end, const StopRequest* stop) {
  report.ended = to_string(end.how);
  report.signal.reset();
  report.error.reset();
  if (end.how == RunEnd::kInterrupted) {
    const char* name = stop ? stop_signal_name(stop->signal.load()) : nullptr;
    report.signal = name ? Nullable<std::string>(name) : Nullable<std::string>();
  }
  if (end.how == RunEnd::kError) report.error = end.error;
}

LoopResult run_cycles(const LoopConfig& c, Robot& robot, control::Controller& ctl, SampleSource& source,
                      std::span<Tap* const> taps) {
  Core core(c, robot, ctl, source, taps);
  for (Tap* tap : taps) tap->on_start(LoopStart{c.cycles, c.period, c.headless});
  LoopResult r;
  std::unique_ptr<LoopPriority> priority;
  if (!c.headless) priority = std::make_unique<LoopPriority>();  // real time: the loop first
  core.wall0 = Clock::now();
  // how the run ends (docs/teleoperation.md, "How a run ends"): its input done, a stop request,
  // or an error in the loop, after which the robot holds where it is and the report is still made
  try {
    for (long k = 0; k < c.cycles && !core.ends(r.end); ++k) core.cycle(k);
  } catch (const std::exception& e) {
    r.end.how = RunEnd::kError;
    r.end.error = e.what();
    robot.command_positions(robot.joint_positions());
  }
  r.wall_s = std::chrono::duration<double>(Clock::now() - core.wall0).count();
  r.deadline_misses = core.deadline_misses;
  for (Tap* tap : taps) tap->on_end(r.end);  // complete on disk before the viewer serves on (which may last hours)
  if (priority) r.priority = priority->got();
  return r;
}

RunReport finish_report(RunReport head, LoopResult& r, const LoopConfig& c, const SampleSource& source,
                        std::span<Tap* const> taps) {
  RunReport report = std::move(head);
  report.mode = c.headless ? "headless" : "realtime";
  report.wall_s = r.wall_s;
  if (!c.headless) {
    report.deadline_misses = r.deadline_misses;
    report.loop_priority = r.priority;
  }
  for (const Tap* tap : taps) tap->report(report);
  source.report(report);
  for (Tap* tap : taps) tap->on_report(report, r.end);  // the episode: complete on disk, with the report
  write_run_end(report, r.end, c.stop);
  for (Tap* tap : taps) tap->on_finished(report);
  return report;
}

}  // namespace ulna::teleop
