// `ulna report` (a run report as a page, or compared with another) and `ulna record` (session
// files); docs/teleoperation.md. (`ulna bench cycle`: cmd_bench.cpp.)
#include <cstdio>
#include <fstream>
#include <string>

#include "commands.hpp"
#include "io/pose_json.hpp"
#include "programs/run_command.hpp"
#include "programs/run_summary.hpp"
#include "run_cli.hpp"
#include "teleop/report_compare.hpp"
#include "teleop/report_html.hpp"

namespace ulna::cli {
namespace {

void register_report(CLI::App& app) {
  static std::string rep_in, rep_html, rep_cmp, rep_row;
  auto* rep = app.add_subcommand("report", "a run report as an HTML page with plots, or compared with another");
  rep->footer(
      "--html: plots of the minimum distances per category (with d_stop and d_slow), the avoidance\n"
      "scale of each arm, the tracking error and the cycle time (log scale), avoidance episodes\n"
      "shaded; and the whole report in groups (run, tracking, safety, input, timing, hands) with\n"
      "units. One self-contained file: uPlot inlined, nothing loaded from the network.\n"
      "--compare: whether RUN reproduces this report within the tolerances of docs/distributed.md;\n"
      "exit code 1 if not.\n\n"
      "Examples:\n  ulna run --headless --scenario cross-arms --report r.json && ulna report r.json --html r.html\n"
      "  ulna report r.json --compare four.json   # four.json: scripts/netns-run.sh --local --scenario cross-arms --report "
      "four.json");
  rep->add_option("report", rep_in, "a report from ulna run --report (or ulna node control --report)")
      ->required()
      ->check(CLI::ExistingFile);
  rep->add_option("--html", rep_html, "the page to write");
  rep->add_option("--compare", rep_cmp, "another report to check against this one")->check(CLI::ExistingFile);
  rep->add_option("--latency-row", rep_row, "print one table row NAME: a node report's latency (scripts/bench-nodes.sh)");
  rep->callback([] {
    const teleop::RunReport r = teleop::read_run_report(rep_in);
    if (rep_html.empty() && rep_cmp.empty() && rep_row.empty()) throw CLI::RequiredError("--html, --compare or --latency-row");
    if (!rep_row.empty()) programs::print_latency_row(r, rep_in, rep_row);
    if (!rep_html.empty()) {  // the page made before the file is opened: a refused report leaves no empty page
      if (const auto why = teleop::run_report_problem(r); !why.empty())
        throw std::runtime_error(rep_in + ": not a run report: " + why);
      const std::string page = teleop::report_html(r);
      std::ofstream o(rep_html);
      if (!o) throw std::runtime_error("cannot write " + rep_html);
      o << page;
      std::fprintf(stderr, "ulna report: %zu avoidance episodes; wrote %s\n", teleop::avoidance_episodes(r).size(),
                   rep_html.c_str());
    }
    if (!rep_cmp.empty() && programs::print_comparison(r, teleop::read_run_report(rep_cmp)) != 0) exit_code() = 1;
  });
}

void register_record(CLI::App& app) {
  static RunCli rec;
  static std::string out;
  auto* record = app.add_subcommand("record", "write a session file (JSON Lines) from a scenario or another session");
  record->footer(
      "Examples:\n"
      "  ulna record --scenario reach --noise 0.001 --rot-noise 0.0087 --out reach_noisy.jsonl\n"
      "  ulna record --session data/sessions/reach_noisy.jsonl --out cleaned.jsonl");
  add_source_options(record, rec.o);
  record->add_option("--out", out, "output file (- for stdout)")->required();
  record->callback([] { programs::record_session(rec.o, out); });
}

}  // namespace

void register_report_commands(CLI::App& app) {
  register_report(app);
  register_record(app);
}

}  // namespace ulna::cli
