// `ulna run` and `ulna record`: the teleoperation loop, and session files.
#include <cstdio>
#include <thread>
#include <chrono>
#include <fstream>
#include <functional>
#include <future>
#include <iostream>
#include <map>
#include <unistd.h>

#include "cli_bench.hpp"
#include "commands.hpp"
#include "stop_signals.hpp"
#include "io/pose_json.hpp"
#include "io/session_json.hpp"
#include "teleop/report_compare.hpp"
#include "teleop/report_html.hpp"
#include "sim/robot_context.hpp"
#include "teleop/teleop.hpp"
#ifdef ULNA_HAVE_UNITREE
#include "dds/endpoint.hpp"
#include "unitree/motion_switcher.hpp"
#include "unitree/unitree_robot.hpp"
#endif
#ifdef ULNA_HAVE_VIEWER
#include "viewer/viewer_server.hpp"
#endif
#include "sim/geometry_from_mujoco.hpp"
#include "sim/mujoco_model.hpp"
#ifdef ULNA_HAVE_FCL
#include "peers/fcl_pairs.hpp"
#endif
#ifdef ULNA_HAVE_KDL
#include "peers/kdl_arm.hpp"
#endif

namespace ulna::cli {
namespace {

struct RunCli {
  teleop::RunOptions o;
  std::string gains = "scheduled";
  std::string avoidance = "on";
  std::string report;
  bool headless = false;
  bool quiet = false;
  bool exit_when_done = false;  ///< with --serve: end when the run ends instead of serving on
  std::string episode_image = "640x480";
  std::string stream_size;  ///< --stream WxH: the viewer's stereo stream, each eye
  std::string episode_images = "on";
  // --robot unitree-hg / unitree-go: a robot behind Unitree's low-level interface (docs/unitree.md)
  std::string robot = "sim";
  std::string unitree_channel = "arm_sdk";
  int domain = -1;
  bool dry_run = false;
  std::string command_log;
  double state_timeout_ms = 8.0;
  double weight_ramp = 2.0;
  double gain_scale = 1.0;               ///< the motor gain caps' scale (> 1: stiffer than Unitree's clients, warned)
  bool unitree_gains = false;            ///< the simulated robot with the law's gains capped as on Unitree's motors
  std::string motor_fault_mask;          ///< hex; empty: unitree::kMotorFaultBits
#ifdef ULNA_HAVE_UNITREE
  double dex3_pressure_scale = unitree::Dex3TouchConfig{}.pressure_scale;  ///< [N per unit of Unitree's pressure]
#else
  double dex3_pressure_scale = 0.0;
#endif
  bool release_locomotion = false;  ///< lowcmd: release the robot's locomotion controller first
  double switcher_timeout = 2.0;    ///< [s] each motion switcher request
};



/// A 32-bit mask in hex (an optional 0x), e.g. --motor-fault-mask.
CLI::Validator hex_mask() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::size_t from = s.rfind("0x", 0) == 0 || s.rfind("0X", 0) == 0 ? 2 : 0;
        const bool ok = s.size() > from && s.size() - from <= 8 &&
                        s.find_first_not_of("0123456789abcdefABCDEF", from) == std::string::npos;
        return ok ? std::string() : "not a 32-bit hex mask: " + s;
      },
      "HEX");
}

/// --serve ADDR:PORT, checked as the viewer reads it (docs/viewer.md).
CLI::Validator listen_address() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
#ifdef ULNA_HAVE_VIEWER
        try {
          viewer::parse_listen_address(s);
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
#endif
        (void)s;
        return {};
      },
      "ADDR:PORT");
}

/// With --serve, once the run is done: the page shows it finished; serve on until Ctrl-C (or
/// SIGTERM: the stop signals run_cli installed for the whole command).
void serve_until_interrupted(const std::string& url) {
  std::fprintf(stderr, "ulna run: finished; the viewer keeps serving the finished run at %s (Ctrl-C to exit; --exit to "
               "end with the run)\n", url.c_str());
  while (!process_stop().requested()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
}

#ifdef ULNA_HAVE_UNITREE
/// The end of a run on a Unitree robot, however the run ended: the arm_sdk weight ramps out
/// (docs/unitree.md); a second stop request cuts the ramp short, said on stderr and in the
/// report's `release` ("done" or "cut short"). Then the report's `unitree`, and `ended: fault`
/// if the robot was damped.
void release_robot(unitree::UnitreeRobot& robot, nlohmann::json& report, const RunCli& r) {
  const StopRequest& stop = process_stop();
  if (!r.quiet) {
    std::fprintf(stderr, "ulna run: releasing the arms (the arm_sdk weight ramps out over %.1f s; a second Ctrl-C cuts it "
                 "short)\n", r.unitree_channel == "lowcmd" ? 0.0 : r.weight_ramp);
  }
  const bool done = robot.release([&stop] { return stop.cut_short(); });
  report["release"] = done ? "done" : "cut short";
  if (!done) {
    std::fprintf(stderr, "ulna run: the release was cut short by a second stop signal: the last command sent had the "
                 "arm_sdk weight %.3f, not 0\n", robot.supervisor().weight(robot.time()));
  }
  report["unitree"] = robot.report();
  if (report["unitree"]["fault"] != "none" && report["ended"] != "error") {  // damped (latched): a failed run
    teleop::write_run_end(report, teleop::RunEnd{teleop::RunEnd::kFault, {}}, r.o.stop);
  }
}
#endif

void add_common(CLI::App* cmd, RunCli& r) {
  cmd->add_option("--model", r.o.model, "MJCF scene (default: models/scene.xml)");
  cmd->add_option("--scenario", r.o.scenario, "scripted operator: reach, wave, cross-arms, clap, fast-reach, grasp, glitch")
      ->check(scenario_name())
      ->capture_default_str();
  cmd->add_option("--session", r.o.session_path, "a session file (JSON Lines, docs/formats.md) instead of a scenario")
      ->check(CLI::ExistingFile);
  cmd->add_option("--duration", r.o.duration, "how long [s] (default: the session's; at most a day)")->check(kDuration);
  cmd->add_option("--noise", r.o.scenario_options.position_noise, "scenario tracker noise, position sigma [m]")->check(kNonNegative);
  cmd->add_option("--rot-noise", r.o.scenario_options.rotation_noise, "scenario tracker noise, rotation sigma [rad]")->check(kNonNegative);
  cmd->add_option("--seed", r.o.scenario_options.seed, "noise seed")->capture_default_str();
}

/// The summary's input lines: every kind of rejected sample, named, and the session's skipped
/// lines with the first reasons.
void print_input_summary(const nlohmann::json& r) {
  const nlohmann::json& in = r["input"];
  const auto n = [&](const nlohmann::json& j, const char* k) { return j.is_object() ? j.value(k, 0L) : 0L; };
  std::string xr;
  if (r.contains("xr") && r["xr"].is_object()) xr = ", headset frames " + std::to_string(n(r["xr"], "rejected"));
  std::fprintf(stderr, "  input: %ld rejected: trackers %ld (%ld jumps), gloves %ld, head %ld%s; %ld stale holds\n",
               n(in, "rejected_total") + (xr.empty() ? 0 : n(r["xr"], "rejected")), n(in, "rejected"), n(in, "jumps"),
               n(in, "glove_rejected"), n(in, "head_rejected"), xr.c_str(), n(in, "stale_holds"));
  if (n(in, "session_lines_skipped") == 0) return;
  std::fprintf(stderr, "  session: %ld of %ld lines skipped\n", n(in, "session_lines_skipped"), n(in, "session_lines"));
  for (const auto& why : in.value("session_skip_reasons", nlohmann::json::array())) {
    if (why.is_string()) std::fprintf(stderr, "    %s\n", why.get<std::string>().c_str());
  }
}

/// The summary's objects lifted and the neck's following, when the report has them.
void print_objects_and_neck(const nlohmann::json& r) {
  auto num = [&](const nlohmann::json& j) { return j.is_number() ? j.get<double>() : std::nan(""); };
  if (r.contains("objects") && r["objects"].is_object()) {
    std::string line;
    for (const auto& [name, o] : r["objects"].items()) {
      const double lift = num(o.value("max_lift_m", nlohmann::json())), held = num(o.value("held_s", nlohmann::json()));
      char buf[160];
      if (held > 0.0) {
        std::snprintf(buf, sizeof buf, "%s lifted %.3f m, held %.2f s", name.c_str(), lift, held);
      } else {
        std::snprintf(buf, sizeof buf, "%s not held", name.c_str());
      }
      line += (line.empty() ? "" : "; ") + std::string(buf);
    }
    if (!line.empty()) std::fprintf(stderr, "  objects: %s\n", line.c_str());
  }
  if (r.contains("neck") && r["neck"].is_object()) {
    const auto& n = r["neck"];
    std::string joints;
    for (const auto& j : n["joints"]) joints += (joints.empty() ? "" : ", ") + j.get<std::string>();
    if (n.value("head_samples", 0L) == 0) {
      std::fprintf(stderr, "  neck (%s): no head input, held at rest\n", joints.c_str());
    } else {
      std::fprintf(stderr, "  neck (%s): %ld head samples, %ld rejected, %ld dropouts; RMS %.4f rad while following\n",
                   joints.c_str(), n.value("head_samples", 0L), n.value("head_rejected", 0L), n.value("head_dropouts", 0L),
                   n["rms_rad"].is_number() ? n["rms_rad"].get<double>() : 0.0);
    }
  }
}

/// The summary's episode and, in real time, the deadlines missed.
void print_episode_and_timing(const nlohmann::json& r) {
  if (r.contains("episode") && r["episode"].is_object()) {
    const auto& e = r["episode"];
    std::fprintf(stderr, "  episode: %s, %ld steps at %g Hz (%ld dropped), %.1f MB%s\n",
                 e.value("path", std::string()).c_str(), e.value("steps", 0L), e.value("rate_hz", 0.0),
                 e.value("dropped_steps", 0L), 1e-6 * e.value("bytes", 0.0),
                 e["images"].is_array() ? ", with the stereo pair" : ", no images");
  }
  if (r.contains("deadline_misses")) {
    const long misses = r["deadline_misses"].get<long>(), cycles = r["cycles"].get<long>();
    std::fprintf(stderr, "  real time: %ld deadline misses of %ld cycles (the loop's priority: %s)\n", misses, cycles,
                 r.value("loop_priority", std::string("unknown")).c_str());
    if (cycles > 0 && 100 * misses > cycles) {  // more than 1 %
      std::fprintf(stderr,
                   "  WARNING: the 1 kHz loop missed %.1f %% of its deadlines: this machine was too busy for it (a\n"
                   "  browser rendering the stereo stream, a build, another run); the motion above is not what a\n"
                   "  robot would have done in real time. Close the viewer or run --headless (docs/viewer.md).\n",
                   100.0 * static_cast<double>(misses) / static_cast<double>(cycles));
    }
  }
}

void print_summary(const nlohmann::json& r) {
  auto num = [&](const nlohmann::json& j) { return j.is_number() ? j.get<double>() : std::nan(""); };
  std::fprintf(stderr,
               "ulna run: %s, %.2f s simulated (%s, gains %s, avoidance %s)\n"
               "  cycle: median %.1f us, p99 %.1f us, max %.1f us over %ld cycles\n"
               "  tracking: joint RMS %.4f rad (outside avoidance %.4f), wrist RMS %.4f m\n"
               "  self contacts: %s; min distance arm_arm %.3f, arm_hand %.3f, hand_hand %.3f, body %.3f m\n"
               "  avoidance: %ld stops, %ld slowed cycles; safe stops %ld; NaN commands %ld\n",
               r["scenario"].get<std::string>().c_str(), num(r["duration_s"]), r["mode"].get<std::string>().c_str(),
               r["gains"].get<std::string>().c_str(), r["avoidance_enabled"].get<bool>() ? "on" : "off",
               num(r["cycle_us"]["median"]), num(r["cycle_us"]["p99"]), num(r["cycle_us"]["max"]),
               r["cycles"].get<long>(), num(r["tracking"]["joint_rms_rad"]), num(r["tracking"]["joint_rms_free_rad"]),
               num(r["tracking"]["wrist_pos_rms_m"]),
               r["self_contacts"].is_number() ? (std::to_string(r["self_contacts"].get<long>()) + " steps").c_str()
                                              : "unknown (this robot does not measure them)",
               num(r["min_distance"]["arm_arm"]),
               num(r["min_distance"]["arm_hand"]), num(r["min_distance"]["hand_hand"]), num(r["min_distance"]["body"]),
               r["avoidance"]["stops"].get<long>(), r["avoidance"]["slowed_cycles"].get<long>(),
               r["safe_stops"].get<long>(), r["nan_commands"].get<long>());
  print_input_summary(r);
  print_objects_and_neck(r);
  print_episode_and_timing(r);
}

#ifdef ULNA_HAVE_UNITREE
/// The motors' gains within what Unitree's own clients send (docs/unitree.md, "Gains"): the
/// supervisor's hard bounds and the scheduled law's caps alike, scaled by --gain-scale; the
/// fault bits from --motor-fault-mask.
void set_unitree_gains(RunCli& r, unitree::SupervisorConfig& s) {
  s.kp_max *= r.gain_scale;
  s.kd_max *= r.gain_scale;
  r.o.control.torque.motor_kp_max = s.kp_max;
  r.o.control.torque.motor_kd_max = s.kd_max;
  if (r.gain_scale > 1.0) {
    std::fprintf(stderr, "ulna run: WARNING: --gain-scale %g: arm gains up to kp %g N m/rad, kd %g N m s/rad, stiffer than "
                 "Unitree's own clients (kp 40-80, kd 1.5-3; docs/unitree.md, \"Gains\")\n", r.gain_scale, s.kp_max, s.kd_max);
  }
  if (!r.motor_fault_mask.empty()) s.motor_fault_mask = static_cast<std::uint32_t>(std::stoul(r.motor_fault_mask, nullptr, 16));
}
#endif

/// --unitree-gains on the simulated robot: the law capped as set_unitree_gains caps it.
void simulate_unitree_gains(RunCli& r) {
#ifdef ULNA_HAVE_UNITREE
  unitree::SupervisorConfig s;
  r.motor_fault_mask.clear();
  set_unitree_gains(r, s);
#else
  (void)r;
  throw std::invalid_argument("--unitree-gains: this build has no Unitree interface (docs/unitree.md)");
#endif
}

#ifdef ULNA_HAVE_UNITREE
/// rt/lowcmd drives every motor: only with the robot's locomotion controller released (the
/// motion switcher, docs/unitree.md); throws saying why and what to do otherwise. Returns what
/// was found and done.
std::string gate_locomotion(const RunCli& r, int domain) {
  if (r.unitree_channel != "lowcmd") return "not checked (arm_sdk: the robot keeps its own controller)";
  if (!r.quiet) std::fprintf(stderr, "ulna run: rt/lowcmd: asking the robot's motion switcher on DDS domain %d\n", domain);
  dds::Participant p(domain, "unitree_motion_switcher");
  unitree::MotionSwitcherClient client(p, domain, r.switcher_timeout);
  unitree::LowCmdGate g;
  g.release = r.release_locomotion;
  g.dry_run = r.dry_run;
  return unitree::gate_lowcmd(client, g, r.quiet && !r.release_locomotion ? nullptr : stderr);
}

/// The robot (its first state waited for) and the locomotion gate's finding. The motion
/// switcher is asked beside the wait for the first state (two discoveries at once, not one
/// after the other) and has answered before this returns: the constructor sends no command.
/// (Two participants in one process meanwhile: docs/distributed.md, "Transports".)
std::unique_ptr<unitree::UnitreeRobot> connect_unitree(const RunCli& r, const sim::RobotContext& ctx,
                                                       const unitree::UnitreeRobotOptions& uo, std::string& locomotion) {
  auto gate = std::async(std::launch::async, [&r, &uo] { return gate_locomotion(r, uo.domain); });
  std::unique_ptr<unitree::UnitreeRobot> robot;
  try {
    robot = std::make_unique<unitree::UnitreeRobot>(ctx.info, uo);
  } catch (...) {
    gate.get();  // a refusal says more than a robot that did not answer
    throw;
  }
  locomotion = gate.get();
  return robot;
}
#endif

/// `ulna run --robot unitree-hg|unitree-go`: the loop on a robot behind Unitree's interface
/// (hg: G1, go: H1), in real time at its 500 Hz; the arm_sdk weight ramped out at the end
/// (docs/unitree.md).
nlohmann::json run_unitree(RunCli& r) {
#ifdef ULNA_HAVE_UNITREE
  const std::string how = "--robot " + r.robot;
  if (r.headless) throw std::invalid_argument(how + " runs in real time: drop --headless");
  if (!r.o.serve.empty() || !r.o.episode.path.empty()) {
    throw std::invalid_argument(how + ": --serve and --record-episode need the simulated robot's cameras and scene");
  }
  const bool go = r.robot == "unitree-go";
  if (r.o.model.empty()) r.o.model = sim::bundled_model_path(go ? "unitree_h1" : "unitree_g1");
  const sim::RobotContext ctx = sim::load_robot(r.o.model);
  unitree::UnitreeRobotOptions uo;
  uo.family = go ? unitree::Family::kGo : unitree::Family::kHg;
  uo.supervisor.channel = r.unitree_channel == "lowcmd" ? unitree::Channel::kLowCmd : unitree::Channel::kArmSdk;
  uo.supervisor.state_timeout = 1e-3 * r.state_timeout_ms;
  uo.supervisor.weight_ramp = r.weight_ramp;
  set_unitree_gains(r, uo.supervisor);
  uo.dex3.pressure_scale = r.dex3_pressure_scale;
  uo.domain = r.domain >= 0 ? r.domain : dds::default_domain();
  uo.dry_run = r.dry_run;
  uo.command_log = r.command_log;
  uo.period = 0.002;
  r.o.control.period = uo.period;
  if (!r.quiet) {
    std::fprintf(stderr, "ulna run: waiting for rt/lowstate on DDS domain %d (%s%s)\n", uo.domain, unitree::topic(uo.supervisor.channel),
                 r.dry_run ? ", dry run: nothing is published" : "");
  }
  std::string locomotion;
  const auto robot_owner = connect_unitree(r, ctx, uo, locomotion);
  unitree::UnitreeRobot& robot = *robot_owner;
  if (!r.quiet) {
    const auto rep = robot.report();
    std::fprintf(stderr, "ulna run: the robot answers; %ld body and %ld hand motors of %s; engaging from the measured state "
                 "(weight ramp %.1f s), damping %g ms after a lost state\n", rep["motors"]["body"].get<long>(),
                 rep["motors"]["hand"].get<long>(), ctx.model_path.c_str(), uo.supervisor.weight_ramp, r.state_timeout_ms);
  }
  nlohmann::json report;
  try {
    report = teleop::run_on(r.o, ctx, robot);
  } catch (...) {  // the run could not be made (its report neither): the arms released all the same
    robot.release([] { return process_stop().cut_short(); });
    throw;
  }
  release_robot(robot, report, r);
  report["unitree"]["locomotion"] = locomotion;
  if (!r.quiet) {
    const auto& u = report["unitree"];
    std::fprintf(stderr, "  unitree: %s, %ld commands published, %ld states (%ld bad CRC), %ld lost-state alarms, phase %s "
                 "(fault %s), longest state gap %.1f ms\n", u["channel"].get<std::string>().c_str(),
                 u["commands_published"].get<long>(), u["states"].get<long>(), u["state_crc_bad"].get<long>(),
                 u["state_lost_alarms"].get<long>(), u["phase"].get<std::string>().c_str(), u["fault"].get<std::string>().c_str(),
                 u["max_state_gap_ms"].get<double>());
    if (!u["first_motor_fault"].is_null()) {
      const auto& f = u["first_motor_fault"];
      std::fprintf(stderr, "  unitree: motor fault: %s (motor %d, %s) reported %s; %ld faulted states\n",
                   f["joint"].get<std::string>().c_str(), f["motor"].get<int>(), f["where"].get<std::string>().c_str(),
                   f["code"].get<std::string>().c_str(), u["motor_faults"].get<long>());
    }
  }
  return report;
#else
  (void)r;
  throw std::invalid_argument("--robot " + r.robot + ": this build has no Fast DDS (docs/unitree.md)");
#endif
}

/// The checks of option values that depend on other options, before any work: a usage error
/// (exit 2) naming the option.
void check_run_options(const RunCli& r) {
  check_episode_rate(r.o.episode.rate, r.robot == "sim" ? r.o.control.period : 0.002);
  const bool duration = r.o.duration > 0;
  if (r.o.loop && !duration) throw CLI::ValidationError("--loop", "needs --duration (how long to repeat the session)");
  if (r.o.xr && (r.o.serve.empty() || !r.o.allow_control)) {
    throw CLI::ValidationError("--xr", "the headset as the operator needs --serve and --allow-control (its page sends on a "
                               "control session, with the token)");
  }
  if (!r.o.xr_record_hands.empty() && !r.o.xr) throw CLI::ValidationError("--record-hands", "records a headset's tracked hands: it needs --xr");
  if (r.release_locomotion && (r.robot == "sim" || r.unitree_channel != "lowcmd")) {
    throw CLI::ValidationError("--release-locomotion", "releases a Unitree robot's locomotion controller for --unitree-channel "
                               "lowcmd only (arm_sdk leaves the robot its own controller)");
  }
  if (r.robot != "sim" && r.headless) throw CLI::ValidationError("--robot", r.robot + " runs in real time: drop --headless");
  if (r.robot != "sim" && (!r.o.serve.empty() || !r.o.episode.path.empty())) {
    throw CLI::ValidationError("--robot", r.robot + ": --serve and --record-episode need the simulated robot's cameras and scene");
  }
}

/// The exit code of a run by how it ended (docs/teleoperation.md, "How a run ends"): 0 its input
/// done, 1 a fault or an error, 128 + the signal when a stop signal ended it or cut its release
/// short (130 SIGINT, 143 SIGTERM).
int run_exit_code(const nlohmann::json& report) {
  const std::string ended = report.value("ended", std::string());
  if (ended == "error") {
    std::fprintf(stderr, "ulna run: error: %s (the arms held; the report written)\n", report.value("error", std::string()).c_str());
  }
  const auto u = report.find("unitree");  // another robot or controller on the robot's topics: a failed run
  if (u != report.end() && !(*u)["second_writer"].is_null()) {
    std::fprintf(stderr, "ulna run: ALARM: two writers at once on %s (another robot or controller on DDS domain %d): the arms "
                 "were damped\n", (*u)["second_writer"].get<std::string>().c_str(), (*u)["domain"].get<int>());
  }
  if (ended == "fault" || ended == "error") return 1;
  const int signal = process_stop().signal.load();
  if (ended == "interrupted" || report.value("release", std::string()) == "cut short") {
    return interrupted_exit_code(signal > 0 ? signal : SIGINT);
  }
  return 0;
}

/// With --serve: the viewer's URL kept in `url`; unless --exit, the report delivered once the
/// run is done and the finished run served until Ctrl-C (not after a stop).
void wire_serve(RunCli& r, std::string& url, std::function<void(const nlohmann::json&)> deliver) {
  if (r.o.serve.empty()) return;
  if (r.headless && !r.quiet) {
    std::fprintf(stderr, "ulna run: --headless with --serve: the run goes as fast as it can (the page will mostly show it "
                 "finished); without --headless it runs in real time\n");
  }
  auto previous = r.o.on_serving;
  r.o.on_serving = [&url, previous](const std::string& u) {
    url = u;
    if (previous) previous(u);
  };
  if (!r.exit_when_done) {
    r.o.on_finished = [&url, deliver](const nlohmann::json& report) {
      deliver(report);
      if (report.value("ended", std::string()) == "input_done") serve_until_interrupted(url);  // not after a stop
    };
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
  const StopSignals signals;  // from here Ctrl-C (SIGINT, SIGTERM, ...) ends the run as its end does
  process_stop().reset();
  r.o.stop = &process_stop();
  apply_run_options(r);
  if (!r.quiet) {
    std::fprintf(stderr, "ulna run: %s %s\n", r.o.xr ? "operator" : r.o.session_path.empty() ? "scenario" : "session",
                 r.o.xr ? "the headset (/xr)" : r.o.session_path.empty() ? r.o.scenario.c_str() : r.o.session_path.c_str());
  }
  // the report goes to FILE.partial, opened before the run (a report that cannot be written
  // fails now, not after it) and renamed when it is complete (a failed run leaves an earlier
  // report as it was)
  const std::string partial = r.report + ".partial";
  std::ofstream report_file;
  if (!r.report.empty()) {
    report_file.open(partial);
    if (!report_file) throw std::runtime_error("cannot write the report " + r.report);
  }
  // the report written and summarised as soon as the run is done (with --serve, before the
  // viewer serves on)
  bool delivered = false;
  auto deliver = [&](const nlohmann::json& report) {
    if (delivered) return;
    delivered = true;
    if (report_file.is_open()) {
      report_file << report.dump(2) << '\n';
      report_file.close();
      if (!report_file || std::rename(partial.c_str(), r.report.c_str()) != 0) {
        throw std::runtime_error("could not write the report " + r.report);
      }
    }
    if (!r.quiet) print_summary(report);
    if (r.report.empty()) {
      if (::isatty(STDOUT_FILENO) && !r.quiet) {  // a person at a terminal: not 100 KB of JSON
        std::fprintf(stderr, "  (the full report: --report FILE, or pipe the output: ulna run ... > report.json)\n");
      } else {
        std::cout << report.dump() << std::endl;
      }
    }
  };
  std::string url;
  wire_serve(r, url, deliver);
  nlohmann::json report;
  try {
    if (r.robot == "sim" && r.unitree_gains) simulate_unitree_gains(r);
    report = r.robot == "sim" ? teleop::run(r.o) : run_unitree(r);
  } catch (...) {
    if (report_file.is_open()) std::remove(partial.c_str());
    throw;
  }
  deliver(report);
  return run_exit_code(report);
}

/// `ulna report --latency-row NAME`: one table row of a node report's latencies.
void print_latency_row(const nlohmann::json& r, const std::string& path, const std::string& name) {
  double v[4];
  const char* keys[4][2] = {{"latency_us", "median"}, {"latency_us", "p99"}, {"transport_latency_us", "median"},
                            {"transport_latency_us", "p99"}};
  for (int i = 0; i < 4; ++i) {
    const auto a = r.find(keys[i][0]);
    const std::string why = a == r.end() ? "missing" : io::get_finite(*a, keys[i][1], v[i]);
    if (!why.empty()) {
      throw std::runtime_error(path + ": " + keys[i][0] + "." + keys[i][1] + ": " + why +
                               " (not a report of ulna node control with samples)");
    }
  }
  std::printf("%-34s %14.0f %14.0f %14.0f %14.0f\n", name.c_str(), v[0], v[1], v[2], v[3]);
}

/// `ulna report A --compare B`: the table of checks; exit code 1 when one is outside.
int print_comparison(const nlohmann::json& reference, const nlohmann::json& run) {
  const auto checks = teleop::compare_reports(reference, run);
  int failed = 0;
  std::printf("%-36s %14s %14s %12s\n", "key", "reference", "run", "tolerance");
  for (const auto& c : checks) {
    std::printf("%-36s %14.6g %14.6g %12.3g  %s\n", c.key.c_str(), c.reference, c.value, c.tolerance,
                c.ok ? "ok" : c.note.empty() ? "OUTSIDE" : c.note.c_str());
    failed += c.ok ? 0 : 1;
  }
  std::printf("%zu checks, %d outside the tolerances\n", checks.size(), failed);
  return failed ? 1 : 0;
}

void write_session_file(const RunCli& rec, const std::string& out) {
  Session s = teleop::load_session(rec.o, sim::load_robot(rec.o.model).arms);
  if (rec.o.duration > 0) {
    std::erase_if(s.events, [&](const OperatorEvent& e) { return e.t > rec.o.duration; });
  }
  if (out == "-") {
    io::write_session(std::cout, s);
    return;
  }
  std::ofstream f(out);
  if (!f) throw std::runtime_error("cannot write " + out);
  io::write_session(f, s);
  std::fprintf(stderr, "ulna record: %zu samples, %.2f s, to %s\n", s.events.size(), s.duration, out.c_str());
}

/// The run's options beyond the operator source: what it records, serves, simulates.
/// --unitree-channel lowcmd's: the robot's motion switcher (docs/unitree.md, "The motion switcher").
void add_locomotion_options(CLI::App* cmd, RunCli& r) {
  cmd->add_flag("--release-locomotion", r.release_locomotion,
                "--unitree-channel lowcmd (refused while the robot's motion switcher reports a locomotion mode active): "
                "release the robot's locomotion controller first (ReleaseMode; its legs go limp: the robot must be hung), "
                "check again, then drive every motor");
  cmd->add_option("--switcher-timeout", r.switcher_timeout, "--unitree-channel lowcmd: each motion switcher request's timeout [s]")
      ->capture_default_str()
      ->check(finite_number(0.0, true, 60.0));
}

void add_run_options(CLI::App* cmd, RunCli& r) {
  cmd->add_option("--serve", r.o.serve, "serve the live viewer at ADDR:PORT (e.g. 127.0.0.1:8080)")
      ->expected(0, 1)
      ->default_str("127.0.0.1:8080")
      ->check(listen_address());
  cmd->add_flag("--allow-control", r.o.allow_control, "let the viewer pause and e-stop (needs the token printed at start-up)");
  cmd->add_flag("--tls", r.o.tls, "with --serve: HTTPS and WSS (needed to serve off this machine, and for a headset's WebXR); "
                "a self-signed certificate is made on first use unless --tls-cert and --tls-key are given");
  cmd->add_option("--tls-cert", r.o.tls_cert, "--tls: the certificate (chain), PEM")->check(CLI::ExistingFile);
  cmd->add_option("--tls-key", r.o.tls_key, "--tls: its private key, PEM")->check(CLI::ExistingFile);
  cmd->add_flag("--xr", r.o.xr, "the operator is a headset (docs/xr.md): its /xr page sends the controllers on the forearms "
                "as the trackers and the tracked hands as gloves (--glove: a webxr-hand calibration); needs --serve, "
                "--allow-control; without --duration it runs until the operator ends it (the stop held, the page's end session, "
                "or SIGINT; at most a day)");
  cmd->add_option("--stream", r.stream_size, "with --serve: the stereo stream's size, each eye, WxH (default 640x480; "
                  "480x360 with --xr)");
  cmd->add_option("--xr-upper-arm", r.o.xr_operator.upper_arm, "--xr: the operator's shoulder to elbow [m]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 0.6));
  cmd->add_option("--xr-forearm", r.o.xr_operator.forearm, "--xr: the controller's grip to the elbow [m]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 0.5));
  cmd->add_option("--xr-hand-forearm", r.o.xr_operator.hand_forearm, "--xr: a tracked hand's wrist to the elbow [m]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 0.5));
  cmd->add_option("--xr-hand-estimate", r.o.xr_operator.hand_estimate,
                  "--xr, a forearm without a controller: shoulder (the elbow the arm's lengths allow nearest the "
                  "straight wrist's) or straight (the forearm in line with the hand)")
      ->transform(CLI::CheckedTransformer(std::map<std::string, io::HandForearm>{
          {"shoulder", io::HandForearm::kShoulderConstrained}, {"straight", io::HandForearm::kStraightWrist}}))
      ->default_str("shoulder");
  cmd->add_option("--record-hands", r.o.xr_record_hands,
                  "--xr: the page prompts the glove calibration's poses (flat, fist, ...) and writes the tracked hands "
                  "held in each to this file, for ulna glove calibrate --layout webxr-hand --session FILE");
  cmd->add_flag("--exit", r.exit_when_done, "with --serve: end when the run ends (default: the viewer serves the finished run until Ctrl-C)");
  cmd->add_option("--record", r.o.record_path, "write every operator sample received (and the force feedback sent) to this file");
  cmd->add_option("--glove", r.o.glove_config, "glove configuration for raw glove values in the session (ulna glove calibrate)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--operator", r.o.operator_path, "operator calibration for world-frame tracker samples (ulna calibrate)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--retarget", r.o.retarget, "posture (the robot takes the operator's arm posture) or position (the wrist goes to the scaled wrist)")
      ->check(CLI::IsMember({"posture", "position"}))
      ->capture_default_str();
  cmd->add_option("--scale", r.o.retarget_scale, "position retargeting: operator-to-robot scale (default: the arm-length ratio)")
      ->check(kNonNegative);
  cmd->add_option("--record-episode", r.o.episode.path,
                  "record the run as a demonstration episode: HDF5 in the ALOHA/ACT layout with the stereo images "
                  "(docs/episodes.md)");
  cmd->add_option("--episode-rate", r.o.episode.rate, "the episode's steps per second [Hz] (the control rate divided by a whole number)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e6));
  cmd->add_option("--episode-image", r.episode_image, "each camera's image in the episode, WIDTHxHEIGHT [px]")->capture_default_str();
  cmd->add_option("--episode-images", r.episode_images, "on: the stereo pair in the episode; off: none")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_flag("--quiet", r.quiet, "no progress or summary on stderr");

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
  add_common(cmd, r);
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
  cmd->add_option("--robot", r.robot,
                  "sim (ulna's MuJoCo simulation), unitree-hg (a G1 behind Unitree's low-level DDS interface, or a "
                  "simulator serving it; the G1 model by default) or unitree-go (an H1 behind it, over the unitree_go "
                  "messages; the H1 model by default); docs/unitree.md")
      ->check(CLI::IsMember({"sim", "unitree-hg", "unitree-go"}))
      ->capture_default_str();
  cmd->add_option("--unitree-channel", r.unitree_channel,
                  "arm_sdk (the arms only, blended with the robot's own balance controller by a ramped weight) or "
                  "lowcmd (every motor: only for a hanging robot or a simulator)")
      ->check(CLI::IsMember({"arm_sdk", "lowcmd"}))
      ->capture_default_str();
  cmd->add_option("--domain", r.domain, "the robot's DDS domain (default: $ULNA_DDS_DOMAIN or 0)")->check(CLI::Range(0, 232));
  cmd->add_flag("--dry-run", r.dry_run, "--robot unitree-*: read the robot's state, compute every command, publish none "
                "(with --command-log: see what would have been sent)");
  add_locomotion_options(cmd, r);
  cmd->add_option("--command-log", r.command_log, "--robot unitree-*: every 10th command (50 Hz) as JSON Lines");
  cmd->add_option("--state-timeout", r.state_timeout_ms, "--robot unitree-*: damping after this long without a valid rt/lowstate [ms]")
      ->capture_default_str()
      ->check(CLI::Range(2.0, 1000.0));
  cmd->add_option("--weight-ramp", r.weight_ramp, "--robot unitree-*, arm_sdk: the weight's ramp in and out [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 30.0));
  cmd->add_option("--gain-scale", r.gain_scale,
                  "--robot unitree-*: scales the arm motors' gain caps (kp 100 N m/rad, kd 5 N m s/rad, within Unitree's "
                  "own clients'); above 1 only with a warning")
      ->capture_default_str()
      ->check(CLI::Range(0.05, 4.0));
  cmd->add_flag("--unitree-gains", r.unitree_gains,
                "the simulated robot: the scheduled law with the gain caps --robot unitree-* uses (the same run a real "
                "robot would get, to compare with one)");
  cmd->add_option("--motor-fault-mask", r.motor_fault_mask,
                  "--robot unitree-*: the motor state bits that damp the arms, hex (default c00dffff: Unitree's documented "
                  "faults; docs/unitree.md, \"Motor state bits\")")
      ->check(hex_mask());
  cmd->add_option("--dex3-pressure-scale", r.dex3_pressure_scale,
                  "--robot unitree-hg: a Dex3 taxel's force per unit of its pressure reading [N] (Unitree publishes no unit: "
                  "calibrate it; docs/unitree.md)")
      ->capture_default_str()
      ->check(finite_number(0.0, false, 1.0));
  cmd->callback([] { exit_code() = run_cli(r); });
}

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
      "  ulna report r.json --compare four.json   # four.json: scripts/netns-run.sh --local --scenario cross-arms --report four.json");
  rep->add_option("report", rep_in, "a report from ulna run --report (or ulna node control --report)")->required()->check(CLI::ExistingFile);
  rep->add_option("--html", rep_html, "the page to write");
  rep->add_option("--compare", rep_cmp, "another report to check against this one")->check(CLI::ExistingFile);
  rep->add_option("--latency-row", rep_row, "print one table row NAME: a node report's latency (scripts/bench-nodes.sh)");
  rep->callback([] {
    const nlohmann::json r = io::read_json_file(rep_in, "report");
    if (rep_html.empty() && rep_cmp.empty() && rep_row.empty()) throw CLI::RequiredError("--html, --compare or --latency-row");
    if (!rep_row.empty()) print_latency_row(r, rep_in, rep_row);
    if (!rep_html.empty()) {  // the page made before the file is opened: a refused report leaves no empty page
      if (const auto why = teleop::run_report_problem(r); !why.empty()) throw std::runtime_error(rep_in + ": not a run report: " + why);
      const std::string page = teleop::report_html(r);
      std::ofstream o(rep_html);
      if (!o) throw std::runtime_error("cannot write " + rep_html);
      o << page;
      std::fprintf(stderr, "ulna report: %zu avoidance episodes; wrote %s\n", teleop::avoidance_episodes(r).size(),
                   rep_html.c_str());
    }
    if (!rep_cmp.empty() && print_comparison(r, io::read_json_file(rep_cmp, "report")) != 0) exit_code() = 1;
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
  add_common(record, rec);
  record->add_option("--out", out, "output file (- for stdout)")->required();
  record->callback([] { write_session_file(rec, out); });
}

}  // namespace

void register_run(CLI::App& app) {
  register_run_command(app);
  register_report(app);
  register_record(app);
  static bench::CycleBenchOptions cb;
  auto* bc = app.get_subcommand("bench")->add_subcommand("cycle", "the full control cycle vs the same cycle built from peers");
  bc->footer("Examples:\n  ulna bench cycle --json\n  ulna bench cycle --record-episode /tmp/bench.hdf5");
  bc->add_option("--model", cb.model, "MJCF scene (default: models/scene.xml)");
  bc->add_option("--scenario", cb.scenario, "scenario to run")->check(scenario_name())->capture_default_str();
  bc->add_flag("--json", cb.json, "print one JSON object");
  bc->add_option("--record-episode", cb.episode, "also time the cycle recording an episode to this file (docs/episodes.md)");
  bc->callback([] { exit_code() = bench::run_bench_cycle(cb); });

}

}  // namespace ulna::cli
