// What driving a Unitree robot adds to each command (docs/unitree.md), against what the cycle
// costs anyway, measured in the same run:
//   - the controller's cycle on G1 alone, and with the split for the motors' own PD
//     (Controller::motor_commands);
//   - building LowCmd_ with Unitree's CRC (fill_low_cmd; G1's hg and H1's go) against Fast CDR
//     serialising the same (hg) message, which every DDS write does.
//   build/bench/ulna_bench_unitree --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include <vector>

#include "sim/robot_context.hpp"
#include "ulna/control/controller.hpp"
#include "unitree/crc.hpp"
#include "unitree/supervisor.hpp"
#include "unitree_go.h"
#include "unitree_hg.h"

namespace {

using namespace ulna;

struct G1Cycle {
  sim::RobotContext ctx = sim::load_robot(ULNA_MODEL_DIR "/unitree_g1/scene.xml");
  control::Controller ctl{control::ControlConfig{}, ctx.control_setup()};
  std::vector<double> q = ctx.pose("ready"), qd = std::vector<double>(q.size(), 0.01);
  std::vector<double> tau = std::vector<double>(q.size()), kp = tau, kd = tau, ff = tau;
  std::vector<double> touch = std::vector<double>(ctx.info.touch_sensors.size(), 0.0);
  OperatorSlots slots;
  double t = 0.0;
  G1Cycle() { ctl.reset(q, 0.0); }
  void step() {
    t += 0.002;
    ctl.step(t, q, qd, touch, slots, tau);
  }
};

void BM_G1Cycle(benchmark::State& state) {
  G1Cycle c;
  for (auto _ : state) {
    c.step();
    benchmark::DoNotOptimize(c.tau.data());
  }
}
BENCHMARK(BM_G1Cycle);

void BM_G1CycleAndMotorSplit(benchmark::State& state) {
  G1Cycle c;
  for (auto _ : state) {
    c.step();
    c.ctl.motor_commands(c.q, c.qd, c.tau, c.kp, c.kd, c.ff);
    benchmark::DoNotOptimize(c.ff.data());
  }
}
BENCHMARK(BM_G1CycleAndMotorSplit);

struct LowCmdInputs {
  std::vector<unitree::JointMotor> motors;
  std::vector<unitree::MotorFields> fields;
  LowCmdInputs() {
    for (int m = 15; m < 29; ++m) {
      motors.push_back(unitree::JointMotor{m - 15, m, -1, -3.0, 3.0, 25.0});
      fields.push_back(unitree::MotorFields{0.1 * m, 0.0, 60.0, 1.5, 0.5});
    }
  }
};

void BM_LowCmdWithCrc(benchmark::State& state) {
  LowCmdInputs in;
  unitree_hg::msg::dds_::LowCmd_ c;
  for (auto _ : state) {
    unitree::fill_low_cmd(unitree::Channel::kArmSdk, in.motors, in.fields, unitree::BodyExtras{{}, 0.0, 0.0, 1.0}, 5, c);
    benchmark::DoNotOptimize(c.crc());
  }
}
BENCHMARK(BM_LowCmdWithCrc);

// H1's (unitree_go): 20 motor slots, its 8 arm motors
void BM_GoLowCmdWithCrc(benchmark::State& state) {
  std::vector<unitree::JointMotor> motors;
  std::vector<unitree::MotorFields> fields;
  for (int m = 12; m < 20; ++m) {
    motors.push_back(unitree::JointMotor{m - 12, m, -1, -3.0, 3.0, 40.0});
    fields.push_back(unitree::MotorFields{0.1 * m, 0.0, 60.0, 1.5, 0.5});
  }
  unitree_go::msg::dds_::LowCmd_ c;
  for (auto _ : state) {
    unitree::fill_low_cmd(unitree::h1_board(), unitree::Channel::kArmSdk, motors, fields, unitree::BodyExtras{{}, 0.0, 0.0, 1.0},
                          c);
    benchmark::DoNotOptimize(c.crc());
  }
}
BENCHMARK(BM_GoLowCmdWithCrc);

void BM_PeerFastCdrSerialise(benchmark::State& state) {
  LowCmdInputs in;
  unitree_hg::msg::dds_::LowCmd_ c;
  unitree::fill_low_cmd(unitree::Channel::kArmSdk, in.motors, in.fields, unitree::BodyExtras{{}, 0.0, 0.0, 1.0}, 5, c);
  std::vector<char> buf(4096);
  for (auto _ : state) {
    eprosima::fastcdr::FastBuffer fb(buf.data(), buf.size());
    eprosima::fastcdr::Cdr cdr(fb, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
    c.serialize(cdr);
    benchmark::DoNotOptimize(buf.data());
  }
}
BENCHMARK(BM_PeerFastCdrSerialise);

}  // namespace
