// The simulated robot behind Unitree's low-level interface (`ulna node robot --protocol
// unitree-hg|unitree-go`): software written against Unitree's SDK drives ulna's MuJoCo G1
// (unitree-hg) or H1 (unitree-go) over rt/arm_sdk (the robot's own controller blending it in by
// the weight) or rt/lowcmd (the motor boards' PD, every motor), CRC-checked, rt/lowstate out at
// 500 Hz, paced in real time (src/unitree/onboard_controller.hpp, docs/unitree.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds/endpoint.hpp"
#include "nodes/robot_gate.hpp"
#include "programs/node_common.hpp"
#include "programs/robot_node.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"
#include "teleop/loop_priority.hpp"
#include "unitree/motion_switcher.hpp"
#include "unitree/motor_boards.hpp"
#include "unitree/onboard_controller.hpp"
#include "unitree_goPubSubTypes.h"
#include "unitree_hgPubSubTypes.h"

namespace ulna::programs {
namespace {

using nlohmann::json;
using Clock = NodeClock;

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
  return {{"node", "robot"},
          {"protocol", o.protocol},
          {"duration_s", s.robot->time()},
          {"motors_mapped", s.mapped},
          {"states", states},
          {"commands", {{"received", c.received}, {"crc_bad", c.crc_bad}, {"non_finite", c.non_finite}, {"applied", c.applied}}},
          {"timeouts", c.timeouts},
          {"arm_sdk",
           {{"received", a.received},
            {"crc_bad", a.crc_bad},
            {"non_finite", a.non_finite},
            {"applied", a.applied},
            {"leg_fields_ignored", a.leg_fields_ignored},
            {"timeouts", a.timeouts},
            {"weight_max", a.weight_max},
            {"weight_last", a.weight_last},
            {"ignored_in_low_level", m.arm_sdk_ignored()}}},
          {"low_level", m.low_level()},
          {"overruns", overruns},
          {"alarm", alarm.empty() ? json(nullptr) : json(alarm)},
          {"command_writers", writers}};
}

template <class CmdType, class StateType>
int serve_unitree(const RobotNodeOptions& o, const unitree::Board& board, const char* bundled) {
  UnitreeSim s = load_unitree_sim(o, board, bundled);  // vetted and loaded at the priority it was started with
  const teleop::LoopPriority priority;                 // as the robot's board runs its loop: real time; DDS's threads inherit it
  sim::SimRobot& robot = *s.robot;
  unitree::SimulatedMotors motors(board, s.map, s.limits, s.q0);
  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "robot_unitree");
  dds::Reader<CmdType> lowcmd(p, "rt/lowcmd", unitree_reader_qos()), arm_sdk(p, "rt/arm_sdk", unitree_reader_qos());
  dds::Writer<StateType> state_out(p, "rt/lowstate", unitree_writer_qos());
  unitree::MotionSwitcherServer switcher(p, "");  // no locomotion controller of its own: released
  install_stop_handlers();
  std::fprintf(stderr,
               "ulna node robot: Unitree %s interface on DDS domain %d: rt/arm_sdk and rt/lowcmd in, rt/lowstate "
               "out at 500 Hz; %ld of %s's %zu motors in %s%s\n",
               o.protocol.c_str(), domain, s.mapped, board.robot, board.motors.size(), s.model.c_str(),
               o.duration > 0 ? "" : " (Ctrl-C stops)");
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

}  // namespace

int run_unitree_robot_node(const RobotNodeOptions& o) {
  if (o.protocol == "unitree-go") {
    return serve_unitree<unitree_go::msg::dds_::LowCmd_PubSubType, unitree_go::msg::dds_::LowState_PubSubType>(
        o, unitree::h1_board(), "unitree_h1");
  }
  return serve_unitree<unitree_hg::msg::dds_::LowCmd_PubSubType, unitree_hg::msg::dds_::LowState_PubSubType>(
      o, unitree::g1_board(), "unitree_g1");
}

}  // namespace ulna::programs
