// `ulna run`'s command line (apps/ulna/cmd_run.cpp, cmd_run_options.cpp): what it parses into
// the run's RunCommand (src/programs/run_command.hpp), and the option groups.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "programs/run_command.hpp"

namespace ulna::cli {

/// The run as the command line gives it: the RunCommand, and the options read as text
/// (apply_run_options turns them into the run's).
struct RunCli : programs::RunCommand {
  std::string gains = "scheduled";
  std::string avoidance = "on";
  std::string episode_image = "640x480";
  std::string stream_size;  ///< --stream WxH: the viewer's stereo stream, each eye
  std::string episode_images = "on";
};

/// The operator's source: --model, --scenario, --session, --duration, the scenario's noise.
void add_source_options(CLI::App* cmd, teleop::RunOptions& o);
/// What the run serves, records and retargets beyond its source (--serve, --xr, --record-episode, ...).
void add_run_options(CLI::App* cmd, RunCli& r);
/// --robot and what a robot behind Unitree's interface takes (docs/unitree.md).
void add_robot_options(CLI::App* cmd, RunCli& r);
/// `ulna report`, `ulna record` and `ulna bench cycle` (apps/ulna/cmd_report.cpp).
void register_report_commands(CLI::App& app);

}  // namespace ulna::cli
