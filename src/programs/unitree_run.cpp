#include "programs/unitree_run.hpp"

#include <cstdio>
#include <future>
#include <memory>
#include <stdexcept>
#include <string>

#include "programs/stop_signals.hpp"
#include "sim/robot_context.hpp"
#ifdef ULNA_HAVE_UNITREE
#include "dds/endpoint.hpp"
#include "unitree/motion_switcher.hpp"
#include "unitree/unitree_robot.hpp"
#endif

namespace ulna::programs {
namespace {

#ifdef ULNA_HAVE_UNITREE
/// The end of a run on a Unitree robot, however the run ended: the arm_sdk weight ramps out
/// (docs/unitree.md); a second stop request cuts the ramp short, said on stderr and in the
/// report's `release` ("done" or "cut short"). Then the report's `unitree`, and `ended: fault`
/// if the robot was damped.
void release_robot(unitree::UnitreeRobot& robot, teleop::RunReport& report, const RunCommand& r) {
  const StopRequest& stop = process_stop();
  if (!r.quiet) {
    std::fprintf(stderr,
                 "ulna run: releasing the arms (the arm_sdk weight ramps out over %.1f s; a second Ctrl-C cuts it "
                 "short)\n",
                 r.unitree_channel == "lowcmd" ? 0.0 : r.weight_ramp);
  }
  const bool done = robot.release([&stop] { return stop.cut_short(); });
  report.add_section("release") = done ? "done" : "cut short";
  if (!done) {
    std::fprintf(stderr,
                 "ulna run: the release was cut short by a second stop signal: the last command sent had the "
                 "arm_sdk weight %.3f, not 0\n",
                 robot.supervisor().weight(robot.time()));
  }
  nlohmann::json& u = report.add_section("unitree") = robot.report();
  if (u["fault"] != "none" && report.ended != "error") {  // damped (latched): a failed run
    teleop::write_run_end(report, teleop::RunEnd{teleop::RunEnd::kFault, {}}, r.o.stop);
  }
}

/// The motors' gains within what Unitree's own clients send (docs/unitree.md, "Gains"): the
/// supervisor's hard bounds and the scheduled law's caps alike, scaled by --gain-scale; the
/// fault bits from --motor-fault-mask.
void set_unitree_gains(RunCommand& r, unitree::SupervisorConfig& s) {
  s.kp_max *= r.gain_scale;
  s.kd_max *= r.gain_scale;
  r.o.control.torque.motor_kp_max = s.kp_max;
  r.o.control.torque.motor_kd_max = s.kd_max;
  if (r.gain_scale > 1.0) {
    std::fprintf(stderr,
                 "ulna run: WARNING: --gain-scale %g: arm gains up to kp %g N m/rad, kd %g N m s/rad, stiffer than "
                 "Unitree's own clients (kp 40-80, kd 1.5-3; docs/unitree.md, \"Gains\")\n",
                 r.gain_scale, s.kp_max, s.kd_max);
  }
  if (!r.motor_fault_mask.empty()) s.motor_fault_mask = static_cast<std::uint32_t>(std::stoul(r.motor_fault_mask, nullptr, 16));
}

/// rt/lowcmd drives every motor: only with the robot's locomotion controller released (the
/// motion switcher, docs/unitree.md); throws saying why and what to do otherwise. Returns what
/// was found and done.
std::string gate_locomotion(const RunCommand& r, int domain) {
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
std::unique_ptr<unitree::UnitreeRobot> connect_unitree(const RunCommand& r, const sim::RobotContext& ctx,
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

}  // namespace

/// `ulna run --robot unitree-hg|unitree-go`: the loop on a robot behind Unitree's interface
/// (hg: G1, go: H1), in real time at its 500 Hz; the arm_sdk weight ramped out at the end
/// (docs/unitree.md).
teleop::RunReport run_unitree(RunCommand& r) {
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
    std::fprintf(stderr, "ulna run: waiting for rt/lowstate on DDS domain %d (%s%s)\n", uo.domain,
                 unitree::topic(uo.supervisor.channel), r.dry_run ? ", dry run: nothing is published" : "");
  }
  std::string locomotion;
  const auto robot_owner = connect_unitree(r, ctx, uo, locomotion);
  unitree::UnitreeRobot& robot = *robot_owner;
  if (!r.quiet) {
    const auto rep = robot.report();
    std::fprintf(stderr,
                 "ulna run: the robot answers; %ld body and %ld hand motors of %s; engaging from the measured state "
                 "(weight ramp %.1f s), damping %g ms after a lost state\n",
                 rep["motors"]["body"].get<long>(), rep["motors"]["hand"].get<long>(), ctx.model_path.c_str(),
                 uo.supervisor.weight_ramp, r.state_timeout_ms);
  }
  teleop::RunReport report;
  try {
    report = teleop::run_on(r.o, ctx, robot);
  } catch (...) {  // the run could not be made (its report neither): the arms released all the same
    robot.release([] { return process_stop().cut_short(); });
    throw;
  }
  release_robot(robot, report, r);
  report.add_section("unitree")["locomotion"] = locomotion;
  if (!r.quiet) {
    const auto& u = report.section("unitree");
    std::fprintf(stderr,
                 "  unitree: %s, %ld commands published, %ld states (%ld bad CRC), %ld lost-state alarms, phase %s "
                 "(fault %s), longest state gap %.1f ms\n",
                 u["channel"].get<std::string>().c_str(), u["commands_published"].get<long>(), u["states"].get<long>(),
                 u["state_crc_bad"].get<long>(), u["state_lost_alarms"].get<long>(), u["phase"].get<std::string>().c_str(),
                 u["fault"].get<std::string>().c_str(), u["max_state_gap_ms"].get<double>());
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

/// --unitree-gains on the simulated robot: the law capped as set_unitree_gains caps it.
void simulate_unitree_gains(RunCommand& r) {
#ifdef ULNA_HAVE_UNITREE
  unitree::SupervisorConfig s;
  r.motor_fault_mask.clear();
  set_unitree_gains(r, s);
#else
  (void)r;
  throw std::invalid_argument("--unitree-gains: this build has no Unitree interface (docs/unitree.md)");
#endif
}

}  // namespace ulna::programs
