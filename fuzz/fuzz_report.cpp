// Run reports (`ulna report`): read as the typed report (and back), --compare against itself and
// a real-shaped report, --html.
#include <stdexcept>

#include "fuzz_common.hpp"
#include "io/json_input.hpp"
#include "teleop/report_compare.hpp"
#include "teleop/report_html.hpp"
#include "teleop/run_report.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  const nlohmann::json r =
      ulna::io::parse_json(ulna::fuzz::text(data, size), {ulna::io::kMaxJsonFileBytes, ulna::io::kMaxJsonFileDepth}, why);
  if (r.is_discarded()) return 0;
  ulna::teleop::RunReport report;
  try {  // read as `ulna report` reads a file: a field of the wrong type refused, naming it
    report = ulna::teleop::run_report_from_json(r, "fuzz.json");
  } catch (const std::invalid_argument&) {
    return 0;
  }
  if (ulna::teleop::to_json(ulna::teleop::run_report_from_json(ulna::teleop::to_json(report))) != ulna::teleop::to_json(report)) {
    __builtin_trap();  // what it read, written and read again, is what it wrote
  }
  static const ulna::teleop::RunReport reference =
      ulna::teleop::run_report_from_json(nlohmann::json::parse(R"({"self_contacts": 0, "safe_stops": 0, "nan_commands": 0,
    "input": {"samples": 10}, "tracking": {"joint_rms_rad": 0.1}, "min_distance": {"arm_arm": 0.1},
    "objects": {"cube": {"max_lift_m": 0.1}}, "avoidance": {"stops": 1}})"));
  (void)ulna::teleop::compare_reports(report, report);
  (void)ulna::teleop::compare_reports(reference, report);
  (void)ulna::teleop::compare_reports(report, reference);
  if (!ulna::teleop::run_report_problem(report).empty()) {  // not a run report: refused, no page
    try {
      (void)ulna::teleop::report_html(report);
    } catch (const std::invalid_argument&) {
      return 0;
    }
    __builtin_trap();
  }
  const std::string html = ulna::teleop::report_html(report);
  // every string of the report is escaped: the only scripts are the report's own (with uPlot,
  // the plots' numbers, uPlot and the plots: three, once; without it none)
  auto count = [&](const char* what) {
    std::size_t n = 0;
    for (auto at = html.find(what); at != std::string::npos; at = html.find(what, at + 1)) ++n;
    return n;
  };
  const std::size_t own = count("<script type='application/json' id='ulna-data'>");
  if (own > 1 || count("<script") != 3 * own || count("</script") != 3 * own) __builtin_trap();
  return 0;
}
