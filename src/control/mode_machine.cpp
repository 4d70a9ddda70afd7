// Stage::kModeMachine: each side's mode (include/ulna/control/mode_machine.hpp).
#include "ulna/control/mode_machine.hpp"

#include <algorithm>

namespace ulna::control {

namespace {

/// One good sample stamped `t_sample` counted toward leaving the safe stop; true once enough.
bool count_resume(const ModeConfig& c, ModeState& s, double t_sample) noexcept {
  const bool continues = s.resume_count > 0 && t_sample >= s.t_resume_last && t_sample - s.t_resume_last <= c.resume_gap;
  if (!continues) {
    s.resume_count = 0;
    s.t_resume_start = t_sample;
  }
  ++s.resume_count;
  s.t_resume_last = t_sample;
  return s.resume_count >= c.resume_samples && t_sample - s.t_resume_start >= c.resume_after - 1e-9;
}

}  // namespace

ResumeNeed resume_need(const ModeConfig& c, const ModeState& s) noexcept {
  if (s.mode != SideMode::kSafeStop) return {};
  if (s.resume_count == 0) return {c.resume_after, c.resume_samples};
  return {std::max(0.0, c.resume_after - (s.t_resume_last - s.t_resume_start)), std::max(0, c.resume_samples - s.resume_count)};
}

ModeChange step_mode(const ModeConfig& c, ModeState& s, bool good_now, double age, double t, double t_sample) noexcept {
  const SideMode before = s.mode;
  switch (s.mode) {
    case SideMode::kWaiting:
      if (good_now) {
        s.mode = SideMode::kTracking;
        s.t_ramp = t;  // the first sample may be far from the robot: ramp from here
      }
      break;
    case SideMode::kTracking:
    case SideMode::kHolding:
      if (age > c.stale_stop) {
        s.mode = SideMode::kSafeStop;
      } else if (age > c.stale_hold) {
        s.mode = SideMode::kHolding;
      } else {
        s.mode = SideMode::kTracking;
      }
      break;
    case SideMode::kSafeStop:
      if (s.latched) break;  // repeated command faults: held until re-engaged
      // judged on the samples' own time stamps, not on when the cycles saw them: a source whose
      // samples come unevenly (a headset's frames) resumes as one whose samples come evenly
      if (good_now && count_resume(c, s, t_sample)) {
        s.mode = SideMode::kTracking;
        restart_resume(s);
        s.t_ramp = t;  // the operator may be far from where the arm stopped: catch up gently
      } else if (!good_now && !(age <= c.stale_stop)) {
        restart_resume(s);  // the input is gone again (or never was): nothing counts yet
      }
      break;
  }
  return {s.mode == SideMode::kHolding && before == SideMode::kTracking,
          s.mode == SideMode::kSafeStop && before != SideMode::kSafeStop};
}

}  // namespace ulna::control
