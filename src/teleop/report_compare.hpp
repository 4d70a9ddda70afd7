// ulna — does one run report reproduce another? (`ulna report A --compare B`; the four-node
// run against the in-process run, docs/distributed.md), field by field of the typed report
// (run_report.hpp). Each rule names a field, the reference value, the value and the tolerance.
#pragma once

#include <string>
#include <vector>

#include "teleop/run_report.hpp"

namespace ulna::teleop {

struct ReportCheck {
  std::string key;  ///< "tracking.joint_rms_rad"
  double reference = 0.0;
  double value = 0.0;
  double tolerance = 0.0;  ///< allowed |value - reference|
  bool ok = false;
  std::string note;  ///< "missing in the run" / "missing in the reference" (then ok is false)
};

/// The rules: safety counts equal (self_contacts, safe_stops, nan_commands, input faults);
/// input samples within 1%; tracking RMS within 5% + 1 mm (1 mrad); minimum distances per
/// category within 2 mm; avoidance stop episodes within 50% + 5 (their count is sensitive to
/// timing at the d_stop boundary); maximum fingertip feedback within
/// 1 N; object lifts within 1 cm (when both have objects). A required key (the counts, the
/// tracking RMS, the avoidance stops) missing in either report is a failed check, so a file
/// that is not a run report never passes; an optional key (distances, feedback, objects) the
/// reference has must be in the run too.
std::vector<ReportCheck> compare_reports(const RunReport& reference, const RunReport& run);

}  // namespace ulna::teleop
