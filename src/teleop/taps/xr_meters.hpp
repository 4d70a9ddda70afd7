// ulna — the headset's meters as loop taps (src/teleop/loop.hpp; docs/xr.md): the input to
// command latency, where the elbows went, the hands' targets against the robot's joints, and
// the glove calibration's hand poses (--record-hands); each its part of the report's `xr`.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "teleop/loop.hpp"
#include "teleop/taps/line_writer.hpp"
#include "teleop/xr_source.hpp"
#include "ulna/stats.hpp"

namespace ulna::sim {
struct RobotContext;
class SimRobot;
}  // namespace ulna::sim

namespace ulna::teleop {

/// XR input to joint command, for every sample a cycle took (per side the newest it delivered:
/// the one its controller takes): the page's clock (epoch seconds; the same machine's clock on
/// loopback) to when the cycle's commands existed, and the server's share alone.
class XrLatencyTap final : public Tap {
 public:
  void on_sample(const SampleView& s) noexcept override;
  void on_cycle(const CycleView& v) override;
  void report(nlohmann::json& report) const override;
  /// The last sample's input to command [ms] (-1: none yet), for the live viewer.
  double last_ms() const noexcept { return last_ms_; }

 private:
  struct Stamp {
    std::chrono::steady_clock::time_point received;
    double t_page = 0.0;
  };
  std::array<Stamp, 2> stamps_{};
  std::array<bool, 2> stamped_{};
  LogHistogram input_to_command_, receipt_to_command_;  // [ms]
  double last_ms_ = -1.0;
  long unmeasured_ = 0, superseded_ = 0;  // no latency value (a foreign page clock); superseded in a cycle
};

/// Where the elbows went: the target (the retargeted tracker's elbow) and the robot's (its
/// elbow joint's anchor), in the world, at 10 Hz while the arm tracks (at most 4000 rows).
class XrElbowsTap final : public Tap {
 public:
  /// `ctx` and `sim` (the robot the loop drives) outlive the tap.
  XrElbowsTap(const sim::RobotContext& ctx, const sim::SimRobot& sim);
  void on_cycle(const CycleView& v) override;
  void report(nlohmann::json& report) const override;

 private:
  const sim::RobotContext& ctx_;
  const sim::SimRobot& sim_;
  std::vector<std::array<double, 8>> rows_;  ///< t, side, target xyz, actual xyz [s], [m]
  std::array<double, 2> sq_{0.0, 0.0};
  std::array<long, 2> n_{0, 0};
};

/// The hands: the glove's targets and the robot's joints in the 20 hand slots, at 10 Hz while
/// a hand is tracked (at most 4000 rows: t, side, 20 targets, 20 actual).
class XrHandsTap final : public Tap {
 public:
  /// `xr` outlives the tap; `setup` names the hand joints; `estimate` the forearm's estimate.
  XrHandsTap(const XrSource& xr, const control::ControlSetup& setup, std::string estimate);
  void on_sample(const SampleView& s) noexcept override;
  void on_cycle(const CycleView& v) override;
  void report(nlohmann::json& report) const override;

 private:
  const XrSource& xr_;
  std::array<std::array<int, kHandJoints>, 2> joints_{};  ///< each side's hand joints (robot order; -1 none)
  std::string estimate_;
  std::array<GloveSample, 2> last_glove_{};
  std::array<double, 2> glove_t_{-1.0, -1.0};  ///< the run's time of each side's last glove sample [s]
  std::vector<std::array<double, 2 + 2 * kHandJoints>> rows_;
};

/// --record-hands: every tracked hand held in a glove calibration pose, as `ulna glove
/// calibrate` reads it ({"t", "side", "pose", "glove_raw"}), written by a thread of its own;
/// without a file the report's hand_poses is null.
class XrHandPosesTap final : public Tap {
 public:
  struct Line {
    double t = 0.0;
    int side = 0;
    std::string_view pose;  ///< the XrSource's pose name (it outlives the writer)
    std::array<double, hand::kHumanJoints> raw{};
  };
  using Writer = LineWriter<Line, void (*)(std::ostream&, const Line&)>;
  /// `path` empty: nothing recorded; else created (throws "cannot write PATH").
  XrHandPosesTap(const XrSource& xr, const std::string& path, bool block_when_full);
  void on_sample(const SampleView& s) noexcept override;
  void on_end(RunEnd& end) override;
  void report(nlohmann::json& report) const override;

 private:
  const XrSource& xr_;
  std::unique_ptr<Writer> writer_;
  long written_ = 0;
};

}  // namespace ulna::teleop
