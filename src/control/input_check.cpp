// The input gate of the trackers and the gloves (include/ulna/control/input_check.hpp).
#include "ulna/control/input_check.hpp"

#include <algorithm>
#include <cmath>

namespace ulna::control {

InputVerdict check_tracker(const TrackerCheckConfig& c, const ArmParams& arm, TrackerTrack& track, const TrackerSample& sample,
                           double& dt) noexcept {
  if (validate_pose(sample.X_ST) != nullptr || !std::isfinite(sample.t)) return InputVerdict::kInvalid;
  if (track.have_good && sample.t <= track.t_good) return InputVerdict::kFrozen;  // nothing new: a stalled tracker
  const Eigen::Vector3d elbow = sample.X_ST.p + arm.forearm * sample.X_ST.R.col(2);
  if (sample.X_ST.p.norm() > arm.upper_arm + arm.forearm + c.workspace_margin ||
      std::abs(elbow.norm() - arm.upper_arm) > c.max_residual) {
    return InputVerdict::kOutside;
  }
  bool reanchored = false;
  if (track.have_good) {
    const double gap = std::max(0.0, sample.t - track.t_good);
    const double dp = (sample.X_ST.p - track.last_accepted.p).norm();
    const double da = rotation_distance(sample.X_ST.R, track.last_accepted.R);
    const bool jump = dp > c.jump_distance + c.operator_speed * gap || da > c.jump_angle + c.operator_turn_rate * gap;
    if (jump) {
      // A lone spike is rejected; a jump that the next samples confirm (the tracker really
      // is there now) re-anchors the track, and the command limits make the catch-up smooth.
      const bool consistent = track.jump.pending() && (sample.X_ST.p - track.jump_candidate.p).norm() < c.jump_distance &&
                              rotation_distance(sample.X_ST.R, track.jump_candidate.R) < c.jump_angle;
      const bool confirmed = track.jump.confirmed(consistent, c.jump_confirm);
      track.jump_candidate = sample.X_ST;
      if (!confirmed) return InputVerdict::kJump;
      reanchored = true;
    }
  }
  track.jump.clear();
  dt = track.have_good ? sample.t - track.t_good : 0.0;
  track.last_accepted = sample.X_ST;
  track.have_good = true;
  track.t_good = sample.t;
  return reanchored ? InputVerdict::kReanchored : InputVerdict::kAccepted;
}

InputVerdict check_glove(const GloveCheckConfig& c, std::span<const double> lower, std::span<const double> upper,
                         GloveTrack& track, const GloveSample& gs, double t) noexcept {
  std::array<double, kGloveValues> v;
  v[0] = gs.wrist_pitch;
  v[1] = gs.wrist_yaw;
  for (int k = 0; k < kHandJoints; ++k) v[2 + k] = gs.hand[k];
  bool finite = std::isfinite(gs.t);
  for (double x : v) finite = finite && std::isfinite(x);
  if (!finite) return InputVerdict::kInvalid;
  for (int k = 0; k < kGloveValues; ++k) {
    if (v[k] < lower[k] - c.range_margin || v[k] > upper[k] + c.range_margin) return InputVerdict::kOutside;
  }
  const double gdt = gs.t - track.t_stamp;
  if (track.have && !(gdt > 0.0)) return InputVerdict::kFrozen;  // nothing new: a stalled glove (or its clock went back)
  bool reanchored = false;
  if (track.have) {
    // faster than a hand moves: a lone spike is rejected, a jump that the next samples
    // confirm re-anchors (the command limits make the catch-up smooth), as for the tracker
    const double allowed = c.jump + c.max_rate * std::max(0.0, gdt);
    bool jump = false;
    for (int k = 0; k < kGloveValues; ++k) jump = jump || std::abs(v[k] - track.target[k]) > allowed;
    if (jump) {
      bool consistent = track.jump.pending();
      for (int k = 0; k < kGloveValues && consistent; ++k) consistent = std::abs(v[k] - track.candidate[k]) < c.jump;
      const bool confirmed = track.jump.confirmed(consistent, c.jump_confirm);
      track.candidate = v;
      if (!confirmed) return InputVerdict::kJump;
      reanchored = true;
    }
  }
  track.jump.clear();
  // the rate between consecutive samples predicts the next; samples closer than kMinSampleDt
  // say nothing about it (and would blow it up)
  const bool fresh = track.have && !reanchored && gdt >= kMinSampleDt && gdt < 0.1;
  for (int k = 0; k < kGloveValues; ++k) {
    track.velocity[k] = fresh ? std::clamp((v[k] - track.target[k]) / gdt, -c.max_rate, c.max_rate) : 0.0;
    track.target[k] = v[k];
  }
  track.have = true;
  track.t_seen = t;
  track.t_stamp = gs.t;
  return reanchored ? InputVerdict::kReanchored : InputVerdict::kAccepted;
}

}  // namespace ulna::control
