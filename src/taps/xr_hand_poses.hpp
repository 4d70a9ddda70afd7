// ulna — the glove calibration's hand poses from the headset (--record-hands) as a loop tap
// (src/teleop/loop.hpp; docs/xr.md): the file, and the report's xr.hand_poses.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <string_view>

#include "teleop/loop.hpp"
#include "taps/line_writer.hpp"
#include "teleop/xr_source.hpp"

namespace ulna::teleop {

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
  void report(RunReport& report) const override;

 private:
  const XrSource& xr_;
  std::unique_ptr<Writer> writer_;
  long written_ = 0;
};

}  // namespace ulna::teleop
