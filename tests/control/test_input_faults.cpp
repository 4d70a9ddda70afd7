// Bad input never reaches an actuator: glove samples are validated like tracker samples
// (finite, in range, at a plausible rate), and a non-finite command or torque, whatever its
// cause, makes its side hold (never zero torque, never NaN to the robot).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>

#include "io/session_json.hpp"
#include "teleop/teleop.hpp"
#include "ulna/control/controller.hpp"
#include "ulna/robot_poses.hpp"
#include "ulna/scenarios.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/mujoco_model.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"

namespace ulna {
namespace {

using nlohmann::json;
const std::string kModel = std::string(ULNA_MODEL_DIR) + "/scene.xml";

/// The grasp scenario as a session file, with `edit` applied to the first right-glove sample
/// at or after 2 s.
std::string grasp_session_with(const std::string& name, const std::function<void(GloveSample&)>& edit) {
  Session s = make_scenario("grasp", sim::load_robot(kModel).arms);
  for (auto& e : s.events) {
    if (e.type == OperatorEvent::Type::kGlove && e.side == 0 && e.t >= 2.0) {
      edit(e.glove);
      break;
    }
  }
  const std::string path = testing::TempDir() + "ulna_faults_" + name + ".jsonl";
  std::ofstream f(path);
  io::write_session(f, s);
  return path;
}

json run_session(const std::string& path) {
  teleop::RunOptions o;
  o.model = kModel;
  o.session_path = path;
  return teleop::run(o);
}

TEST(InputFaults, OneExtremeGloveValueIsRejectedAndTheArmKeepsTracking) {
  // once: 1e308 in the wrist pitch overflowed the glove velocity to infinity, 27 000 NaN
  // commands became 0 N m and the arm dropped on the table
  const json clean = run_session(grasp_session_with("clean", [](GloveSample&) {}));
  const json wrist = run_session(grasp_session_with("wrist", [](GloveSample& g) { g.wrist_pitch = 1e308; }));
  const json finger = run_session(grasp_session_with("finger", [](GloveSample& g) { g.hand[3] = 1e308; }));
  for (const json* r : {&wrist, &finger}) {
    EXPECT_EQ((*r)["nan_commands"], 0);
    EXPECT_EQ((*r)["command_faults"], 0);
    EXPECT_EQ((*r)["input"]["glove_outside"], 1) << "counted, as one rejected sample";
    EXPECT_EQ((*r)["input"]["glove_rejected"], 1);
    EXPECT_EQ((*r)["table_contacts"], clean["table_contacts"]) << "the arm did not drop";
    EXPECT_EQ((*r)["modes_at_end"]["right"], "tracking");
    EXPECT_GT((*r)["objects"]["cube"]["max_lift_m"].get<double>(), 0.05) << "and the cube is still lifted";
  }
  EXPECT_EQ(clean["input"]["glove_rejected"], 0);
}

/// A controller on the bundled robot, driven cycle by cycle.
struct Rig {
  sim::SimRobot robot{[] {
    sim::SimRobotOptions ro;
    ro.model_path = kModel;
    return ro;
  }()};
  sim::RobotContext ctx = sim::load_robot(kModel);
  std::array<ArmParams, 2>& arms = ctx.arms;
  control::ControlConfig config;
  control::Controller ctl;
  OperatorSlots slots;
  std::vector<double> tau = std::vector<double>(robot.info().joints.size(), 0.0);
  std::vector<double> q, qd;
  int hand_index = -1;  ///< the right index finger's mcp flexion, in robot order

  explicit Rig(bool avoidance = true)
      : config([&] {
          control::ControlConfig c;
          c.avoidance.enabled = avoidance;
          return c;
        }()),
        ctl(config, ctx.control_setup()) {
    robot.set_joint_positions(named_pose(robot.info(), "ready"));
    ctl.reset(robot.joint_positions(), robot.time());
    hand_index = robot.info().joint_index("right_index_mcp_flexion");
  }
  ArmAngles arm_angles(int side) const {
    ArmAngles a{};
    for (int k = 0; k < kArmDof; ++k) {
      a[k] =
          robot.joint_positions()[robot.info().joint_index((side == 0 ? "right_" : "left_") + std::string(kArmJointSuffix[k]))];
    }
    return a;
  }
  /// Both trackers where the arms are (FK of the measured arms), and a right glove sample, at t.
  void operator_at(double t, double finger) {
    for (int s = 0; s < 2; ++s) {
      TrackerSample ts;
      ts.t = t;
      ts.X_ST = tracker_pose(arms[s], arm_angles(s));
      slots.tracker[s].write(ts);
    }
    const ArmAngles a = arm_angles(0);
    GloveSample g;
    g.t = t;
    g.wrist_pitch = a[kWristPitch];
    g.hand.fill(0.1);
    g.hand[5] = finger;  // index mcp flexion (kHandJoints order: thumb 0-3, index 4-7)
    slots.glove[0].write(g);
  }
  /// One cycle; `corrupt` may spoil the measured state first.
  void cycle(const std::function<void(std::vector<double>&)>& corrupt = {}) {
    const auto qs = robot.joint_positions(), qds = robot.joint_velocities();
    q.assign(qs.begin(), qs.end());
    qd.assign(qds.begin(), qds.end());
    if (corrupt) corrupt(q);
    ctl.step(robot.time(), q, qd, robot.touch(), slots, tau);
    robot.command_torques(tau);
    robot.step();
  }
  bool all_finite() const {
    for (double v : tau) {
      if (!std::isfinite(v)) return false;
    }
    return true;
  }
};

TEST(InputFaults, AGloveSpikeIsRejectedAndARealMoveIsFollowed) {
  Rig rig(/*avoidance=*/false);  // the hand's own motion, not the avoidance's scaling of it
  auto run_for = [&](int cycles, double finger) {
    for (int k = 0; k < cycles; ++k) {
      if (k % 10 == 0) rig.operator_at(rig.robot.time(), finger);  // 100 Hz
      rig.cycle();
    }
  };
  run_for(500, 0.2);
  EXPECT_EQ(rig.ctl.counters().glove.rejected, 0);
  // one sample 1.3 rad away 10 ms after the last: faster than a finger moves
  run_for(10, 1.5);
  EXPECT_EQ(rig.ctl.counters().glove.jumps, 1);
  run_for(300, 0.2);
  EXPECT_EQ(rig.ctl.counters().glove.jumps, 1) << "the track resumes";
  EXPECT_NEAR(rig.ctl.commands()[rig.hand_index], 0.2, 0.02) << "the spike never reached the command";
  // the glove really is somewhere else now: its samples are accepted as soon as the time
  // since the last accepted one explains the move (at most jump_confirm of them)
  run_for(600, 1.3);
  const auto& c = rig.ctl.config();
  int rejected = 0;  // samples 10 ms apart until glove_jump + glove_max_rate * dt covers 1.1 rad
  while (c.glove.jump + c.glove.max_rate * 0.01 * (rejected + 1) < 1.1) ++rejected;
  EXPECT_EQ(rig.ctl.counters().glove.jumps, 1 + std::min(rejected, c.glove.jump_confirm - 1));
  EXPECT_NEAR(rig.ctl.commands()[rig.hand_index], 1.3, 0.02) << "and the hand follows, within its command limits";
  // a 1 kHz glove: the time since the last accepted sample explains 1.1 rad only after 15 ms,
  // so the jump_confirm consistent samples re-anchor the track first
  const long before = rig.ctl.counters().glove.jumps;
  for (int k = 0; k < 600; ++k) {
    rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  EXPECT_EQ(rig.ctl.counters().glove.jumps - before, c.glove.jump_confirm);
  EXPECT_EQ(rig.ctl.counters().glove.reanchors, 1) << "the re-anchor, counted on the glove's own channel";
  EXPECT_EQ(rig.ctl.counters().tracker.reanchors, 0) << "the tracker never jumped";
  EXPECT_NEAR(rig.ctl.commands()[rig.hand_index], 0.2, 0.02);
  EXPECT_EQ(rig.ctl.counters().nan_commands, 0);
}

/// The right arm's measured joints (robot order indices and values).
std::vector<double> right_arm(const Rig& rig) {
  std::vector<double> a;
  for (int k = 0; k < kArmDof; ++k)
    a.push_back(rig.robot.joint_positions()[rig.robot.info().joint_index("right_" + std::string(kArmJointSuffix[k]))]);
  return a;
}

double max_drift(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

TEST(InputFaults, ANonFiniteMeasurementHoldsTheSideNeverZeroTorque) {
  Rig rig;
  for (int k = 0; k < 800; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  ASSERT_EQ(rig.ctl.mode(0), control::SideMode::kTracking);
  ASSERT_EQ(rig.ctl.mode(1), control::SideMode::kTracking);
  const int elbow = rig.robot.info().joint_index("right_elbow");
  const int pitch = rig.robot.info().joint_index("right_shoulder_pitch");
  const std::vector<double> before = right_arm(rig);
  // a dead elbow encoder for a whole second: the arm is held where it was, against gravity
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle([&](std::vector<double>& q) { q[elbow] = std::numeric_limits<double>::quiet_NaN(); });
    ASSERT_TRUE(rig.all_finite()) << "no NaN reaches the robot, cycle " << k;
    ASSERT_NE(rig.tau[pitch], 0.0) << "the shoulder holds the arm against gravity, cycle " << k;
    worst = std::max(worst, max_drift(before, right_arm(rig)));
  }
  EXPECT_LT(worst, 0.05) << "the arm neither drops nor drifts [rad]";
  EXPECT_GT(rig.ctl.counters().nan_commands, 0) << "the non-finite torques are counted";
  EXPECT_EQ(rig.ctl.counters().command_faults, 1) << "one episode, however long";
  EXPECT_EQ(rig.ctl.counters().state_invalid, 1000);
  EXPECT_EQ(rig.ctl.mode(0), control::SideMode::kSafeStop) << "the side holds";
  EXPECT_EQ(rig.ctl.mode(1), control::SideMode::kTracking) << "the other side is not touched";
  for (double c : rig.ctl.commands()) EXPECT_TRUE(std::isfinite(c)) << "no NaN stays in the commands";
  // good measurements again: the side holds, then tracks after resume_after of good input
  for (int k = 0; k < 1000; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
    ASSERT_TRUE(rig.all_finite()) << k;
  }
  EXPECT_EQ(rig.ctl.mode(0), control::SideMode::kTracking);
  EXPECT_EQ(rig.ctl.counters().command_faults, 1);
}

// The controller as a whole, with a headset's uneven frames (11 to 80 ms apart, seeded): after a
// safe stop for lost input, both arms track again within 1 s of good input (the mode machine
// judges the samples' time stamps, which the controller hands it), and not before 0.3 s.
TEST(InputFaults, UnevenSamplesLeaveASafeStopWithinASecond) {
  Rig rig;
  for (int k = 0; k < 800; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  ASSERT_EQ(rig.ctl.mode(0), control::SideMode::kTracking);
  for (int k = 0; k < 700; ++k) rig.cycle();  // the input lost for 0.7 s
  ASSERT_EQ(rig.ctl.mode(0), control::SideMode::kSafeStop);
  ASSERT_EQ(rig.ctl.mode(1), control::SideMode::kSafeStop);
  EXPECT_NEAR(rig.ctl.resume_need(0).seconds, rig.ctl.config().mode.resume_after, 1e-12) << "what it waits for";
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> gap(1.0 / 90.0, 0.080);
  const double t0 = rig.robot.time();
  double next = t0, tracked = -1.0;
  for (int k = 0; k < 2000 && tracked < 0; ++k) {
    const double t = rig.robot.time();
    if (t >= next - 1e-9) {
      rig.operator_at(t, 0.2);  // stamped when it comes, as the headset's samples are
      next = t + gap(rng);
    }
    rig.cycle();
    if (rig.ctl.mode(0) == control::SideMode::kTracking && rig.ctl.mode(1) == control::SideMode::kTracking)
      tracked = rig.robot.time();
  }
  ASSERT_GE(tracked, 0.0) << "still stopped after 2 s of good input";
  EXPECT_LE(tracked - t0, 1.0);
  EXPECT_GE(tracked - t0, rig.ctl.config().mode.resume_after - 0.002);
}

TEST(InputFaults, RepeatedFaultsLatchTheSideInItsSafeStop) {
  Rig rig;
  const int elbow = rig.robot.info().joint_index("right_elbow");
  const int qd_joint = rig.robot.info().joint_index("right_shoulder_roll");
  for (int episode = 0; episode < 4; ++episode) {
    for (int k = 0; k < 800; ++k) {  // long enough to resume between episodes
      if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
      rig.cycle();
    }
    rig.cycle([&](std::vector<double>& q) { q[episode % 2 ? elbow : qd_joint] = std::numeric_limits<double>::infinity(); });
    ASSERT_TRUE(rig.all_finite());
  }
  EXPECT_EQ(rig.ctl.counters().command_faults, rig.ctl.config().mode.fault_latch) << "the latched side has no more episodes";
  for (int k = 0; k < 1000; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  EXPECT_EQ(rig.ctl.mode(0), control::SideMode::kSafeStop) << "held until re-engaged";
  rig.ctl.reengage(rig.robot.joint_positions(), rig.robot.time());
  for (int k = 0; k < 1000; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  EXPECT_EQ(rig.ctl.mode(0), control::SideMode::kTracking);
}

TEST(InputFaults, AFaultUnderTheInterlockHoldsWithinTheLimitsNeverAtZero) {
  Rig rig;
  for (int k = 0; k < 800; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  const std::vector<double> before = right_arm(rig);
  const int elbow = rig.robot.info().joint_index("right_elbow");
  rig.ctl.set_interlock(true);
  for (int k = 0; k < 300; ++k) {
    rig.cycle([&](std::vector<double>& q) { q[elbow] = std::numeric_limits<double>::quiet_NaN(); });
    ASSERT_TRUE(rig.all_finite()) << k;
  }
  EXPECT_NEAR(rig.ctl.commands()[elbow], before[kElbow], 0.05) << "held at the last command, not at 0 rad";
  EXPECT_LT(max_drift(before, right_arm(rig)), 0.05);
  EXPECT_LT(rig.ctl.counters().max_step_rad, 0.05) << "no jump of the command";
}

TEST(InputFaults, ABrokenRobotClockNeverRunsTheControlClockBackOrNaN) {
  Rig rig;
  for (int k = 0; k < 800; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  std::vector<double> q(rig.robot.joint_positions().begin(), rig.robot.joint_positions().end());
  std::vector<double> qd(rig.robot.joint_velocities().begin(), rig.robot.joint_velocities().end());
  for (double t : {std::numeric_limits<double>::quiet_NaN(), rig.robot.time() - 5.0, -std::numeric_limits<double>::infinity()}) {
    rig.ctl.step(t, q, qd, rig.robot.touch(), rig.slots, rig.tau);
    EXPECT_TRUE(rig.all_finite()) << t;
  }
  EXPECT_EQ(rig.ctl.counters().state_invalid, 3);
  EXPECT_EQ(rig.ctl.mode(0), control::SideMode::kTracking) << "three bad time stamps are not a stale input";
}

TEST(InputFaults, AFrozenOrTooDenseGloveIsNotTrustedForItsRate) {
  Rig rig(/*avoidance=*/false);
  for (int k = 0; k < 500; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  // the same time stamp again and again (a stalled glove): not fresh, the glove goes stale
  GloveSample g;
  g.t = rig.robot.time();
  g.hand.fill(0.1);
  g.hand[5] = 0.2;
  for (int k = 0; k < 800; ++k) {
    if (k % 10 == 0) rig.slots.glove[0].write(g);
    rig.cycle();
  }
  EXPECT_GE(rig.ctl.counters().glove.frozen, 70);
  EXPECT_EQ(rig.ctl.counters().glove.dropouts, 1) << "a stalled glove is a lost glove";
  // two samples 1 ns apart 0.4 rad from each other: accepted (within glove_jump) but no rate
  // of 4e8 rad/s is predicted from them
  for (int k = 0; k < 300; ++k) {
    if (k % 10 == 0) rig.operator_at(rig.robot.time(), 0.2);
    rig.cycle();
  }
  GloveSample a;
  a.t = rig.robot.time() + 0.001;
  a.hand.fill(0.1);
  a.hand[5] = 0.2;
  GloveSample b = a;
  b.t += 1e-9;
  b.hand[5] = 0.6;
  rig.slots.glove[0].write(a);
  rig.cycle();
  rig.slots.glove[0].write(b);
  rig.cycle();
  for (int k = 0; k < 40; ++k) rig.cycle();
  EXPECT_LT(rig.ctl.targets()[rig.hand_index], 0.61) << "the target is the sample, not a prediction from a 1 ns rate";
  EXPECT_TRUE(rig.all_finite());
}

}  // namespace
}  // namespace ulna
