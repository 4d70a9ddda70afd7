#include "programs/robot_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds/command_auth.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "nodes/robot_gate.hpp"
#include "programs/node_common.hpp"
#include "sim/sim_robot.hpp"
#include "teleop/loop_priority.hpp"
#include "ulna/robot_poses.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ulna::programs {
namespace {

using nlohmann::json;
using Clock = NodeClock;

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

}  // namespace

int run_robot_node(const RobotNodeOptions& o) {
  dds::CommandVerifier verifier(dds::load_key(o.key));
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  sim::SimRobot robot(ro);              // the model vetted and loaded at the priority it was started with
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
  std::fprintf(stderr,
               "ulna node robot: domain %d, %zu joints, key %s, state at %.0f Hz, hold after %.0f ms "
               "without a torque command (%.0f ms position)%s\n",
               domain, n, o.key.c_str(), o.state_rate, o.torque_timeout * 1e3, o.stale * 1e3,
               o.duration > 0 ? "" : " (Ctrl-C stops)");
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
      const auto verdict = gate.on_command(
          robot.time(), c.mode(), c.q().size(), c.tau().size(), all_finite(c.q()) && all_finite(c.tau()),
          [&] { return dds::verify(verifier, c) == dds::Verdict::kAccepted; }, c.state_seq() == state_seq);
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
  report.update({{"loop_priority", priority.got()},
                 {"alarm", alarm.empty() ? json(nullptr) : json(alarm)},
                 {"command_writers", commands.writers().writers_seen()}});
  mark_node_end(report, !alarm.empty(), g_node_stop != 0);
  std::cout << report.dump() << std::endl;
  std::fprintf(stderr,
               "ulna node robot: %.2f s; commands accepted %llu (%llu late), rejected unsigned %llu, bad "
               "signature %llu, replayed %llu, malformed %llu; holds %llu; self-contact steps %llu\n",
               robot.time(), static_cast<unsigned long long>(verifier.accepted()), static_cast<unsigned long long>(gate.late()),
               static_cast<unsigned long long>(verifier.unsigned_count()),
               static_cast<unsigned long long>(verifier.bad_signature()), static_cast<unsigned long long>(verifier.replayed()),
               static_cast<unsigned long long>(gate.malformed()), static_cast<unsigned long long>(gate.holds()),
               static_cast<unsigned long long>(self_steps));
  return alarm.empty() ? 0 : 1;
}

}  // namespace ulna::programs
