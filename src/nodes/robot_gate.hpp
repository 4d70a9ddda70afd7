// ulna — the robot node's command gate, hold and pacing as plain code with plain data: no
// DDS, no clock of its own (docs/distributed.md, "Signed commands").
//
// A command is applied only when it is well formed (mode 0 position or 1 torque, vectors of
// the robot's joint count, finite values) and its signature verified (dds::verify, by the
// node: a valid HMAC and a sequence number newer than the last accepted). When commands stop,
// the robot holds its measured position: torque_timeout after the last accepted torque
// command (a torque computed from an old state must not act for long), position_timeout
// after the last position command.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>

namespace ulna::nodes {

struct RobotGateConfig {
  std::size_t joints = 0;          ///< the robot's joint count
  double position_timeout = 0.05;  ///< [s] without an accepted position command -> hold
  double torque_timeout = 0.01;    ///< [s] without an accepted torque command -> hold
};

enum class GateVerdict : std::uint8_t {
  kApplyTorques,    ///< apply its torques
  kApplyPositions,  ///< apply its position targets (the robot's own servo)
  kMalformed,       ///< wrong mode or sizes, or a value that is not finite (counted)
  kRefused,         ///< its signature or sequence number did not verify (counted by the verifier)
};

class RobotGate {
 public:
  explicit RobotGate(const RobotGateConfig& c) : c_(c) {}

  /// A command arrived at robot time t: its mode, vector sizes, whether every value is finite
  /// and whether it was computed from the newest state; `verify()` checks its signature and
  /// sequence number (called only for a well-formed command, so that the verifier counts those).
  template <class Verify>
  GateVerdict on_command(double t, int mode, std::size_t q_size, std::size_t tau_size, bool finite, Verify&& verify,
                         bool from_newest_state) {
    const bool torque = mode == 1;
    const bool sized = (mode == 0 || mode == 1) && q_size == c_.joints && tau_size == (torque ? c_.joints : 0);
    if (!sized) {
      ++malformed_;
      return GateVerdict::kMalformed;
    }
    if (!verify()) return GateVerdict::kRefused;
    if (!finite) {
      ++malformed_;
      return GateVerdict::kMalformed;
    }
    accept(t, torque, from_newest_state);
    return torque ? GateVerdict::kApplyTorques : GateVerdict::kApplyPositions;
  }
  /// Before each step at robot time t: true once when the commands have stopped (hold the
  /// measured position now).
  bool hold_due(double t) noexcept;
  /// Counts a step (torque steps are those under an accepted, unexpired torque command).
  void stepped() noexcept {
    if (!holding_ && torque_mode_) ++torque_steps_;
  }

  bool holding() const noexcept { return holding_; }
  bool torque_mode() const noexcept { return torque_mode_; }
  std::uint64_t malformed() const noexcept { return malformed_; }
  std::uint64_t holds() const noexcept { return holds_; }
  std::uint64_t late() const noexcept { return late_; }
  std::uint64_t torque_steps() const noexcept { return torque_steps_; }

 private:
  void accept(double t, bool torque, bool from_newest_state) noexcept;
  RobotGateConfig c_;
  bool holding_ = true, torque_mode_ = false;  // until the first accepted command: hold the start pose
  double last_accept_t_ = -1e9;
  std::uint64_t malformed_ = 0, holds_ = 0, late_ = 0, torque_steps_ = 0;
};

/// Real-time pacing of a loop of period dt on the caller's clock: the next deadline, and after
/// a stall (the host did not run us for more than a period) the schedule slips instead of
/// running the backlog back to back (a burst would apply one torque command, computed before
/// the stall, for many steps without feedback).
class Pacer {
 public:
  using Clock = std::chrono::steady_clock;
  Pacer(Clock::duration period, Clock::time_point start) : period_(period), next_(start) {}
  /// After a step, at time `now`: when to start the next one (now, after a stall).
  Clock::time_point next(Clock::time_point now) noexcept {
    next_ += period_;
    if (now > next_ + period_) {
      ++overruns_;
      next_ = now;
    }
    return next_;
  }
  std::uint64_t overruns() const noexcept { return overruns_; }

 private:
  Clock::duration period_;
  Clock::time_point next_;
  std::uint64_t overruns_ = 0;
};

}  // namespace ulna::nodes
