// ulna — the control cycle's stage 1: each side's mode from the freshness of its tracker
// input (docs/teleoperation.md, "Input faults").
//
//   waiting ──first good sample──▶ tracking ◀──▶ holding (input older than stale_hold)
//                                     │                 │ (older than stale_stop)
//                                     ▼                 ▼
//                                  safe stop ──resume_after of good input──▶ tracking
//
// A latched side (repeated command faults) stays in its safe stop until re-engaged.
#pragma once

#include "ulna/control/side.hpp"

namespace ulna::control {

struct ModeConfig {
  double stale_hold = 0.05;    ///< no good tracker sample for this long: hold [s]
  double stale_stop = 0.5;     ///< ... for this long: safe stop [s]
  double resume_after = 0.3;   ///< good samples needed to leave a safe stop [s]
  int fault_latch = 3;         ///< after this many command-fault episodes a side stays in its safe stop until re-engaged
};

struct ModeState {
  SideMode mode = SideMode::kWaiting;
  double t_resume_start = -1;  ///< first good sample after a safe stop (< 0: none yet) [s]
  double t_ramp = -1e9;        ///< when the side started tracking or left its last safe stop (the velocity ramp restarts) [s]
  bool latched = false;        ///< held in the safe stop until re-engaged
};

/// What a step changed, for the counters.
struct ModeChange {
  bool stale_hold = false;     ///< tracking -> holding
  bool safe_stop = false;      ///< into a safe stop
};

/// The mode at time t, given whether a good sample arrived this cycle and the age of the last
/// good one [s] (infinite: never).
ModeChange step_mode(const ModeConfig& c, ModeState& s, bool good_now, double age, double t) noexcept;

}  // namespace ulna::control
