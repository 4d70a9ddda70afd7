// ulna — the control cycle's mode machine (Stage::kModeMachine, stages.hpp): each side's mode from the freshness of its tracker
// input (docs/teleoperation.md, "Input faults").
//
//   waiting ──first good sample──▶ tracking ◀──▶ holding (input older than stale_hold)
//                                     │                 │ (older than stale_stop)
//                                     ▼                 ▼
//                                  safe stop ──resume_after of good input──▶ tracking
//
// Leaving a safe stop is judged on the good samples' own time stamps (docs/teleoperation.md,
// "Input faults"; docs/xr.md, "Recovery"): at least resume_samples consecutive good samples
// covering resume_after of sample time, no two of them further apart than resume_gap. A
// headset's uneven frame times (gaps of 80 ms among 11 ms ones) do not restart the count; a
// gap longer than resume_gap, a rejected or missing sample stream does.
// A latched side (repeated command faults) stays in its safe stop until re-engaged.
#pragma once

#include "ulna/control/side.hpp"

namespace ulna::control {

struct ModeConfig {
  double stale_hold = 0.05;   ///< no good tracker sample for this long: hold [s]
  double stale_stop = 0.5;    ///< ... for this long: safe stop [s]
  double resume_after = 0.3;  ///< good input needed to leave a safe stop: the samples' time span [s]
  double resume_gap = 0.1;    ///< ... with no sample-time gap longer than this [s]
  int resume_samples = 5;     ///< ... and at least this many consecutive good samples
  int fault_latch = 3;        ///< after this many command-fault episodes a side stays in its safe stop until re-engaged
};

struct ModeState {
  SideMode mode = SideMode::kWaiting;
  double t_resume_start = -1;  ///< the time stamp of the first good sample of the resume count (< 0: none yet) [s]
  double t_resume_last = -1;   ///< ... of its latest [s]
  int resume_count = 0;        ///< consecutive good samples counted toward leaving the safe stop
  double t_ramp = -1e9;        ///< when the side started tracking or left its last safe stop (the velocity ramp restarts) [s]
  bool latched = false;        ///< held in the safe stop until re-engaged
};

/// What a step changed, for the counters.
struct ModeChange {
  bool stale_hold = false;  ///< tracking -> holding
  bool safe_stop = false;   ///< into a safe stop
};

/// The mode at time t, given whether a good sample arrived this cycle, the age of the last
/// good one [s] (infinite: never) and that sample's own time stamp `t_sample` [s] (good_now).
ModeChange step_mode(const ModeConfig& c, ModeState& s, bool good_now, double age, double t, double t_sample) noexcept;

/// The resume count starts again (a fault put the side in its safe stop, or it was re-engaged).
inline void restart_resume(ModeState& s) noexcept {
  s.t_resume_start = s.t_resume_last = -1;
  s.resume_count = 0;
}

/// What a side in its safe stop still waits for: the good input's time [s] (0 when only the
/// sample count is short), and the good samples still needed; both 0 outside a safe stop.
/// A latched side waits to be re-engaged (ModeState::latched).
struct ResumeNeed {
  double seconds = 0.0;
  int samples = 0;
};
ResumeNeed resume_need(const ModeConfig& c, const ModeState& s) noexcept;

}  // namespace ulna::control
