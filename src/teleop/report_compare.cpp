#include "teleop/report_compare.hpp"

#include <cmath>

namespace ulna::teleop {
namespace {

using nlohmann::json;

const json* at(const json& j, const std::string& dotted) {
  const json* p = &j;
  std::size_t start = 0;
  while (start <= dotted.size()) {
    const std::size_t dot = dotted.find('.', start);
    const std::string part = dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!p->is_object() || !p->contains(part)) return nullptr;
    p = &(*p)[part];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return p->is_number() ? p : nullptr;
}

}  // namespace

std::vector<ReportCheck> compare_reports(const json& reference, const json& run) {
  std::vector<ReportCheck> out;
  // required: a run report has it; missing in either report is a failed check, never a skip
  auto check = [&](const std::string& key, double rel, double abs, bool required = true) {
    const json* a = at(reference, key);
    const json* b = at(run, key);
    if (a == nullptr || b == nullptr) {
      if (!required && a == nullptr) return;  // an optional key the reference does not have
      ReportCheck c{key, a ? a->get<double>() : std::nan(""), b ? b->get<double>() : std::nan(""), 0.0, false, {}};
      c.note = a == nullptr ? "missing in the reference" : "missing in the run";
      out.push_back(c);
      return;
    }
    ReportCheck c{key, a->get<double>(), b->get<double>(), 0.0, false, {}};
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
  if (const auto it = reference.find("min_distance"); it != reference.end() && it->is_object()) {
    for (const auto& [cat, v] : it->items()) check("min_distance." + cat, 0.0, 0.002, false);
  }
  check("avoidance.stops", 0.5, 5.0);  // episodes: sensitive to timing at the boundary
  for (const char* side : {"right", "left"}) {
    for (const char* f : {"thumb", "index", "middle", "ring", "little"}) {
      check(std::string("feedback.") + side + "." + f, 0.0, 1.0, false);
    }
  }
  if (const auto it = reference.find("objects"); it != reference.end() && it->is_object() && run.contains("objects")) {
    for (const auto& [name, v] : it->items()) check("objects." + name + ".max_lift_m", 0.0, 0.01, false);
  }
  return out;
}

}  // namespace ulna::teleop
