#include "teleop/report_compare.hpp"

#include <algorithm>
#include <cmath>

namespace ulna::teleop {
std::vector<ReportCheck> compare_reports(const RunReport& reference_report, const RunReport& run_report) {
  std::vector<ReportCheck> out;
  // field by field: every number of either report by its dotted name (run_report.hpp)
  const std::map<std::string, double> reference = report_numbers(reference_report), run = report_numbers(run_report);
  auto at = [](const std::map<std::string, double>& numbers, const std::string& key) -> const double* {
    const auto it = numbers.find(key);
    return it == numbers.end() ? nullptr : &it->second;
  };
  // required: a run report has it; missing in either report is a failed check, never a skip
  auto check = [&](const std::string& key, double rel, double abs, bool required = true) {
    const double* a = at(reference, key);
    const double* b = at(run, key);
    if (a == nullptr || b == nullptr) {
      if (!required && a == nullptr) return;  // an optional key the reference does not have
      ReportCheck c{key, a ? *a : std::nan(""), b ? *b : std::nan(""), 0.0, false, {}};
      c.note = a == nullptr ? "missing in the reference" : "missing in the run";
      out.push_back(c);
      return;
    }
    ReportCheck c{key, *a, *b, 0.0, false, {}};
    c.tolerance = rel * std::abs(c.reference) + abs;
    c.ok = std::abs(c.value - c.reference) <= c.tolerance;
    out.push_back(c);
  };
  for (const char* k : {"self_contacts", "safe_stops", "nan_commands", "input.invalid", "input.outside_workspace", "input.jumps",
                        "input.frozen", "input.glove_rejected", "input.glove_dropouts"}) {
    check(k, 0.0, 0.0);
  }
  // counts newer ulna reports have: equal where the reference has them
  for (const char* k : {"command_faults", "input.robot_state_invalid", "input.glove_invalid", "input.glove_outside",
                        "input.glove_jumps", "input.glove_frozen"}) {
    check(k, 0.0, 0.0, false);
  }
  check("input.samples", 0.01, 0.0);
  for (const char* k : {"tracking.joint_rms_rad", "tracking.joint_rms_free_rad", "tracking.wrist_pos_rms_m"}) {
    check(k, 0.05, 1e-3);
  }
  if (reference_report.min_distance) {  // the categories in the file's order (sorted by name)
    std::vector<std::string> categories;
    DistanceReport::fields(*reference_report.min_distance, [&](const char* cat, const auto&) { categories.emplace_back(cat); });
    std::sort(categories.begin(), categories.end());
    for (const std::string& cat : categories) check("min_distance." + cat, 0.0, 0.002, false);
  }
  check("avoidance.stops", 0.5, 5.0);  // episodes: sensitive to timing at the boundary
  for (const char* side : {"right", "left"}) {
    for (const char* f : {"thumb", "index", "middle", "ring", "little"}) {
      check(std::string("feedback.") + side + "." + f, 0.0, 1.0, false);
    }
  }
  if (reference_report.objects && run_report.objects) {
    for (const auto& [name, o] : *reference_report.objects) check("objects." + name + ".max_lift_m", 0.0, 0.01, false);
  }
  return out;
}

}  // namespace ulna::teleop
