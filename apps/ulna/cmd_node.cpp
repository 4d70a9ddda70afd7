// ulna node — processes on Fast DDS: `node keygen` (the shared command key), `node robot`
// (the simulated robot behind a command gate) and `node geometry` (the geometric simulator
// answering robot states); operator, control, recorder and viewer are in node_teleop.cpp.
// See docs/distributed.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <limits>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "node_common.hpp"
#include "dds/command_auth.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/robot_poses.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/sim_robot.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ulna::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

void on_signal(int) { g_node_stop = 1; }

struct RobotNodeOptions {
  std::string key;
  std::string model;
  double duration = 0.0;         // [s] simulated; 0 = until SIGINT/SIGTERM
  double stale = 0.05;           // [s] without an accepted position command -> hold
  double torque_timeout = 0.01;  // [s] without an accepted torque command -> hold
  double state_rate = 1000;      // [Hz]
  std::string start_pose = "ready";
  int domain = -1;
};

// The robot node: accepts joint commands only when signed with the shared key and newer
// than the last accepted one; applies torque commands (mode 1) or position targets for its
// own servo (mode 0); holds the measured position when commands stop (a torque computed
// from an old state must not act for long: 10 ms by default); publishes the robot state
// after every step. The simulated robot is paced in real time.
int run_robot_node(const RobotNodeOptions& o) {
  dds::CommandVerifier gate(dds::load_key(o.key));
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  sim::SimRobot robot(ro);
  const mjModel* m = robot.model();
  const std::size_t n = robot.info().joints.size();
  std::vector<double> target = named_pose(robot.info(), o.start_pose);
  if (target.empty()) throw std::invalid_argument("unknown start pose " + o.start_pose);
  robot.set_joint_positions(target);
  robot.command_positions(target);
  const int table_body = mj_name2id(m, mjOBJ_BODY, "table");

  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "robot");
  const double dt = robot.info().control_period;
  dds::Reader<msg::JointCommandPubSubType> commands(p, dds::kTopicCommand, dds::stream_reader_qos(0.1, 1.0));
  dds::Writer<msg::RobotStatePubSubType> state_out(p, dds::kTopicState,
                                                   dds::stream_writer_qos(2.0 / o.state_rate, 1.0));
  install_stop_handlers();
  std::fprintf(stderr, "ulna node robot: domain %d, %zu joints, key %s, state at %.0f Hz, hold after %.0f ms "
               "without a torque command (%.0f ms position)%s\n",
               domain, n, o.key.c_str(), o.state_rate, o.torque_timeout * 1e3, o.stale * 1e3,
               o.duration > 0 ? "" : " (Ctrl-C stops)");

  msg::JointCommand cmd;
  msg::RobotState st;
  std::uint64_t malformed = 0, holds = 0, state_seq = 0, torque_steps = 0, late = 0;
  std::uint64_t self_steps = 0, table_steps = 0;
  json first_contact = nullptr;
  bool holding = true, torque_mode = false;  // until the first accepted command: hold the start pose
  double last_accept_t = -1e9;
  const long state_every = std::max(1L, std::lround(1.0 / (o.state_rate * dt)));
  const auto step_period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt));
  std::uint64_t overruns = 0;
  auto finite = [](const auto& v) { return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }); };
  auto next_step = Clock::now();
  for (long k = 0; !g_node_stop && (o.duration <= 0 || robot.time() < o.duration); ++k) {
    if (commands.take_latest(cmd)) {  // keep-last-1: the newest command, if one came
      const bool torque = cmd.mode() == 1;
      const bool sized = cmd.mode() <= 1 && cmd.q().size() == n && cmd.tau().size() == (torque ? n : 0);
      if (!sized) {
        ++malformed;
      } else if (dds::verify(gate, cmd) == dds::Verdict::kAccepted) {
        if (!finite(cmd.q()) || !finite(cmd.tau())) {
          ++malformed;
        } else {
          if (torque) {
            robot.command_torques(cmd.tau());
            if (cmd.state_seq() != state_seq) ++late;  // computed from an older state than the newest
          } else {
            target.assign(cmd.q().begin(), cmd.q().end());
            robot.command_positions(target);
          }
          torque_mode = torque;
          last_accept_t = robot.time();
          holding = false;
        }
      }
    }
    if (!holding && robot.time() - last_accept_t > (torque_mode ? o.torque_timeout : o.stale)) {
      const auto q = robot.joint_positions();  // commands stopped: hold here
      target.assign(q.begin(), q.end());
      robot.command_positions(target);
      holding = true;
      ++holds;
    }
    if (!holding && torque_mode) ++torque_steps;
    robot.step();
    if (robot.self_contact_count() > 0) {
      if (self_steps++ == 0) {  // the first one: which geoms, when, how deep (for the report)
        const mjData* d = robot.data();
        for (int c = 0; c < d->ncon; ++c) {
          if (!robot.is_self_contact(c)) continue;
          const char* n1 = mj_id2name(m, mjOBJ_GEOM, d->contact[c].geom1);
          const char* n2 = mj_id2name(m, mjOBJ_GEOM, d->contact[c].geom2);
          first_contact = {{"t", robot.time()}, {"geoms", {n1 ? n1 : "?", n2 ? n2 : "?"}}, {"distance_m", d->contact[c].dist}};
          break;
        }
      }
    }
    if (table_body >= 0 && robot.touches_body(table_body)) ++table_steps;
    if (k % state_every == 0) {
      st.seq(++state_seq);
      st.t_s(robot.time());
      const auto q = robot.joint_positions(), qd = robot.joint_velocities(), f = robot.touch();
      st.q().assign(q.begin(), q.end());
      st.qd().assign(qd.begin(), qd.end());
      st.touch().assign(f.begin(), f.begin() + std::min<std::size_t>(f.size(), 16));
      st.self_contact_steps(self_steps);
      st.table_contact_steps(table_steps);
      state_out.write(st);
    }
    // paced in real time; after a stall (the host did not run us) the schedule slips instead
    // of stepping the backlog back to back: a burst would apply one torque command, computed
    // before the stall, for many steps without feedback
    next_step += step_period;
    const auto now = Clock::now();
    if (now > next_step + step_period) {
      ++overruns;
      next_step = now;
    } else {
      std::this_thread::sleep_until(next_step);
    }
  }
  const json out{{"node", "robot"},
                 {"duration_s", robot.time()},
                 {"commands",
                  {{"accepted", gate.accepted()},
                   {"rejected_unsigned", gate.unsigned_count()},
                   {"rejected_bad_signature", gate.bad_signature()},
                   {"rejected_replayed", gate.replayed()},
                   {"rejected_malformed", malformed},
                   {"late", late},
                   {"last_seq", gate.last_seq()}}},
                 {"holds", holds},
                 {"overruns", overruns},
                 {"torque_steps", torque_steps},
                 {"state_published", state_seq},
                 {"self_contact_steps", self_steps},
                 {"first_self_contact", first_contact},
                 {"table_contact_steps", table_steps}};
  std::cout << out.dump() << std::endl;
  std::fprintf(stderr, "ulna node robot: %.2f s; commands accepted %llu (%llu late), rejected unsigned %llu, bad "
               "signature %llu, replayed %llu, malformed %llu; holds %llu; self-contact steps %llu\n",
               robot.time(), static_cast<unsigned long long>(gate.accepted()), static_cast<unsigned long long>(late),
               static_cast<unsigned long long>(gate.unsigned_count()),
               static_cast<unsigned long long>(gate.bad_signature()), static_cast<unsigned long long>(gate.replayed()),
               static_cast<unsigned long long>(malformed), static_cast<unsigned long long>(holds),
               static_cast<unsigned long long>(self_steps));
  return 0;
}

struct GeometryNodeOptions {
  std::string model;
  double duration = 0.0;  // [s] wall; 0 = until SIGINT/SIGTERM
  double stop = 0.0;      // [m] interference at or below this distance: touching (avoidance keeps d_stop = 0.01 m on the command)
  int domain = -1;
};

// The geometric simulator as a node: for every robot state it poses the geometric model,
// checks interference between the arms and hands and computes both arms' mass properties,
// and publishes one GeometryResult carrying the state's sequence number.
int run_geometry_node(const GeometryNodeOptions& o) {
  namespace geo = ulna::geometry;
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  const sim::SimRobot robot(ro);  // never stepped: its model, and its joints' order on the wire
  const geo::GeometryModel model = sim::geometry_model_from_mujoco(robot.model());
  const std::vector<int> robot_to_config = model.config_indices(robot.info().joints);
  geo::GeometryData data = geo::make_data(model);
  geo::InterferenceOptions opt;

  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "geometry");
  dds::Reader<msg::RobotStatePubSubType> states(p, dds::kTopicState, dds::stream_reader_qos(0.1, 1.0));
  dds::Writer<msg::GeometryResultPubSubType> out(p, dds::kTopicGeometry, dds::stream_writer_qos(0.1, 1.0));
  install_stop_handlers();
  std::fprintf(stderr, "ulna node geometry: domain %d, %zu geoms, %zu pairs, interference below %.3f m%s\n", domain,
               model.geoms.size(), model.pairs.size(), o.stop, o.duration > 0 ? "" : " (Ctrl-C stops)");

  std::vector<double> q = sim::default_configuration(robot.model());  // robot joints overwritten per state
  msg::RobotState st;
  msg::GeometryResult r;
  std::uint64_t answered = 0, malformed = 0, interference = 0, skipped = 0, prev_seq = 0, stalls = 0;
  double max_gap_s = 0.0, max_query_s = 0.0;
  auto t_prev_in = Clock::now();
  const auto t0 = Clock::now();
  while (!g_node_stop && (o.duration <= 0 || Clock::now() - t0 < std::chrono::duration<double>(o.duration))) {
    if (!states.wait(0.05) || !states.take_latest(st)) continue;
    const auto t_in = Clock::now();
    if (answered > 0) max_gap_s = std::max(max_gap_s, std::chrono::duration<double>(t_in - t_prev_in).count());
    if (answered > 0 && t_in - t_prev_in > std::chrono::milliseconds(10)) ++stalls;  // longer than the control's watchdog
    if (answered > 0 && st.seq() > prev_seq + 1) skipped += st.seq() - prev_seq - 1;
    t_prev_in = t_in;
    prev_seq = st.seq();
    if (st.q().size() != robot_to_config.size()) {
      ++malformed;
      continue;
    }
    for (std::size_t i = 0; i < robot_to_config.size(); ++i) q[robot_to_config[i]] = st.q()[i];
    geo::forward_kinematics(model, data, q);
    geo::check_interference(model, data, opt);
    double mass = 0.0;
    Eigen::Vector3d com = Eigen::Vector3d::Zero();
    r.arm_inertia().clear();
    for (Side side : {Side::kRight, Side::kLeft}) {
      const geo::ArmMassProperties mp = geo::arm_mass_properties(model, data, side);
      mass += mp.mass;
      com += mp.mass * mp.com;
      for (int k = 0; k < mp.M.rows(); ++k) r.arm_inertia().push_back(mp.M(k, k));
    }
    double dmin = std::numeric_limits<double>::infinity();
    for (double d : data.min_distance) dmin = std::min(dmin, d);
    r.seq(st.seq());
    r.t_s(st.t_s());
    r.mass_kg(mass);
    if (mass > 0) com /= mass;
    r.com_m({com.x(), com.y(), com.z()});
    r.min_distance_m(dmin);
    r.interference(dmin <= o.stop);
    if (r.interference()) ++interference;
    out.write(r);
    ++answered;
    max_query_s = std::max(max_query_s, std::chrono::duration<double>(Clock::now() - t_in).count());
  }
  const json report{{"node", "geometry"},
                    {"answered", answered},
                    {"malformed", malformed},
                    {"interference", interference},
                    {"states_skipped", skipped},
                    {"gaps_over_10ms", stalls},
                    {"max_gap_ms", 1e3 * max_gap_s},
                    {"max_answer_us", 1e6 * max_query_s}};
  std::cout << report.dump() << std::endl;
  std::fprintf(stderr, "ulna node geometry: answered %llu states (%llu with interference), %llu malformed\n",
               static_cast<unsigned long long>(answered), static_cast<unsigned long long>(interference),
               static_cast<unsigned long long>(malformed));
  return 0;
}

}  // namespace

volatile std::sig_atomic_t g_node_stop = 0;
void add_domain_option(CLI::App& cmd, int& domain) {
  cmd.add_option("--domain", domain, "DDS domain id (default $ULNA_DDS_DOMAIN or 0)")->check(CLI::Range(0, 232));
}

int node_domain(int option) { return option >= 0 ? option : dds::default_domain(); }

void install_stop_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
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
  r->add_option("--key", ro.key, "shared command key file (ulna node keygen)")->required()->check(CLI::ExistingFile);
  r->add_option("--model", ro.model, "MJCF scene (default: the bundled scene)");
  r->add_option("--duration", ro.duration, "simulated seconds, paced in real time; 0 = until Ctrl-C")
      ->check(kNonNegative);
  r->add_option("--stale", ro.stale, "hold the measured position after this long without an accepted command [s]")
      ->check(kPositive);
  r->add_option("--torque-timeout", ro.torque_timeout, "hold the measured position after this long without an accepted torque command [s]")
      ->check(kPositive);
  r->add_option("--state-rate", ro.state_rate, "robot state messages per second [Hz]")->check(CLI::Range(1.0, 1000.0));
  r->add_option("--start-pose", ro.start_pose, "named pose the robot starts in");
  add_domain_option(*r, ro.domain);
  r->callback([] { exit_code() = run_robot_node(ro); });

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
