// `ulna run`'s body (docs/teleoperation.md): the loop on the simulated robot or on a robot
// behind Unitree's interface, the report written (FILE.partial, renamed once complete) and
// summarised, the viewer served on after the run, the exit code by how the run ended.
// apps/ulna/cmd_run.cpp parses the command line into a RunCommand.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "teleop/teleop.hpp"
#include "unitree/dex3_touch.hpp"

namespace ulna::programs {

/// What `ulna run` was asked (the loop's options, and how its ends are handled).
struct RunCommand {
  teleop::RunOptions o;
  std::string report;  ///< the JSON report's path; empty: stdout (not at a terminal)
  bool headless = false;
  bool quiet = false;
  bool exit_when_done = false;  ///< with --serve: end when the run ends instead of serving on
  // --robot unitree-hg / unitree-go: a robot behind Unitree's low-level interface (docs/unitree.md)
  std::string robot = "sim";
  std::string unitree_channel = "arm_sdk";
  int domain = -1;
  bool dry_run = false;
  std::string command_log;
  double state_timeout_ms = 8.0;
  double weight_ramp = 2.0;
  double gain_scale = 1.0;       ///< the motor gain caps' scale (> 1: stiffer than Unitree's clients, warned)
  bool unitree_gains = false;    ///< the simulated robot with the law's gains capped as on Unitree's motors
  std::string motor_fault_mask;  ///< hex; empty: unitree::kMotorFaultBits
  double dex3_pressure_scale = unitree::Dex3TouchConfig{}.pressure_scale;  ///< [N per unit of Unitree's pressure]
  bool release_locomotion = false;  ///< lowcmd: release the robot's locomotion controller first
  double switcher_timeout = 2.0;    ///< [s] each motion switcher request
};

/// The run, with the stop signals as its stop for its whole length; the report delivered as
/// soon as the run is done. Returns the exit code: 0 its input done, 1 a fault or an error, 128 +
/// the signal when a stop signal ended it or cut its release short (130 SIGINT, 143 SIGTERM).
/// Throws when the run could not be made (no report then; an earlier one left as it was).
int run_command(RunCommand& r);

/// `ulna record`: the run's source (a scenario or a session, cut to o.duration if set) as a
/// session file at `out` ("-": stdout); throws when it cannot be written.
void record_session(const teleop::RunOptions& o, const std::string& out);

}  // namespace ulna::programs
