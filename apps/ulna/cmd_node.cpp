// ulna node — processes on Fast DDS: `node keygen` (the shared command key), `node robot`
// (the simulated robot behind a command gate) and `node geometry` (the geometric simulator
// answering robot states); operator, control, recorder and viewer are in node_teleop.cpp.
// See docs/distributed.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "node_common.hpp"
#include "stop_signals.hpp"
#include "nodes/geometry_answer.hpp"
#include "nodes/robot_gate.hpp"
#include "dds/command_auth.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/robot_poses.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"
#include "teleop/loop_priority.hpp"
#include "ulna_msgsPubSubTypes.h"
#include "unitree/motion_switcher.hpp"
#include "unitree/motor_boards.hpp"
#include "unitree/onboard_controller.hpp"
#include "unitree/supervisor.hpp"
#include "unitree_goPubSubTypes.h"
#include "unitree_hgPubSubTypes.h"

namespace ulna::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;


struct RobotNodeOptions {
  std::string key;
  std::string model;
  double duration = 0.0;         // [s] simulated; 0 = until SIGINT/SIGTERM
  double stale = 0.05;           // [s] without an accepted position command -> hold
  double torque_timeout = 0.01;  // [s] without an accepted torque command -> hold
  double state_rate = 1000;      // [Hz]
  std::string start_pose = "ready";
  int domain = -1;
  std::string protocol = "ulna";  // or unitree-hg (G1), unitree-go (H1): Unitree's interface (docs/unitree.md)
  bool scene_state = false;       // also publish the whole simulator state (a recorder node's episode)
};

/// The first self-contact of a run, for the report: which geoms, when, how deep.
json first_self_contact(const sim::SimRobot& robot) {
  const mjModel* m = robot.model();
  const mjData* d = robot.data();
  for (int c = 0; c < d->ncon; ++c) {
    if (!robot.is_self_contact(c)) continue;
    const char* n1 = mj_id2name(m, mjOBJ_GEOM, d->contact[c].geom1);
    const char* n2 = mj_id2name(m, mjOBJ_GEOM, d->contact[c].geom2);
    return {{"t", robot.time()}, {"geoms", {n1 ? n1 : "?", n2 ? n2 : "?"}}, {"distance_m", d->contact[c].dist}};
  }
  return nullptr;
}

void fill_state(msg::RobotState& st, std::uint64_t seq, const sim::SimRobot& robot, std::uint64_t self_steps,
                std::uint64_t table_steps, bool scene) {
  st.seq(seq);
  st.t_s(robot.time());
  const auto q = robot.joint_positions(), qd = robot.joint_velocities(), f = robot.touch();
  st.q().assign(q.begin(), q.end());
  st.qd().assign(qd.begin(), qd.end());
  st.touch().assign(f.begin(), f.begin() + std::min<std::size_t>(f.size(), 16));
  st.self_contact_steps(self_steps);
  st.table_contact_steps(table_steps);
  const mjModel* m = robot.model();
  if (scene && m->nq <= 512 && m->nv <= 512) {  // the scene's state, for a recorder node's episode (docs/episodes.md)
    st.scene_qpos().assign(robot.data()->qpos, robot.data()->qpos + m->nq);
    st.scene_qvel().assign(robot.data()->qvel, robot.data()->qvel + m->nv);
  }
}

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

json robot_report(const sim::SimRobot& robot, const dds::CommandVerifier& verifier, const nodes::RobotGate& gate,
                  const nodes::Pacer& pacer, std::uint64_t states, std::uint64_t self_steps, const json& first_contact,
                  std::uint64_t table_steps) {
  return {{"node", "robot"},
          {"duration_s", robot.time()},
          {"commands",
           {{"accepted", verifier.accepted()},
            {"rejected_unsigned", verifier.unsigned_count()},
            {"rejected_bad_signature", verifier.bad_signature()},
            {"rejected_replayed", verifier.replayed()},
            {"rejected_malformed", gate.malformed()},
            {"late", gate.late()},
            {"last_seq", verifier.last_seq()}}},
          {"holds", gate.holds()},
          {"overruns", pacer.overruns()},
          {"torque_steps", gate.torque_steps()},
          {"state_published", states},
          {"self_contact_steps", self_steps},
          {"first_self_contact", first_contact},
          {"table_contact_steps", table_steps}};
}

// The robot node: the simulated robot behind the command gate (src/nodes/robot_gate.hpp:
// signed, newer, well-formed commands only; hold when they stop), publishing its state after
// every step, paced in real time.
int run_robot_node(const RobotNodeOptions& o) {
  dds::CommandVerifier verifier(dds::load_key(o.key));
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  sim::SimRobot robot(ro);  // the model vetted and loaded at the priority it was started with
  const teleop::LoopPriority priority;  // the robot's own loop is real time; DDS's threads inherit it
  const std::size_t n = robot.info().joints.size();
  std::vector<double> target = named_pose(robot.info(), o.start_pose);
  if (target.empty()) throw std::invalid_argument("unknown start pose " + o.start_pose);
  robot.set_joint_positions(target);
  robot.command_positions(target);
  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "robot");
  const double dt = robot.info().control_period;
  dds::Reader<msg::JointCommandPubSubType> commands(p, dds::kTopicCommand, dds::stream_reader_qos(0.1, 1.0, 16));
  dds::Writer<msg::RobotStatePubSubType> state_out(p, dds::kTopicState, dds::stream_writer_qos(2.0 / o.state_rate, 1.0));
  install_stop_handlers();
  std::fprintf(stderr, "ulna node robot: domain %d, %zu joints, key %s, state at %.0f Hz, hold after %.0f ms "
               "without a torque command (%.0f ms position)%s\n", domain, n, o.key.c_str(), o.state_rate,
               o.torque_timeout * 1e3, o.stale * 1e3, o.duration > 0 ? "" : " (Ctrl-C stops)");
  nodes::RobotGate gate({n, o.stale, o.torque_timeout});
  nodes::Pacer pacer(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt)), Clock::now());
  msg::RobotState st;
  std::uint64_t state_seq = 0, self_steps = 0, table_steps = 0;
  json first_contact = nullptr;
  const long state_every = std::max(1L, std::lround(1.0 / (o.state_rate * dt)));
  std::string alarm;  // a second controller: the arms hold here until the end, commands ignored
  for (long k = 0; !g_node_stop && (o.duration <= 0 || robot.time() < o.duration); ++k) {
    // every command that came since the last step is checked and counted, the newest valid one
    // acts (a step the host delayed must not leave a bad command unseen); a second controller's
    // first command raises the alarm before it is looked at
    commands.take_each([&](const msg::JointCommand& c) {
      if (alarm.empty() && commands.writers().conflicts() > 0) {
        alarm = dds::conflict_text(commands.writers(), dds::kTopicCommand, "controllers");
        robot.command_positions(robot.joint_positions());
        std::fprintf(stderr, "ulna node robot: t = %.3f s  ALARM: %s\n", robot.time(), alarm.c_str());
      }
      if (!alarm.empty()) return;
      const auto verdict = gate.on_command(robot.time(), c.mode(), c.q().size(), c.tau().size(), all_finite(c.q()) && all_finite(c.tau()),
                                           [&] { return dds::verify(verifier, c) == dds::Verdict::kAccepted; },
                                           c.state_seq() == state_seq);
      if (verdict == nodes::GateVerdict::kApplyTorques) robot.command_torques(c.tau());
      if (verdict == nodes::GateVerdict::kApplyPositions) robot.command_positions(c.q());
    });
    if (gate.hold_due(robot.time())) robot.command_positions(robot.joint_positions());  // commands stopped: hold here
    gate.stepped();
    robot.step();
    if (robot.self_contact_count() > 0 && self_steps++ == 0) first_contact = first_self_contact(robot);
    if (robot.table_contacts() > 0) ++table_steps;
    if (k % state_every == 0) {
      fill_state(st, ++state_seq, robot, self_steps, table_steps, o.scene_state);
      state_out.write(st);
    }
    std::this_thread::sleep_until(pacer.next(Clock::now()));
  }
  json report = robot_report(robot, verifier, gate, pacer, state_seq, self_steps, first_contact, table_steps);
  report.update({{"loop_priority", priority.got()}, {"alarm", alarm.empty() ? json(nullptr) : json(alarm)},
                 {"command_writers", commands.writers().writers_seen()}});
  mark_node_end(report, !alarm.empty(), g_node_stop != 0);
  std::cout << report.dump() << std::endl;
  std::fprintf(stderr, "ulna node robot: %.2f s; commands accepted %llu (%llu late), rejected unsigned %llu, bad "
               "signature %llu, replayed %llu, malformed %llu; holds %llu; self-contact steps %llu\n", robot.time(),
               static_cast<unsigned long long>(verifier.accepted()), static_cast<unsigned long long>(gate.late()),
               static_cast<unsigned long long>(verifier.unsigned_count()),
               static_cast<unsigned long long>(verifier.bad_signature()), static_cast<unsigned long long>(verifier.replayed()),
               static_cast<unsigned long long>(gate.malformed()), static_cast<unsigned long long>(gate.holds()),
               static_cast<unsigned long long>(self_steps));
  return alarm.empty() ? 0 : 1;
}

// The simulated robot behind Unitree's low-level interface: software written against Unitree's
// SDK drives ulna's MuJoCo G1 (unitree-hg) or H1 (unitree-go) over rt/arm_sdk (the robot's own
// controller blending it in by the weight) or rt/lowcmd (the motor boards' PD, every motor),
// CRC-checked, rt/lowstate out at 500 Hz, paced in real time (src/unitree/onboard_controller.hpp,
// docs/unitree.md).
struct UnitreeSim {
  std::unique_ptr<sim::SimRobot> robot;
  std::vector<int> map;        // robot joint per motor index (-1 none)
  std::vector<double> limits;  // [N m] per robot joint
  std::vector<double> q0;      // [rad] the start pose
  long mapped = 0;             // motors the model has
  std::string model;
};

UnitreeSim load_unitree_sim(const RobotNodeOptions& o, const unitree::Board& board, const char* bundled) {
  UnitreeSim s;
  s.model = o.model.empty() ? sim::bundled_model_path(bundled) : o.model;
  sim::SimRobotOptions ro;
  ro.model_path = s.model;
  s.robot = std::make_unique<sim::SimRobot>(ro);
  std::vector<std::string> names;
  for (const auto& j : s.robot->info().joints) {
    names.push_back(j.name);
    s.limits.push_back(j.effort_limit);
  }
  try {  // the model must be this robot: all of its arm motors, none of another Unitree robot's
    unitree::joint_motors(s.robot->info(), unitree::Channel::kLowCmd, board);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(s.model + ": " + e.what());
  }
  s.map = unitree::motor_map(board.motors, names);
  s.mapped = std::count_if(s.map.begin(), s.map.end(), [](int j) { return j >= 0; });
  s.q0 = sim::load_robot(s.model).pose(o.start_pose);
  if (s.q0.empty()) throw std::invalid_argument("unknown start pose " + o.start_pose);
  s.robot->set_joint_positions(s.q0);
  return s;
}

/// As Unitree's robots: best-effort readers keeping the newest (every command that arrives is
/// checked and counted, the newest valid one acts); a reliable volatile writer (matches
/// best-effort and reliable readers).
eprosima::fastdds::dds::DataReaderQos unitree_reader_qos() {
  auto q = eprosima::fastdds::dds::DATAREADER_QOS_DEFAULT;
  q.history().kind = eprosima::fastdds::dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 64;
  return q;
}

eprosima::fastdds::dds::DataWriterQos unitree_writer_qos() {
  auto q = eprosima::fastdds::dds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = eprosima::fastdds::dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = eprosima::fastdds::dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  return q;
}

json unitree_node_report(const RobotNodeOptions& o, const UnitreeSim& s, const unitree::SimulatedMotors& m, std::uint32_t states,
                         long overruns, const std::string& alarm, int writers) {
  const auto& c = m.boards().counts();
  const auto& a = m.onboard().counts();
  return {{"node", "robot"}, {"protocol", o.protocol}, {"duration_s", s.robot->time()}, {"motors_mapped", s.mapped},
          {"states", states},
          {"commands", {{"received", c.received}, {"crc_bad", c.crc_bad}, {"non_finite", c.non_finite}, {"applied", c.applied}}},
          {"timeouts", c.timeouts},
          {"arm_sdk", {{"received", a.received}, {"crc_bad", a.crc_bad}, {"non_finite", a.non_finite}, {"applied", a.applied},
                       {"leg_fields_ignored", a.leg_fields_ignored}, {"timeouts", a.timeouts}, {"weight_max", a.weight_max},
                       {"weight_last", a.weight_last}, {"ignored_in_low_level", m.arm_sdk_ignored()}}},
          {"low_level", m.low_level()}, {"overruns", overruns},
          {"alarm", alarm.empty() ? json(nullptr) : json(alarm)}, {"command_writers", writers}};
}

template <class CmdType, class StateType>
int serve_unitree(const RobotNodeOptions& o, const unitree::Board& board, const char* bundled) {
  UnitreeSim s = load_unitree_sim(o, board, bundled);  // vetted and loaded at the priority it was started with
  const teleop::LoopPriority priority;  // as the robot's board runs its loop: real time; DDS's threads inherit it
  sim::SimRobot& robot = *s.robot;
  unitree::SimulatedMotors motors(board, s.map, s.limits, s.q0);
  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "robot_unitree");
  dds::Reader<CmdType> lowcmd(p, "rt/lowcmd", unitree_reader_qos()), arm_sdk(p, "rt/arm_sdk", unitree_reader_qos());
  dds::Writer<StateType> state_out(p, "rt/lowstate", unitree_writer_qos());
  unitree::MotionSwitcherServer switcher(p, "");  // no locomotion controller of its own: released
  install_stop_handlers();
  std::fprintf(stderr, "ulna node robot: Unitree %s interface on DDS domain %d: rt/arm_sdk and rt/lowcmd in, rt/lowstate "
               "out at 500 Hz; %ld of %s's %zu motors in %s%s\n", o.protocol.c_str(), domain, s.mapped, board.robot,
               board.motors.size(), s.model.c_str(), o.duration > 0 ? "" : " (Ctrl-C stops)");
  const double dt = robot.info().control_period;
  nodes::Pacer pacer(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt)), Clock::now());
  const long state_every = std::max(1L, std::lround(0.002 / dt));
  typename StateType::type st;
  std::vector<double> tau(s.limits.size(), 0.0), bias(s.limits.size(), 0.0);
  std::uint32_t tick = 0;
  std::string alarm;
  for (long k = 0; !g_node_stop && (o.duration <= 0 || robot.time() < o.duration); ++k) {
    lowcmd.take_each([&](const auto& m) { motors.on_lowcmd(robot.time(), m); });
    arm_sdk.take_each([&](const auto& m) { motors.on_arm_sdk(robot.time(), m); });
    switcher.poll();
    for (const auto* r : {&lowcmd, &arm_sdk}) {
      if (!alarm.empty() || r->writers().conflicts() == 0) continue;  // a second controller: damping to the end
      alarm = dds::conflict_text(r->writers(), r == &lowcmd ? "rt/lowcmd" : "rt/arm_sdk", "controllers");
      motors.latch_damping();
      std::fprintf(stderr, "ulna node robot: t = %.3f s  ALARM: %s\n", robot.time(), alarm.c_str());
    }
    robot.bias_torques(bias);
    motors.torques(robot.time(), robot.joint_positions(), robot.joint_velocities(), bias, tau);
    robot.command_torques(tau);
    robot.step();
    if (k % state_every == 0) {
      motors.boards().state(++tick, robot.joint_positions(), robot.joint_velocities(), tau, st);
      state_out.write(st);
    }
    std::this_thread::sleep_until(pacer.next(Clock::now()));
  }
  json report = unitree_node_report(o, s, motors, tick, static_cast<long>(pacer.overruns()), alarm,
                                    std::max(lowcmd.writers().writers_seen(), arm_sdk.writers().writers_seen()));
  report["motion_switcher_requests"] = switcher.requests();
  report["loop_priority"] = priority.got();
  mark_node_end(report, !alarm.empty(), g_node_stop != 0);
  std::cout << report.dump() << std::endl;
  std::fprintf(stderr, "ulna node robot: %.2f s; %s\n", robot.time(), report["arm_sdk"].dump().c_str());
  return alarm.empty() ? 0 : 1;
}

int run_unitree_robot_node(const RobotNodeOptions& o) {
  if (o.protocol == "unitree-go") {
    return serve_unitree<unitree_go::msg::dds_::LowCmd_PubSubType, unitree_go::msg::dds_::LowState_PubSubType>(
        o, unitree::h1_board(), "unitree_h1");
  }
  return serve_unitree<unitree_hg::msg::dds_::LowCmd_PubSubType, unitree_hg::msg::dds_::LowState_PubSubType>(
      o, unitree::g1_board(), "unitree_g1");
}

struct GeometryNodeOptions {
  std::string model;
  double duration = 0.0;  // [s] wall; 0 = until SIGINT/SIGTERM
  double stop = 0.0;      // [m] interference at or below this distance: touching (avoidance keeps d_stop = 0.01 m on the command)
  int domain = -1;
};

struct GeometryNodeCounts {
  std::uint64_t answered = 0, malformed = 0, interference = 0, skipped = 0, prev_seq = 0, stalls = 0;
  double max_gap_s = 0.0, max_query_s = 0.0;
};

void fill_result(msg::GeometryResult& r, const msg::RobotState& st, const nodes::GeometryAnswer& a) {
  r.seq(st.seq());
  r.t_s(st.t_s());
  r.mass_kg(a.mass_kg);
  r.com_m({a.com_m.x(), a.com_m.y(), a.com_m.z()});
  r.arm_inertia().assign(a.arm_inertia.begin(), a.arm_inertia.end());
  r.min_distance_m(a.min_distance_m);
  r.interference(a.interference);
}

// The geometric simulator as a node: for every robot state it poses the geometric model,
// checks interference between the arms and hands and computes both arms' mass properties,
// and publishes one GeometryResult (nodes::answer_state) carrying the state's sequence number.
int run_geometry_node(const GeometryNodeOptions& o) {
  const sim::RobotContext ctx = sim::load_robot(o.model);
  geometry::GeometryData data = geometry::make_data(ctx.geometry);
  std::vector<double> config = ctx.config0;  // robot joints overwritten per state
  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "geometry");
  dds::Reader<msg::RobotStatePubSubType> states(p, dds::kTopicState, dds::stream_reader_qos(0.1, 1.0));
  dds::Writer<msg::GeometryResultPubSubType> out(p, dds::kTopicGeometry, dds::stream_writer_qos(0.1, 1.0));
  install_stop_handlers();
  std::fprintf(stderr, "ulna node geometry: domain %d, %zu geoms, %zu pairs, interference below %.3f m%s\n", domain,
               ctx.geometry.geoms.size(), ctx.geometry.pairs.size(), o.stop, o.duration > 0 ? "" : " (Ctrl-C stops)");
  msg::RobotState st;
  msg::GeometryResult r;
  GeometryNodeCounts c;
  auto t_prev_in = Clock::now();
  const auto t0 = Clock::now();
  while (!g_node_stop && (o.duration <= 0 || Clock::now() - t0 < std::chrono::duration<double>(o.duration))) {
    if (!states.wait(0.05) || !states.take_latest(st)) continue;
    const auto t_in = Clock::now();
    if (c.answered > 0) c.max_gap_s = std::max(c.max_gap_s, std::chrono::duration<double>(t_in - t_prev_in).count());
    if (c.answered > 0 && t_in - t_prev_in > std::chrono::milliseconds(10)) ++c.stalls;  // stalls: over twice the control node's 5-cycle watchdog
    if (c.answered > 0 && st.seq() > c.prev_seq + 1) c.skipped += st.seq() - c.prev_seq - 1;
    t_prev_in = t_in;
    c.prev_seq = st.seq();
    if (st.q().size() != ctx.robot_to_config.size()) {
      ++c.malformed;
      continue;
    }
    fill_result(r, st, nodes::answer_state(ctx.geometry, data, ctx.robot_to_config, config, st.q(), o.stop));
    if (r.interference()) ++c.interference;
    out.write(r);
    ++c.answered;
    c.max_query_s = std::max(c.max_query_s, std::chrono::duration<double>(Clock::now() - t_in).count());
  }
  json report{{"node", "geometry"}, {"answered", c.answered}, {"malformed", c.malformed},
              {"interference", c.interference}, {"states_skipped", c.skipped}, {"gaps_over_10ms", c.stalls},
              {"max_gap_ms", 1e3 * c.max_gap_s}, {"max_answer_us", 1e6 * c.max_query_s}};
  mark_node_end(report, false, g_node_stop != 0);
  std::cout << report.dump() << std::endl;
  std::fprintf(stderr, "ulna node geometry: answered %llu states (%llu with interference), %llu malformed\n",
               static_cast<unsigned long long>(c.answered), static_cast<unsigned long long>(c.interference),
               static_cast<unsigned long long>(c.malformed));
  return 0;
}

}  // namespace

std::atomic<int>& g_node_stop = process_stop().count;
void add_domain_option(CLI::App& cmd, int& domain) {
  cmd.add_option("--domain", domain, "DDS domain id (default $ULNA_DDS_DOMAIN or 0)")->check(CLI::Range(0, 232));
}

int node_domain(int option) { return option >= 0 ? option : dds::default_domain(); }

void install_stop_handlers() {
  static const StopSignals signals;  // for the rest of the process: a node ends when its loop sees the request
}

void mark_node_end(json& report, bool fault, bool interrupted) {
  report["ended"] = fault ? "fault" : interrupted ? "interrupted" : "input_done";
  if (!fault && interrupted) report["signal"] = signal_name(process_stop().signal.load());
}

int node_exit_code(bool fault, bool interrupted) {
  if (fault) return 1;
  return interrupted ? interrupted_exit_code(process_stop().signal.load()) : 0;
}

void register_node(CLI::App& app) {
  auto* node = app.add_subcommand("node", "run one part of ulna as a Fast DDS node (docs/distributed.md)");
  node->require_subcommand(1);

  static std::string key_out;
  auto* kg = node->add_subcommand("keygen", "write a fresh shared command key (32 random bytes, hex, mode 0600)");
  kg->add_option("file", key_out, "key file to write")->required();
  kg->callback([] {
    dds::generate_key(key_out);
    std::fprintf(stderr, "ulna node keygen: wrote %s\n", key_out.c_str());
  });

  static RobotNodeOptions ro;
  auto* r = node->add_subcommand("robot", "the simulated robot: signed commands in, robot state out");
  r->add_option("--key", ro.key, "shared command key file (ulna node keygen); required by the ulna protocol")
      ->check(CLI::ExistingFile);
  r->add_option("--protocol", ro.protocol,
                "ulna (signed torque commands, docs/distributed.md), unitree-hg (Unitree's rt/arm_sdk, rt/lowcmd and "
                "rt/lowstate, the G1 model by default) or unitree-go (the same over unitree_go, the H1 model; docs/unitree.md)")
      ->check(CLI::IsMember({"ulna", "unitree-hg", "unitree-go"}))
      ->capture_default_str();
  r->add_option("--model", ro.model, "MJCF scene (default: the bundled scene)");
  r->add_option("--duration", ro.duration, "simulated seconds, paced in real time; 0 = until Ctrl-C")
      ->check(kNonNegative);
  r->add_option("--stale", ro.stale, "hold the measured position after this long without an accepted command [s]")
      ->check(kPositive);
  r->add_option("--torque-timeout", ro.torque_timeout, "hold the measured position after this long without an accepted torque command [s]")
      ->check(kPositive);
  r->add_option("--state-rate", ro.state_rate, "robot state messages per second [Hz]")->check(CLI::Range(1.0, 1000.0));
  r->add_option("--start-pose", ro.start_pose, "named pose the robot starts in: zero or ready")->check(pose_name());
  r->add_flag("--scene-state", ro.scene_state,
              "also publish the whole simulator state in each robot state (about 1 KB more at 1 kHz), from which "
              "ulna node recorder --record-episode renders its images");
  add_domain_option(*r, ro.domain);
  r->callback([] {
    if (ro.protocol == "unitree-hg" || ro.protocol == "unitree-go") {
      exit_code() = run_unitree_robot_node(ro);
      return;
    }
    if (ro.key.empty()) throw CLI::RequiredError("--key (the ulna protocol's signed commands)");
    exit_code() = run_robot_node(ro);
  });

  static GeometryNodeOptions go;
  auto* g = node->add_subcommand("geometry", "the geometric simulator: robot states in, mass properties and interference out");
  g->add_option("--model", go.model, "MJCF scene (default: the bundled scene)");
  g->add_option("--duration", go.duration, "wall seconds; 0 = until Ctrl-C")->check(kNonNegative);
  g->add_option("--stop-distance", go.stop, "report interference at or below this distance [m] (0: touching; the controller's avoidance keeps 0.01 m on its commands)")
      ->check(kNonNegative);
  add_domain_option(*g, go.domain);
  g->callback([] { exit_code() = run_geometry_node(go); });

  register_node_teleop(*node);
}

}  // namespace ulna::cli
