// `ulna run` and `ulna record`: the teleoperation loop, and session files.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <unistd.h>

#include "commands.hpp"
#include "io/session_json.hpp"
#include "teleop/teleop.hpp"
#include "ulna/sim/mujoco_model.hpp"

namespace ulna::cli {
namespace {

struct RunCli {
  teleop::RunOptions o;
  std::string gains = "scheduled";
  std::string avoidance = "on";
  std::string report;
  bool headless = false;
  bool quiet = false;
};

void add_common(CLI::App* cmd, RunCli& r) {
  cmd->add_option("--model", r.o.model, "MJCF scene (default: models/scene.xml)");
  cmd->add_option("--scenario", r.o.scenario, "scripted operator: reach, wave, cross-arms, clap, fast-reach, grasp, glitch")
      ->capture_default_str();
  cmd->add_option("--session", r.o.session_path, "a session file (JSON Lines, docs/formats.md) instead of a scenario");
  cmd->add_option("--duration", r.o.duration, "how long [s] (default: the session's)");
  cmd->add_option("--noise", r.o.scenario_options.position_noise, "scenario tracker noise, position sigma [m]");
  cmd->add_option("--rot-noise", r.o.scenario_options.rotation_noise, "scenario tracker noise, rotation sigma [rad]");
  cmd->add_option("--seed", r.o.scenario_options.seed, "noise seed")->capture_default_str();
}

void print_summary(const nlohmann::json& r) {
  auto num = [&](const nlohmann::json& j) { return j.is_number() ? j.get<double>() : std::nan(""); };
  std::fprintf(stderr,
               "ulna run: %s, %.2f s simulated (%s, gains %s, avoidance %s)\n"
               "  cycle: median %.1f us, p99 %.1f us, max %.1f us over %ld cycles\n"
               "  tracking: joint RMS %.4f rad (outside avoidance %.4f), wrist RMS %.4f m\n"
               "  self contacts: %ld steps; min distance arm_arm %.3f, arm_hand %.3f, hand_hand %.3f, body %.3f m\n"
               "  avoidance: %ld stops, %ld slowed cycles; input: %ld rejected (%ld jumps), %ld stale holds; "
               "safe stops %ld; NaN commands %ld\n",
               r["scenario"].get<std::string>().c_str(), num(r["duration_s"]), r["mode"].get<std::string>().c_str(),
               r["gains"].get<std::string>().c_str(), r["avoidance_enabled"].get<bool>() ? "on" : "off",
               num(r["cycle_us"]["median"]), num(r["cycle_us"]["p99"]), num(r["cycle_us"]["max"]),
               r["cycles"].get<long>(), num(r["tracking"]["joint_rms_rad"]), num(r["tracking"]["joint_rms_free_rad"]),
               num(r["tracking"]["wrist_pos_rms_m"]), r["self_contacts"].get<long>(), num(r["min_distance"]["arm_arm"]),
               num(r["min_distance"]["arm_hand"]), num(r["min_distance"]["hand_hand"]), num(r["min_distance"]["body"]),
               r["avoidance"]["stops"].get<long>(), r["avoidance"]["slowed_cycles"].get<long>(),
               r["input"]["rejected"].get<long>(), r["input"]["jumps"].get<long>(), r["input"]["stale_holds"].get<long>(),
               r["safe_stops"].get<long>(), r["nan_commands"].get<long>());
  if (r.contains("deadline_misses")) {
    std::fprintf(stderr, "  real time: %ld deadline misses of %ld cycles\n", r["deadline_misses"].get<long>(),
                 r["cycles"].get<long>());
  }
}

int run_cli(RunCli& r) {
  r.o.headless = r.headless;
  r.o.control.gains = r.gains == "fixed" ? control::Gains::kFixed : control::Gains::kScheduled;
  r.o.control.avoidance = r.avoidance == "on";
  r.o.progress = !r.quiet;
  if (!r.quiet) {
    std::fprintf(stderr, "ulna run: %s %s\n", r.o.session_path.empty() ? "scenario" : "session",
                 r.o.session_path.empty() ? r.o.scenario.c_str() : r.o.session_path.c_str());
  }
  const nlohmann::json report = teleop::run(r.o);
  if (!r.report.empty()) {
    std::ofstream f(r.report);
    if (!f) throw std::runtime_error("cannot write " + r.report);
    f << report.dump(2) << '\n';
  }
  if (!r.quiet) print_summary(report);
  if (r.report.empty()) std::cout << report.dump() << std::endl;
  return 0;
}

}  // namespace

void register_run(CLI::App& app) {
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
  cmd->add_flag("--headless", r.headless, "simulated time, as fast as possible (default: real time)");
  cmd->add_option("--gains", r.gains, "fixed (PD + gravity) or scheduled (inertia-scheduled computed torque)")
      ->check(CLI::IsMember({"fixed", "scheduled"}))
      ->capture_default_str();
  cmd->add_option("--avoidance", r.avoidance, "collision avoidance on or off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--report", r.report, "write the JSON report here");
  cmd->add_option("--record", r.o.record_path, "write every operator sample received to this session file");
  cmd->add_flag("--quiet", r.quiet, "no progress or summary on stderr");
  cmd->callback([] { exit_code() = run_cli(r); });

  static RunCli rec;
  static std::string out;
  auto* record = app.add_subcommand("record", "write a session file (JSON Lines) from a scenario or another session");
  record->footer(
      "Examples:\n"
      "  ulna record --scenario reach --noise 0.001 --rot-noise 0.0087 --out reach_noisy.jsonl\n"
      "  ulna record --session in.jsonl --out cleaned.jsonl");
  add_common(record, rec);
  record->add_option("--out", out, "output file (- for stdout)")->required();
  record->callback([] {
    sim::ModelPtr m = sim::load_model(rec.o.model.empty() ? sim::default_model_path() : rec.o.model);
    const std::array<ArmParams, 2> arms = {sim::arm_model(m.get(), Side::kRight).params,
                                           sim::arm_model(m.get(), Side::kLeft).params};
    Session s = teleop::load_session(rec.o, arms);
    if (rec.o.duration > 0) {
      std::erase_if(s.events, [&](const OperatorEvent& e) { return e.t > rec.o.duration; });
    }
    if (out == "-") {
      io::write_session(std::cout, s);
    } else {
      std::ofstream f(out);
      if (!f) throw std::runtime_error("cannot write " + out);
      io::write_session(f, s);
      std::fprintf(stderr, "ulna record: %zu samples, %.2f s, to %s\n", s.events.size(), s.duration, out.c_str());
    }
  });
}

}  // namespace ulna::cli
