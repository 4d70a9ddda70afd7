// A run report read back for a person (`ulna run`'s summary on stderr) and for a table
// (`ulna report --latency-row`, `--compare`); docs/teleoperation.md has the report's fields.
#pragma once

#include <string>

#include "teleop/run_report.hpp"

namespace ulna::programs {

/// The run's summary on stderr: the cycle, tracking, self contacts, avoidance, the input
/// rejected, objects and the neck, the episode, deadlines missed (a warning above 1 %).
void print_summary(const teleop::RunReport& r);
/// One table row NAME of a node report's latencies (median and p99, tracker to command and
/// transport); throws naming `path` when the report has none.
void print_latency_row(const teleop::RunReport& r, const std::string& path, const std::string& name);
/// The table of checks of `run` against `reference` (teleop::compare_reports); 1 when one is
/// outside its tolerance, else 0.
int print_comparison(const teleop::RunReport& reference, const teleop::RunReport& run);

}  // namespace ulna::programs
