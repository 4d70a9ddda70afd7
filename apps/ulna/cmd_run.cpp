// `ulna run`: the teleoperation loop (docs/teleoperation.md); the program is
// src/programs/run_command.cpp, this parses its command line.
#include <string>

#include "commands.hpp"
#include "programs/run_command.hpp"
#include "run_cli.hpp"

namespace ulna::cli {
namespace {

/// The checks of option values that depend on other options, before any work: a usage error
/// (exit 2) naming the option.
void check_run_options(const RunCli& r) {
  check_episode_rate(r.o.episode.rate, r.robot == "sim" ? r.o.control.period : 0.002);
  const bool duration = r.o.duration > 0;
  if (r.o.loop && !duration) throw CLI::ValidationError("--loop", "needs --duration (how long to repeat the session)");
  if (r.o.xr && (r.o.serve.empty() || !r.o.allow_control)) {
    throw CLI::ValidationError("--xr",
                               "the headset as the operator needs --serve and --allow-control (its page sends on a "
                               "control session, with the token)");
  }
  if (!r.o.xr_record_hands.empty() && !r.o.xr)
    throw CLI::ValidationError("--record-hands", "records a headset's tracked hands: it needs --xr");
  if (r.release_locomotion && (r.robot == "sim" || r.unitree_channel != "lowcmd")) {
    throw CLI::ValidationError("--release-locomotion",
                               "releases a Unitree robot's locomotion controller for --unitree-channel "
                               "lowcmd only (arm_sdk leaves the robot its own controller)");
  }
  if (r.robot != "sim" && r.headless) throw CLI::ValidationError("--robot", r.robot + " runs in real time: drop --headless");
  if (r.robot != "sim" && (!r.o.serve.empty() || !r.o.episode.path.empty())) {
    throw CLI::ValidationError("--robot",
                               r.robot + ": --serve and --record-episode need the simulated robot's cameras and scene");
  }
}

/// The run's options from the command line's (the image sizes checked: a usage error).
void apply_run_options(RunCli& r) {
  r.o.headless = r.headless;
  r.o.control.torque.gains = r.gains == "fixed" ? control::Gains::kFixed : control::Gains::kScheduled;
  r.o.control.avoidance.enabled = r.avoidance == "on";
  r.o.progress = !r.quiet;
  parse_image_size(r.episode_image, r.o.episode.image_width, r.o.episode.image_height);
  if (!r.stream_size.empty()) parse_image_size(r.stream_size, r.o.stream_width, r.o.stream_height);
  r.o.episode.images = r.episode_images == "on";
}

int run_cli(RunCli& r) {
  check_run_options(r);
  apply_run_options(r);
  return programs::run_command(r);
}

void register_run_command(CLI::App& app) {
  static RunCli r;
  auto* cmd = app.add_subcommand("run", "teleoperate the simulated robot from a scripted operator or a session file");
  cmd->footer(
      "The seed's control device in one process: operator samples -> validation -> One Euro\n"
      "filter -> elbow-first IK and glove -> limits -> interference prediction (avoidance) ->\n"
      "inertia-scheduled torques -> the MuJoCo robot, at 1 kHz. Headless runs simulated time as\n"
      "fast as possible and repeat bit for bit; otherwise the loop is paced by the wall clock.\n"
      "Writes a JSON report (docs/teleoperation.md) to --report, or to stdout.\n\n"
      "Examples:\n"
      "  ulna run --headless --scenario cross-arms --report r.json\n"
      "  ulna run --headless --scenario fast-reach --gains fixed\n"
      "  ulna run --session data/sessions/reach_noisy.jsonl");
  add_source_options(cmd, r.o);
  cmd->add_flag("--loop", r.o.loop, "start the session again when it ends, until --duration (demos, soak tests)");
  cmd->add_flag("--headless", r.headless, "simulated time, as fast as possible (default: real time)");
  cmd->add_option("--gains", r.gains, "fixed (PD + gravity) or scheduled (inertia-scheduled computed torque)")
      ->check(CLI::IsMember({"fixed", "scheduled"}))
      ->capture_default_str();
  cmd->add_option("--avoidance", r.avoidance, "collision avoidance on or off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--report", r.report, "write the JSON report here");
  cmd->add_option("--interlock-at", r.o.interlock_at,
                  "engage the interlock at this time [s], as the control node does when the geometry node is lost "
                  "(the report's interlock_stops say how fast the arms stopped)")
      ->check(kNonNegative);
  cmd->add_option("--interlock-for", r.o.interlock_for, "... for this long [s]")->capture_default_str()->check(kDuration);
  cmd->add_option("--stop-within", r.o.control.interlock.stop_within,
                  "keep each arm's speed to what the interlock stops within this long [s] (as ulna node control does; "
                  "0 = no limit)")
      ->check(kNonNegative);
  cmd->add_option("--stop-detection", r.o.control.interlock.stop_detection,
                  "... of which the supervisor needs this long to notice [s] (ulna node control: its --geometry-timeout)")
      ->check(kNonNegative);
  add_run_options(cmd, r);
  add_robot_options(cmd, r);
  cmd->callback([] { exit_code() = run_cli(r); });
}

}  // namespace

void register_run(CLI::App& app) {
  register_run_command(app);
  register_report_commands(app);
}

}  // namespace ulna::cli
