// ulna report: a run report (ulna run --report) as a self-contained HTML page with plots.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "teleop/run_report.hpp"

namespace ulna::teleop {

/// Why `report` is not a run report (ulna run --report, ulna node control --report), or "": it
/// has at least one of a run report's fields (duration_s, cycles, tracking, series).
std::string run_report_problem(const RunReport& report);

/// The page: a summary table and SVG plots of distances (with the avoidance thresholds),
/// the avoidance scale per arm, the tracking error and the cycle time, avoidance episodes
/// shaded on every plot. No scripts, no external resources. Throws std::invalid_argument
/// "not a run report: ..." for anything run_report_problem() refuses (a page of nothing is
/// never written).
std::string report_html(const RunReport& report);

/// The avoidance episodes of a report: [start, end] times [s] where either arm's scale < 1.
std::vector<std::pair<double, double>> avoidance_episodes(const RunReport& report);

}  // namespace ulna::teleop
