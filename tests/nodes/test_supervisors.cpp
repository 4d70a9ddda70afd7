// The distributed nodes' logic without processes or DDS: the control node's supervisor, the
// robot node's command gate and pacing, the geometry node's answer — every failure semantic
// of docs/distributed.md, on a fake clock in milliseconds.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "nodes/control_supervisor.hpp"
#include "nodes/geometry_answer.hpp"
#include "nodes/robot_gate.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/robot_context.hpp"

namespace ulna::nodes {
namespace {

using Action = SupervisorOutput::Action;

std::vector<std::string> kinds(const SupervisorOutput& o) {
  std::vector<std::string> k;
  for (int i = 0; i < o.event_count; ++i) k.push_back(o.events[static_cast<std::size_t>(i)].kind);
  return k;
}

/// A robot state every millisecond and a geometry node that answers each one, on a fake clock.
struct Loop {
  SupervisorConfig config;
  ControlSupervisor sup{config};
  double now = 0.0;            ///< the node's clock [s]
  double robot_t = 0.0;        ///< the robot's own clock [s]
  std::uint64_t seq = 0;       ///< robot states sent
  std::uint64_t answered = 0;  ///< the newest state the geometry node answered
  bool geometry = true;        ///< it answers
  bool interference = false;   ///< ... reporting interference
  std::vector<SupervisorOutput> outputs;

  explicit Loop(SupervisorConfig c = {}) : config(c), sup(c) {}

  /// One millisecond: a state (when `robot`), its geometry answer (when `geometry`), an
  /// operator sample every 10 ms (when `operator_streams`).
  SupervisorOutput tick(bool robot = true, bool operator_streams = true) {
    now += 0.001;
    SupervisorInput in;
    in.now = now;
    if (robot) {
      robot_t += 0.001;
      in.state = true;
      in.state_seq = ++seq;
      in.state_t = robot_t;
    }
    if (geometry && robot) {
      // the answer to the state before this one (one cycle of transport)
      if (seq > 1) {
        in.results = 1;
        in.result_seq = seq - 1;
        in.interference = interference;
        in.interference_results = interference ? 1 : 0;
      }
    }
    in.operator_sample = operator_streams && std::lround(now * 1000) % 10 == 0;
    in.operator_writers_matched = true;
    outputs.push_back(sup.step(in));
    return outputs.back();
  }
  /// Ticks until engaged (start-up, then the first cycle).
  void engage() {
    for (int k = 0; k < 10 && !sup.engaged(); ++k) tick();
    ASSERT_TRUE(sup.engaged());
  }
  /// The first tick (from now on, `ms` of them) whose output has an event of `kind`: its index, or -1.
  int first_event(const std::string& kind, std::size_t from) const {
    for (std::size_t i = from; i < outputs.size(); ++i) {
      for (const auto& k : kinds(outputs[i])) {
        if (k == kind) return static_cast<int>(i - from);
      }
    }
    return -1;
  }
};

TEST(ControlSupervisor, StartsWithTheRobotAndTheGeometryNodeAndFailsWithoutThem) {
  Loop a;
  EXPECT_EQ(a.tick().action, Action::kWait) << "start-up: the state that completes it is not acted on";
  EXPECT_EQ(a.tick().action, Action::kWait) << "a result for the first state arrives with the second";
  const SupervisorOutput first = a.tick();
  EXPECT_EQ(first.action, Action::kCycle);
  EXPECT_TRUE(first.engage);
  EXPECT_EQ(kinds(first), std::vector<std::string>{"engaged"});

  SupervisorConfig c;
  c.wait = 0.5;
  Loop no_robot(c);
  SupervisorOutput o;
  for (int k = 0; k < 600 && o.action != Action::kFailed; ++k) o = no_robot.tick(/*robot=*/false);
  EXPECT_EQ(o.action, Action::kFailed);
  EXPECT_NEAR(no_robot.now, 0.5, 0.0015);
  EXPECT_EQ(o.failure, "no robot state (is `ulna node robot` running?)");
  Loop no_geometry(c);
  no_geometry.geometry = false;
  o = {};
  for (int k = 0; k < 600 && o.action != Action::kFailed; ++k) o = no_geometry.tick();
  EXPECT_EQ(o.failure, "no geometry result (is `ulna node geometry` running?)");
  c.require_geometry = false;
  Loop without(c);
  without.geometry = false;
  without.engage();
  for (int k = 0; k < 100; ++k) EXPECT_FALSE(without.tick().interlock) << "no geometry node, no watchdog";
}

TEST(ControlSupervisor, ALostGeometryNodeEngagesTheInterlockAfterFiveCyclesAndItsReturnReleasesIt) {
  Loop a;
  a.engage();
  for (int k = 0; k < 100; ++k) ASSERT_FALSE(a.tick().interlock);
  const std::size_t lost_at = a.outputs.size();
  a.geometry = false;  // killed
  for (int k = 0; k < 20; ++k) a.tick();
  const int cycles = a.first_event("interlock", lost_at);
  EXPECT_EQ(cycles + 1, 5) << "5 ms of control cycles without a newer result (geometry_timeout)";
  const SupervisorOutput& at = a.outputs[lost_at + static_cast<std::size_t>(cycles)];
  EXPECT_TRUE(at.interlock);
  EXPECT_EQ(at.events[0].text, "geometry node lost: arms stopping");
  EXPECT_NEAR(at.t - at.t_last_result, 0.005, 1e-9) << "the stop is measured from the last result";
  for (std::size_t i = lost_at + static_cast<std::size_t>(cycles); i < a.outputs.size(); ++i) EXPECT_TRUE(a.outputs[i].interlock);
  const std::size_t back_at = a.outputs.size();
  a.geometry = true;
  a.tick();
  EXPECT_EQ(a.first_event("interlock_released", back_at), 0);
  EXPECT_FALSE(a.outputs.back().interlock);
  EXPECT_EQ(a.sup.counts().interlock_releases, 1u);
}

TEST(ControlSupervisor, AStallOfTheWholeHostIsNotALostGeometryNode) {
  // counted in control cycles: 40 ms without any state (and so without results) is a stalled
  // host, not a lost node; the geometry node answers the first state after the stall
  Loop a;
  a.engage();
  for (int k = 0; k < 50; ++k) a.tick();
  for (int k = 0; k < 40; ++k) a.tick(/*robot=*/false);
  for (int k = 0; k < 50; ++k) EXPECT_FALSE(a.tick().interlock) << k;
  EXPECT_EQ(a.sup.counts().robot_lost, 0u) << "40 ms is within the robot timeout (50 ms)";
  EXPECT_NEAR(a.sup.counts().state_max_gap_s, 0.041, 1e-9);
}

TEST(ControlSupervisor, ResultsThatTrailTheStatesFourTimesTheTimeoutInterlockToo) {
  Loop a;
  a.engage();
  std::size_t first_lock = 0;
  for (int k = 0; k < 60 && first_lock == 0; ++k) {
    // newer results keep coming, but for states 25 cycles old: the geometry node falls behind
    a.now += 0.001;
    a.robot_t += 0.001;
    SupervisorInput in;
    in.now = a.now;
    in.state = true;
    in.state_seq = ++a.seq;
    in.state_t = a.robot_t;
    in.results = 1;
    in.result_seq = a.seq > 25 ? a.seq - 25 : 1;
    in.operator_sample = true;
    if (a.sup.step(in).interlock) first_lock = a.seq;
  }
  EXPECT_GT(first_lock, 0u) << "a 25-cycle lag is past 4 x 5 cycles";
}

TEST(ControlSupervisor, InterferenceReportedInterlocksUntilAClearResult) {
  Loop a;
  a.engage();
  a.tick();
  a.interference = true;
  const SupervisorOutput o = a.tick();
  EXPECT_TRUE(o.interlock);
  EXPECT_EQ(o.events[0].text, "interference reported: arms stopping");
  a.interference = false;
  EXPECT_FALSE(a.tick().interlock);
  EXPECT_EQ(a.sup.counts().geometry_interference, 1u);
}

TEST(ControlSupervisor, ALostRobotRaisesOneAlarmAndARejoinReengagesWithTheClockGoingOn) {
  Loop a;
  a.engage();
  for (int k = 0; k < 100; ++k) a.tick();
  const double t_before = a.outputs.back().t;
  const std::size_t lost_at = a.outputs.size();
  for (int k = 0; k < 200; ++k) EXPECT_NE(a.tick(/*robot=*/false).action, Action::kCycle);
  EXPECT_NEAR(a.first_event("alarm", lost_at) + 1, 50, 1) << "the alarm 50 ms (robot_timeout) after the last state";
  EXPECT_EQ(a.sup.counts().robot_lost, 1u) << "one alarm, however long";
  EXPECT_TRUE(a.sup.robot_alarm());
  // a restarted robot: its clock and sequence numbers start again
  a.robot_t = 0.0;
  a.seq = 0;
  const SupervisorOutput back = a.tick();
  EXPECT_EQ(back.action, Action::kCycle);
  EXPECT_TRUE(back.reengage);
  EXPECT_EQ(kinds(back), std::vector<std::string>{"rejoin"});
  EXPECT_NEAR(back.t, t_before + 0.001, 1e-12) << "the control clock goes on, it does not restart";
  const SupervisorOutput next = a.tick();
  EXPECT_NEAR(next.t, t_before + 0.002, 1e-12);
  for (int k = 0; k < 20; ++k) EXPECT_FALSE(a.tick().interlock) << "the new robot's states are answered from 1 again";
  EXPECT_EQ(a.sup.counts().robot_rejoins, 1u);
}

TEST(ControlSupervisor, ALostOperatorEndsTheRunAfterTenSeconds) {
  Loop a;
  a.engage();
  for (int k = 0; k < 100; ++k) a.tick();
  const std::size_t quiet_at = a.outputs.size();
  SupervisorOutput o;
  int ticks = 0;
  while (o.action != Action::kDone && ticks < 20000) {
    o = a.tick(/*robot=*/true, /*operator_streams=*/false);
    ++ticks;
  }
  EXPECT_EQ(o.action, Action::kDone);
  EXPECT_NEAR(ticks * 1e-3, 10.0, 0.02) << "operator_gone [s]";
  EXPECT_GE(a.first_event("operator_gone", quiet_at), 0);
  // an operator that says hello and never streams ends the run too
  Loop b;
  b.engage();
  SupervisorInput hello;
  hello.now = b.now;
  hello.operator_hello = "42-7";
  b.sup.step(hello);
  o = {};
  ticks = 0;
  while (o.action != Action::kDone && ticks < 20000) {
    o = b.tick(true, false);
    ++ticks;
  }
  EXPECT_NEAR(ticks * 1e-3, 10.0, 0.02);
}

TEST(ControlSupervisor, TheOperatorsHelloIsAnsweredOnceItsWritersAreMatched) {
  Loop a;
  a.engage();
  SupervisorInput in;
  in.now = a.now + 0.001;
  in.operator_hello = "123-456";
  in.operator_writers_matched = false;
  in.state = true;
  in.state_seq = ++a.seq;
  in.state_t = (a.robot_t += 0.001);
  EXPECT_EQ(a.sup.step(in).event_count, 0) << "not yet: its samples would be lost";
  const SupervisorOutput o = a.tick();  // writers matched
  ASSERT_EQ(kinds(o), std::vector<std::string>{"operator_ready"});
  EXPECT_EQ(o.events[0].text, "123-456");
  EXPECT_EQ(a.tick().event_count, 0) << "once";
}

// The operator waits only for the answer to its hello (the "engaged" event can be gone from
// the control node's event history by the time a restarted operator joins): a hello that
// arrives while the control node is still starting is answered once it is up.
TEST(ControlSupervisor, AHelloDuringStartUpIsAnsweredOnceTheControlNodeIsUp) {
  Loop a;
  SupervisorInput in;
  in.now = 0.0005;
  in.operator_hello = "77-1";  // before any robot state or geometry result
  in.operator_writers_matched = true;
  EXPECT_EQ(a.sup.step(in).event_count, 0);
  EXPECT_FALSE(a.sup.started());
  int ready_at = -1;
  for (int k = 0; k < 10 && ready_at < 0; ++k) {
    const SupervisorOutput o = a.tick();
    for (int i = 0; i < o.event_count; ++i) {
      if (o.events[static_cast<std::size_t>(i)].kind == "operator_ready") {
        EXPECT_EQ(o.events[static_cast<std::size_t>(i)].text, "77-1");
        EXPECT_TRUE(a.sup.engaged()) << "answered in the cycle that engages, or later";
        ready_at = k;
      }
    }
  }
  EXPECT_GE(ready_at, 0) << "the hello was dropped during start-up: the operator would wait for ever";
}

TEST(ControlSupervisor, TheEndEventOrTheDurationEndsTheRun) {
  Loop a;
  a.engage();
  a.tick();
  SupervisorInput end;
  end.now = a.now;
  end.operator_end = true;
  a.sup.step(end);
  EXPECT_EQ(a.tick().action, Action::kDone) << "at the next state";
  SupervisorConfig c;
  c.duration = 0.2;
  Loop b(c);
  b.engage();
  int cycles = 1;
  while (b.tick().action == Action::kCycle) ++cycles;
  EXPECT_EQ(cycles, 200) << "0.2 s of robot time after engaging";
  // the robot lost and the session over: done without any state
  Loop d;
  d.engage();
  for (int k = 0; k < 60; ++k) d.tick(false);
  SupervisorInput over;
  over.now = d.now;
  over.operator_end = true;
  EXPECT_EQ(d.sup.step(over).action, Action::kDone);
}

TEST(ControlSupervisor, MalformedAndMissedStatesAreCounted) {
  Loop a;
  a.engage();
  SupervisorInput bad;
  bad.now = a.now + 0.001;
  bad.state = true;
  bad.state_sized = false;
  bad.state_seq = ++a.seq;
  bad.state_t = (a.robot_t += 0.001);
  EXPECT_EQ(a.sup.step(bad).action, Action::kWait);
  a.seq += 3;  // three states lost in transit
  a.tick();
  EXPECT_EQ(a.sup.counts().state_malformed, 1u);
  EXPECT_EQ(a.sup.counts().states_missed, 4u) << "the malformed one and the three lost";
}

TEST(ControlSupervisor, ContactStepsAreCountedFromEngagingAndAcrossARejoin) {
  Loop a;
  SupervisorInput in;
  while (!a.sup.started()) a.tick();
  ASSERT_FALSE(a.sup.engaged());
  in.now = (a.now += 0.001);
  in.state = true;
  in.state_seq = ++a.seq;
  in.state_t = (a.robot_t += 0.001);
  in.results = 1;
  in.result_seq = a.seq - 1;
  in.self_contact_steps = 7;  // before engaging: not ours
  in.operator_sample = true;
  const SupervisorOutput first = a.sup.step(in);
  ASSERT_TRUE(first.engage);
  EXPECT_EQ(first.self_contact_steps, 0) << "the robot's 7 steps before engaging are not this run's";
  in.now = (a.now += 0.001);
  in.state_seq = ++a.seq;
  in.state_t = (a.robot_t += 0.001);
  in.result_seq = a.seq - 1;
  in.self_contact_steps = 9;
  EXPECT_EQ(a.sup.step(in).self_contact_steps, 2);
}

// --- the robot node's gate and pacing --------------------------------------------------------

TEST(RobotGate, AppliesOnlyWellFormedVerifiedFiniteCommandsAndHoldsWhenTheyStop) {
  RobotGateConfig c;
  c.joints = 4;
  RobotGate g(c);
  int verified = 0;
  auto yes = [&] {
    ++verified;
    return true;
  };
  auto no = [&] {
    ++verified;
    return false;
  };
  EXPECT_TRUE(g.holding()) << "the start pose until the first command";
  EXPECT_EQ(g.on_command(0.0, 1, 4, 3, true, yes, true), GateVerdict::kMalformed) << "3 torques for 4 joints";
  EXPECT_EQ(g.on_command(0.0, 2, 4, 4, true, yes, true), GateVerdict::kMalformed) << "no mode 2";
  EXPECT_EQ(g.on_command(0.0, 0, 4, 4, true, yes, true), GateVerdict::kMalformed) << "a position command carries no torques";
  EXPECT_EQ(verified, 0) << "the verifier sees only well-formed commands";
  EXPECT_EQ(g.on_command(0.0, 1, 4, 4, true, no, true), GateVerdict::kRefused) << "unsigned, forged or replayed";
  EXPECT_EQ(g.on_command(0.0, 1, 4, 4, false, yes, true), GateVerdict::kMalformed) << "a NaN torque";
  EXPECT_TRUE(g.holding());
  EXPECT_EQ(g.malformed(), 4u);
  EXPECT_EQ(g.on_command(1.000, 1, 4, 4, true, yes, false), GateVerdict::kApplyTorques);
  EXPECT_EQ(g.late(), 1u) << "computed from an older state";
  EXPECT_FALSE(g.holding());
  for (double t = 1.001; t < 1.0105; t += 0.001) EXPECT_FALSE(g.hold_due(t)) << t;
  EXPECT_TRUE(g.hold_due(1.011)) << "10 ms after the last torque command: hold";
  EXPECT_FALSE(g.hold_due(1.012)) << "once";
  EXPECT_EQ(g.holds(), 1u);
  EXPECT_EQ(g.on_command(2.000, 0, 4, 0, true, yes, true), GateVerdict::kApplyPositions);
  EXPECT_FALSE(g.hold_due(2.040)) << "position commands: 50 ms";
  EXPECT_TRUE(g.hold_due(2.051));
}

TEST(RobotGate, ThePacerSlipsAfterAStallInsteadOfBursting) {
  using namespace std::chrono;
  const Pacer::Clock::time_point t0{};
  Pacer p(milliseconds(1), t0);
  EXPECT_EQ(p.next(t0 + microseconds(300)), t0 + milliseconds(1));
  EXPECT_EQ(p.next(t0 + milliseconds(1) + microseconds(200)), t0 + milliseconds(2));
  // the host did not run us for 30 ms: the next step is now, not 29 steps back to back
  const auto late = t0 + milliseconds(32);
  EXPECT_EQ(p.next(late), late);
  EXPECT_EQ(p.overruns(), 1u);
  EXPECT_EQ(p.next(late + microseconds(100)), late + milliseconds(1));
}

// --- the geometry node's answer ----------------------------------------------------------------

TEST(GeometryAnswer, FlagsInterferenceAtTheStopDistanceAndSumsBothArms) {
  const sim::RobotContext ctx = sim::load_robot(std::string(ULNA_MODEL_DIR) + "/scene.xml");
  geometry::GeometryData data = geometry::make_data(ctx.geometry);
  std::vector<double> config = ctx.config0;
  std::vector<double> q(ctx.info.joints.size(), 0.0);
  const GeometryAnswer apart = answer_state(ctx.geometry, data, ctx.robot_to_config, config, q, 0.0);
  EXPECT_FALSE(apart.interference);
  EXPECT_GT(apart.min_distance_m, 0.0);
  EXPECT_EQ(apart.arm_inertia.size(), 2u * kArmDof);
  // both arms' mass: what the geometric model's own mass properties say
  double mass = 0;
  for (Side s : {Side::kRight, Side::kLeft}) mass += geometry::arm_mass_properties(ctx.geometry, data, s).mass;
  EXPECT_DOUBLE_EQ(apart.mass_kg, mass);
  EXPECT_TRUE(answer_state(ctx.geometry, data, ctx.robot_to_config, config, q, apart.min_distance_m).interference)
      << "at or below the stop distance";
  // the forearms crossed (ulna check's example): in contact
  q[ctx.info.joint_index("right_shoulder_yaw")] = 1.4;
  q[ctx.info.joint_index("right_elbow")] = -1.57;
  q[ctx.info.joint_index("left_shoulder_yaw")] = -1.4;
  q[ctx.info.joint_index("left_elbow")] = -1.57;
  const GeometryAnswer crossed = answer_state(ctx.geometry, data, ctx.robot_to_config, config, q, 0.0);
  EXPECT_LT(crossed.min_distance_m, apart.min_distance_m);
}

}  // namespace
}  // namespace ulna::nodes
