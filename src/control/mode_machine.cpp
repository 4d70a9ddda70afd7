// Stage 1: each side's mode (include/ulna/control/mode_machine.hpp).
#include "ulna/control/mode_machine.hpp"

namespace ulna::control {

ModeChange step_mode(const ModeConfig& c, ModeState& s, bool good_now, double age, double t) noexcept {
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
      if (age <= c.stale_hold) {
        if (s.t_resume_start < 0) s.t_resume_start = t;
        if (t - s.t_resume_start >= c.resume_after) {
          s.mode = SideMode::kTracking;
          s.t_resume_start = -1;
          s.t_ramp = t;  // the operator may be far from where the arm stopped: catch up gently
        }
      } else {
        s.t_resume_start = -1;
      }
      break;
  }
  return {s.mode == SideMode::kHolding && before == SideMode::kTracking,
          s.mode == SideMode::kSafeStop && before != SideMode::kSafeStop};
}

}  // namespace ulna::control
