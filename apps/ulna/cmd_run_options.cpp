// `ulna run`'s option groups (docs/teleoperation.md): its source, what it serves and records,
// the robot it drives.
#include <map>
#include <string>

#include "commands.hpp"
#include "io/pose_json.hpp"
#include "run_cli.hpp"
#ifdef ULNA_HAVE_VIEWER
#include "viewer/viewer_server.hpp"
#endif

namespace ulna::cli {
namespace {

/// A 32-bit mask in hex (an optional 0x), e.g. --motor-fault-mask.
CLI::Validator hex_mask() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const std::size_t from = s.rfind("0x", 0) == 0 || s.rfind("0X", 0) == 0 ? 2 : 0;
        const bool ok =
            s.size() > from && s.size() - from <= 8 && s.find_first_not_of("0123456789abcdefABCDEF", from) == std::string::npos;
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

/// --unitree-channel lowcmd's: the robot's motion switcher (docs/unitree.md, "The motion switcher").
void add_locomotion_options(CLI::App* cmd, RunCli& r) {
  cmd->add_flag("--release-locomotion", r.release_locomotion,
                "--unitree-channel lowcmd (refused while the robot's motion switcher reports a locomotion mode active): "
                "release the robot's locomotion controller first (ReleaseMode; its legs go limp: the robot must be hung), "
                "check again, then drive every motor");
  cmd->add_option("--switcher-timeout", r.switcher_timeout,
                  "--unitree-channel lowcmd: each motion switcher request's timeout [s]")
      ->capture_default_str()
      ->check(finite_number(0.0, true, 60.0));
}

/// --xr and its operator's measures, --stream (its size differs with --xr), --record-hands.
void add_xr_options(CLI::App* cmd, RunCli& r) {
  cmd->add_flag("--xr", r.o.xr,
                "the operator is a headset (docs/xr.md): its /xr page sends the controllers on the forearms "
                "as the trackers and the tracked hands as gloves (--glove: a webxr-hand calibration); needs --serve, "
                "--allow-control; without --duration it runs until the operator ends it (the stop held, the page's end session, "
                "or SIGINT; at most a day)");
  cmd->add_option("--stream", r.stream_size,
                  "with --serve: the stereo stream's size, each eye, WxH (default 640x480; "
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
}

}  // namespace

void add_source_options(CLI::App* cmd, teleop::RunOptions& o) {
  cmd->add_option("--model", o.model, "MJCF scene (default: models/scene.xml)");
  cmd->add_option("--scenario", o.scenario, "scripted operator: reach, wave, cross-arms, clap, fast-reach, grasp, glitch")
      ->check(scenario_name())
      ->capture_default_str();
  cmd->add_option("--session", o.session_path, "a session file (JSON Lines, docs/formats.md) instead of a scenario")
      ->check(CLI::ExistingFile);
  cmd->add_option("--duration", o.duration, "how long [s] (default: the session's; at most a day)")->check(kDuration);
  cmd->add_option("--noise", o.scenario_options.position_noise, "scenario tracker noise, position sigma [m]")
      ->check(kNonNegative);
  cmd->add_option("--rot-noise", o.scenario_options.rotation_noise, "scenario tracker noise, rotation sigma [rad]")
      ->check(kNonNegative);
  cmd->add_option("--seed", o.scenario_options.seed, "noise seed")->capture_default_str();
}

void add_run_options(CLI::App* cmd, RunCli& r) {
  cmd->add_option("--serve", r.o.serve, "serve the live viewer at ADDR:PORT (e.g. 127.0.0.1:8080)")
      ->expected(0, 1)
      ->default_str("127.0.0.1:8080")
      ->check(listen_address());
  cmd->add_flag("--allow-control", r.o.allow_control, "let the viewer pause and e-stop (needs the token printed at start-up)");
  cmd->add_flag("--tls", r.o.tls,
                "with --serve: HTTPS and WSS (needed to serve off this machine, and for a headset's WebXR); "
                "a self-signed certificate is made on first use unless --tls-cert and --tls-key are given");
  cmd->add_option("--tls-cert", r.o.tls_cert, "--tls: the certificate (chain), PEM")->check(CLI::ExistingFile);
  cmd->add_option("--tls-key", r.o.tls_key, "--tls: its private key, PEM")->check(CLI::ExistingFile);
  add_xr_options(cmd, r);
  cmd->add_flag("--exit", r.exit_when_done,
                "with --serve: end when the run ends (default: the viewer serves the finished run until Ctrl-C)");
  cmd->add_option("--record", r.o.record_path, "write every operator sample received (and the force feedback sent) to this file");
  cmd->add_option("--glove", r.o.glove_config, "glove configuration for raw glove values in the session (ulna glove calibrate)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--operator", r.o.operator_path, "operator calibration for world-frame tracker samples (ulna calibrate)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--retarget", r.o.retarget,
                  "posture (the robot takes the operator's arm posture) or position (the wrist goes to the scaled wrist)")
      ->check(CLI::IsMember({"posture", "position"}))
      ->capture_default_str();
  cmd->add_option("--scale", r.o.retarget_scale, "position retargeting: operator-to-robot scale (default: the arm-length ratio)")
      ->check(kNonNegative);
  cmd->add_option("--record-episode", r.o.episode.path,
                  "record the run as a demonstration episode: HDF5 in the ALOHA/ACT layout with the stereo images "
                  "(docs/episodes.md)");
  cmd->add_option("--episode-rate", r.o.episode.rate,
                  "the episode's steps per second [Hz] (the control rate divided by a whole number)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e6));
  cmd->add_option("--episode-image", r.episode_image, "each camera's image in the episode, WIDTHxHEIGHT [px]")
      ->capture_default_str();
  cmd->add_option("--episode-images", r.episode_images, "on: the stereo pair in the episode; off: none")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_flag("--quiet", r.quiet, "no progress or summary on stderr");
}

void add_robot_options(CLI::App* cmd, RunCli& r) {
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
  cmd->add_flag("--dry-run", r.dry_run,
                "--robot unitree-*: read the robot's state, compute every command, publish none "
                "(with --command-log: see what would have been sent)");
  add_locomotion_options(cmd, r);
  cmd->add_option("--command-log", r.command_log, "--robot unitree-*: every 10th command (50 Hz) as JSON Lines");
  cmd->add_option("--state-timeout", r.state_timeout_ms,
                  "--robot unitree-*: damping after this long without a valid rt/lowstate [ms]")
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
}

}  // namespace ulna::cli
