// The teleoperation loop end to end (headless, deterministic): every scenario, avoidance,
// input faults, gain scheduling.
#include <gtest/gtest.h>

#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"
#include "teleop/teleop.hpp"
#include "ulna/recorded_robot.hpp"
#include "ulna/robot_poses.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;

json run_scenario(const std::string& name, bool avoidance = true, control::Gains gains = control::Gains::kScheduled) {
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  o.scenario = name;
  o.control.avoidance.enabled = avoidance;
  o.control.torque.gains = gains;
  return run(o);
}

void expect_safe(const json& r, const std::string& name) {
  EXPECT_EQ(r["nan_commands"], 0) << name;
  EXPECT_LT(r["max_command_step"]["rad"].get<double>(), 0.01) << name;
  EXPECT_LT(r["max_command_step"]["nm"].get<double>(), 12.0) << name;
}

TEST(Teleop, EveryScenarioRunsSafely) {
  for (const char* name : {"reach", "wave", "fast-reach", "grasp"}) {
    const json r = run_scenario(name);
    expect_safe(r, name);
    EXPECT_EQ(r["self_contacts"], 0) << name;
    EXPECT_EQ(r["safe_stops"], 0) << name;
    EXPECT_EQ(r["input"]["rejected"], 0) << name;
    EXPECT_LT(r["tracking"]["joint_rms_rad"].get<double>(), 0.05) << name;
    EXPECT_LT(r["tracking"]["wrist_pos_rms_m"].get<double>(), 0.05) << name;
    for (const char* k : {"duration_s", "cycles", "cycle_us", "tracking", "self_contacts", "min_distance", "avoidance", "input",
                          "safe_stops", "max_command_step", "nan_commands"}) {
      EXPECT_TRUE(r.contains(k)) << name << " " << k;
    }
  }
}

TEST(Teleop, ALongRunKeepsItsTimeSeriesBounded) {
  // a run of hours must not grow its report's series without bound: past series_points the
  // neighbouring points merge and the window doubles
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  o.scenario = "reach";
  o.loop = true;
  o.duration = 15.0;  // 750 windows of 20 ms
  o.series_points = 100;
  const json r = run(o);
  const auto& t = r["series"]["t"];
  EXPECT_LE(t.size(), 100u);
  EXPECT_GE(t.size(), 50u);
  EXPECT_NEAR(t.back().get<double>(), 15.0, 0.5) << "the series still covers the whole run";
  for (const auto& [k, v] : r["series"].items()) EXPECT_EQ(v.size(), t.size()) << k;
  EXPECT_EQ(r["cycles"], 15000);
  EXPECT_EQ(r["safe_stops"], 0) << "the looped session goes on without a dropout";
}

/// A Robot that forwards to another and records what crosses the seam: every state it
/// reports and every torque command it is given.
class Tap final : public Robot {
 public:
  explicit Tap(Robot& inner) : inner_(inner) { record(); }
  const RobotInfo& info() const noexcept override { return inner_.info(); }
  double time() const noexcept override { return inner_.time(); }
  std::span<const double> joint_positions() const noexcept override { return inner_.joint_positions(); }
  std::span<const double> joint_velocities() const noexcept override { return inner_.joint_velocities(); }
  std::span<const double> touch() const noexcept override { return inner_.touch(); }
  void command_torques(std::span<const double> tau) noexcept override {
    torques.emplace_back(tau.begin(), tau.end());
    inner_.command_torques(tau);
  }
  void command_positions(std::span<const double> q) noexcept override { inner_.command_positions(q); }
  void step() noexcept override {
    inner_.step();
    record();
  }
  bool render(std::string_view c, Image& out, std::string* error) override { return inner_.render(c, out, error); }
  int self_contacts() const noexcept override { return inner_.self_contacts(); }
  int table_contacts() const noexcept override { return inner_.table_contacts(); }

  std::vector<RecordedState> states;
  std::vector<std::vector<double>> torques;

 private:
  void record() {
    const auto q = inner_.joint_positions(), qd = inner_.joint_velocities(), f = inner_.touch();
    states.push_back({inner_.time(),
                      {q.begin(), q.end()},
                      {qd.begin(), qd.end()},
                      {f.begin(), f.end()},
                      inner_.self_contacts(),
                      inner_.table_contacts()});
  }
  Robot& inner_;
};

TEST(Teleop, TheLoopDrivesAnyRobotAReplayedOneGetsTheSameCommandsBitForBit) {
  // the loop through the Robot seam: first the simulated robot (watched through a tap), then
  // a robot that is only its recorded states, with no simulator. The controller sees the same
  // inputs, so every torque command must be the same, bit for bit.
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  o.scenario = "cross-arms";
  o.duration = 3.0;
  const sim::RobotContext ctx = sim::load_robot(o.model);
  const Session session = load_session(o, ctx.arms);
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  sim::SimRobot sim_robot(ro);
  sim_robot.set_joint_positions(named_pose(sim_robot.info(), "ready"));
  Tap tap(sim_robot);
  json a = run_loop(o, ctx, tap, session);
  RecordedRobot replay(ctx.info, tap.states);
  std::vector<std::vector<double>> replayed;
  json b = run_loop(o, ctx, replay, session, [&](const CycleView& v) {
    const auto tau = dynamic_cast<const RecordedRobot&>(v.robot).last_torques();
    replayed.emplace_back(tau.begin(), tau.end());
  });
  ASSERT_EQ(replayed.size(), tap.torques.size());
  ASSERT_EQ(replayed.size(), 3000u);
  long differing = 0;
  for (std::size_t k = 0; k < replayed.size(); ++k) differing += replayed[k] == tap.torques[k] ? 0 : 1;
  EXPECT_EQ(differing, 0) << "cycles whose torques differ";
  EXPECT_TRUE(replay.finished());
  for (json* r : {&a, &b}) {
    for (const char* k : {"wall_s", "cycle_us", "objects"}) r->erase(k);
    (*r)["series"].erase("cycle_us");
  }
  EXPECT_EQ(a, b) << "and so is the report, the contacts included (the recording's)";
  EXPECT_GT(a["avoidance"]["slowed_cycles"].get<long>(), 0) << "the hard paths ran";
}

TEST(Teleop, HeadlessRunsRepeatBitForBit) {
  json a = run_scenario("clap"), b = run_scenario("clap");
  for (json* r : {&a, &b}) {
    r->erase("cycle_us");
    r->erase("wall_s");
    (*r)["series"].erase("cycle_us");
  }
  EXPECT_EQ(a, b);
}

TEST(Teleop, AvoidancePreventsTheSelfContactsOfCrossArmsAndClap) {
  for (const char* name : {"cross-arms", "clap"}) {
    const json on = run_scenario(name, true), off = run_scenario(name, false);
    EXPECT_EQ(on["self_contacts"], 0) << name;
    EXPECT_GT(off["self_contacts"].get<long>(), 0) << name << ": without avoidance the robot collides";
    EXPECT_GT(on["avoidance"]["slowed_cycles"].get<long>(), 0) << name;
    // the robot never comes to rest in contact: every category stays apart
    for (const auto& [cat, d] : on["min_distance"].items()) EXPECT_GT(d.get<double>(), 0.0) << name << " " << cat;
    // outside the avoided moments it tracks the operator
    EXPECT_LT(on["tracking"]["joint_rms_free_rad"].get<double>(), 0.05) << name;
    expect_safe(on, name);
  }
}

TEST(Teleop, GlitchesAreRejectedCountedAndHandledSafely) {
  const json r = run_scenario("glitch");
  expect_safe(r, "glitch");
  const auto& in = r["input"];
  EXPECT_GE(in["invalid"].get<long>(), 2) << "the NaN sample and the non-rotation";
  // the 20 cm spike (whose elbow no arm could have: rejected as outside the workspace) and
  // the 3-sample 20 cm jump
  EXPECT_GE(in["jumps"].get<long>(), 3);
  EXPECT_GE(in["jumps"].get<long>() + in["outside_workspace"].get<long>(), 4);
  EXPECT_GE(in["frozen"].get<long>(), 10) << "200 ms of frozen samples";
  EXPECT_GE(in["stale_holds"].get<long>(), 3) << "100 ms dropout, frozen samples, 800 ms dropout";
  EXPECT_EQ(r["safe_stops"], 1) << "the 800 ms dropout";
  EXPECT_EQ(in["glove_dropouts"], 1) << "the left glove unplugged";
  EXPECT_GE(in["glove_rejected"].get<long>(), 1) << "the NaN glove sample";
  EXPECT_EQ(r["self_contacts"], 0);
}

TEST(Teleop, InertiaScheduledGainsTrackFastReachBetterThanFixedGains) {
  const json s = run_scenario("fast-reach", true, control::Gains::kScheduled);
  const json f = run_scenario("fast-reach", true, control::Gains::kFixed);
  const double ratio = s["tracking"]["joint_rms_rad"].get<double>() / f["tracking"]["joint_rms_rad"].get<double>();
  EXPECT_LE(ratio, 0.7);
  RecordProperty("rms_ratio_scheduled_over_fixed", testing::PrintToString(ratio));
  expect_safe(s, "fast-reach scheduled");
  expect_safe(f, "fast-reach fixed");
}

TEST(Teleop, SessionFilesDriveTheRobotLikeTheScenario) {
  const std::string path = testing::TempDir() + "ulna_reach_session.jsonl";
  RunOptions rec;
  rec.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  rec.scenario = "reach";
  rec.record_path = path;
  const json a = run(rec);
  RunOptions replay = rec;
  replay.record_path.clear();
  replay.session_path = path;
  replay.duration = a["duration_s"].get<double>();
  const json b = run(replay);
  EXPECT_EQ(a["input"]["samples"], b["input"]["samples"]);
  EXPECT_EQ(a["tracking"], b["tracking"]);  // JSON keeps every double exactly
}

}  // namespace
}  // namespace ulna::teleop

namespace ulna::teleop {
namespace {

TEST(Teleop, GraspLiftsTheCubeAndFeelsIt) {
  const nlohmann::json r = run_scenario("grasp");
  expect_safe(r, "grasp");
  EXPECT_GE(r["objects"]["cube"]["max_lift_m"].get<double>(), 0.08);
  EXPECT_GE(r["objects"]["cube"]["held_s"].get<double>(), 2.0);
  EXPECT_EQ(r["self_contacts"], 0);
  // the fingers that hold the cube feel it; the other hand feels nothing
  EXPECT_GT(r["feedback"]["right"]["thumb"].get<double>(), 0.0);
  EXPECT_GT(r["feedback"]["right"]["middle"].get<double>(), 0.0);
  for (const auto& [finger, f] : r["feedback"]["left"].items()) EXPECT_EQ(f.get<double>(), 0.0) << finger;
  RecordProperty("max_lift_m", testing::PrintToString(r["objects"]["cube"]["max_lift_m"].get<double>()));
}

}  // namespace
}  // namespace ulna::teleop

#include <fstream>

#include <mujoco/mujoco.h>

#include "io/session_json.hpp"
#include "ulna/robot_poses.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::teleop {
namespace {

TEST(Teleop, ALostGloveHoldsTheObjectAndOpensOnlyAfterASafeStop) {
  // The grasp scenario, but the right glove goes silent at 7.5 s (the cube held up) and the
  // right tracker at 9.0 s: hold, hold, then a safe stop at 9.5 s, and only then does the
  // hand open, slowly.
  std::array<ArmParams, 2> arms;
  arms[1].side = Side::kLeft;
  Session s = make_scenario("grasp", arms);
  std::erase_if(s.events, [](const OperatorEvent& e) {
    return e.side == 0 &&
           ((e.type == OperatorEvent::Type::kGlove && e.t > 7.5) || (e.type == OperatorEvent::Type::kTracker && e.t > 9.0));
  });
  const std::string path = testing::TempDir() + "ulna_glove_lost.jsonl";
  {
    std::ofstream f(path);
    io::write_session(f, s);
  }
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  o.session_path = path;
  o.duration = 14.0;
  int pip = -1;
  double at_loss = 0, before_stop = 0, max_rate = 0, last = 0, last_t = 0, final_value = 0;
  const nlohmann::json r = run(o, [&](const CycleView& v) {
    const Robot* robot = &v.robot;
    if (pip < 0) pip = robot->info().joint_index("right_middle_pip");
    const double c = v.controller.commands()[pip];
    if (std::abs(v.t - 7.6) < 5e-4) at_loss = c;
    if (std::abs(v.t - 9.4) < 5e-4) before_stop = c;
    if (v.t > 9.4 && last_t > 0) max_rate = std::max(max_rate, std::abs(c - last) / (v.t - last_t));
    last = c;
    last_t = v.t;
    final_value = c;
  });
  EXPECT_NEAR(before_stop, at_loss, 1e-9) << "the hand holds while the glove is lost";
  EXPECT_EQ(r["safe_stops"], 1);
  EXPECT_EQ(r["input"]["glove_dropouts"], 1);
  // it opens slowly: the target opens at 0.2 rad/s; the command's critically damped catch-up
  // exceeds a ramp's rate by about e^-2 (13.5%; 13.8% measured with the 1 ms steps)
  EXPECT_LE(max_rate, 0.2 * 1.15) << "it opens slowly";
  EXPECT_LT(final_value, before_stop - 0.3) << "and it does open";
  EXPECT_GE(r["objects"]["cube"]["held_s"].get<double>(), 2.0) << "the cube is not dropped at the glove loss";
}

// The interlock (what the control node does when it loses the geometry node) stops each arm
// along its path, as hard as the actuators allow. The reference is MuJoCo's own dynamics at
// the moment of the interlock: its mass matrix, bias and passive forces give the largest
// deceleration along the velocity direction that the effort limits permit, so v0 / that is
// about the shortest path-keeping stop the robot can make.
TEST(Teleop, TheInterlockStopsTheArmsAlongTheirPathAsFastAsTheActuatorsAllow) {
  struct Case {
    const char* scenario;
    double at;
  };
  for (const Case c : {Case{"fast-reach", 1.2}, Case{"fast-reach", 2.0}, Case{"wave", 2.0}, Case{"wave", 3.0}}) {
    RunOptions o;
    o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
    o.scenario = c.scenario;
    o.interlock_at = c.at;
    o.interlock_for = 0.3;
    o.duration = c.at + 0.5;
    std::array<std::array<int, kArmDof>, 2> arm{};
    std::array<std::array<double, kArmDof>, 2> qd0{};
    std::array<double, 2> v0{}, t_min{};
    double min_cos = 1.0, max_effort = 0.0;
    const nlohmann::json r = run(o, [&](const CycleView& v) {
      const auto* robot = dynamic_cast<const sim::SimRobot*>(&v.robot);  // run() drives the simulated robot
      ASSERT_NE(robot, nullptr);
      const mjModel* m = robot->model();
      const auto qd = robot->joint_velocities();
      if (std::abs(v.t - c.at) < 5e-4) {  // the state the interlock starts from
        arm = arm_joint_indices(robot->info());
        mjData* d = mj_copyData(nullptr, m, robot->data());
        mj_forward(m, d);
        std::vector<mjtNum> M(static_cast<std::size_t>(m->nv) * m->nv);
        mj_fullM(m, M.data(), d->qM);
        for (int s = 0; s < 2; ++s) {
          std::array<int, kArmDof> dof{};
          for (int k = 0; k < kArmDof; ++k) {
            dof[k] = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, robot->info().joints[arm[s][k]].name.c_str())];
            qd0[s][k] = qd[arm[s][k]];
            v0[s] = std::max(v0[s], std::abs(qd0[s][k]));
          }
          // tau_k = b_k - alpha (M u)_k within +-limit_k, u = qd / |qd|_inf
          double alpha = 1e9;
          for (int k = 0; k < kArmDof; ++k) {
            double mu = 0;
            for (int j = 0; j < kArmDof; ++j) mu += M[dof[k] * m->nv + dof[j]] * qd0[s][j] / v0[s];
            const double b = d->qfrc_bias[dof[k]] - d->qfrc_passive[dof[k]];
            const double lim = robot->info().joints[arm[s][k]].effort_limit;
            if (std::abs(mu) > 1e-12) alpha = std::min(alpha, std::max((b + lim) / mu, (b - lim) / mu));
          }
          t_min[s] = v0[s] / alpha;
        }
        mj_deleteData(d);
      }
      if (v.t > c.at + 5e-4 && v.controller.interlock()) {
        for (int s = 0; s < 2; ++s) {
          double dot = 0, n = 0, n0 = 0, speed = 0;
          for (int k = 0; k < kArmDof; ++k) {
            const double x = qd[arm[s][k]];
            dot += x * qd0[s][k], n += x * x, n0 += qd0[s][k] * qd0[s][k];
            speed = std::max(speed, std::abs(x));
            const auto& ji = robot->info().joints[arm[s][k]];
            max_effort = std::max(
                max_effort, std::abs(robot->data()->ctrl[mj_name2id(m, mjOBJ_ACTUATOR, ji.name.c_str())]) / ji.effort_limit);
          }
          // the direction of motion is kept while the arm is still fast
          if (speed > 0.3 * v0[s] && v0[s] > 0.5) min_cos = std::min(min_cos, dot / std::sqrt(n * n0));
        }
      }
    });
    const auto& stop = r["interlock_stops"].at(0);
    const double rest_ms = stop["after_interlock_ms"]["arms_at_rest"].get<double>();
    const double bound_ms = 1e3 * std::max(t_min[0], t_min[1]);
    std::fprintf(stderr,
                 "%s at %.1f s: %.2f rad/s, at rest after %.0f ms; MuJoCo's shortest path-keeping stop %.1f ms; "
                 "direction kept to cos %.3f; effort used %.2f\n",
                 c.scenario, c.at, std::max(v0[0], v0[1]), rest_ms, bound_ms, min_cos, max_effort);
    EXPECT_GT(std::max(v0[0], v0[1]), 3.0) << "a fast moment";
    // the derated limits (90%), easing in and out (2 ms each) and settling below 0.05 rad/s
    EXPECT_LE(rest_ms, bound_ms / 0.9 * 1.15 + 6.0) << c.scenario << " " << c.at;
    EXPECT_GT(min_cos, 0.95) << "the arm stops along its path";
    EXPECT_LE(max_effort, 0.9 + 1e-9) << "within the derated effort limits";
    EXPECT_LE(r["max_command_step"]["nm"].get<double>(), 0.9 * 40.0 * 0.001 / 0.002 + 1e-9) << "bumpless";
    EXPECT_EQ(r["self_contacts"], 0);
  }
}

// Speed limited by stopping (what ulna node control does, since it can lose its geometry
// node): with a 20 ms budget of which 5 ms go to noticing the loss, an interlock at any
// moment of the fastest scenario stops the arms within the remaining 15 ms; motions slow
// enough anyway are not changed at all.
TEST(Teleop, SpeedLimitedByStoppingLetsTheInterlockStopTheArmsInTime) {
  for (double at : {1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 3.5}) {
    RunOptions o;
    o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
    o.scenario = "fast-reach";
    o.control.interlock.stop_within = 0.02;
    o.control.interlock.stop_detection = 0.005;
    o.interlock_at = at;
    o.interlock_for = 0.2;
    o.duration = at + 0.3;
    const json r = run(o);
    const auto& stop = r["interlock_stops"].at(0);
    const double rest_ms = stop["after_interlock_ms"]["arms_at_rest"].get<double>();
    std::fprintf(stderr, "fast-reach, speed limited by stopping, interlock at %.1f s: %.2f rad/s, at rest after %.0f ms\n", at,
                 stop["arm_speed_at_interlock_rad_s"].get<double>(), rest_ms);
    EXPECT_LE(rest_ms, 15.0) << at;
    EXPECT_EQ(r["self_contacts"], 0);
  }
  // cross-arms never moves fast enough for the limit to act: the same run, bit for bit
  RunOptions plain;
  plain.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  plain.scenario = "cross-arms";
  RunOptions limited = plain;
  limited.control.interlock.stop_within = 0.02;
  limited.control.interlock.stop_detection = 0.005;
  json a = run(plain), b = run(limited);
  for (const char* timing : {"wall_s", "cycle_us", "series"}) a.erase(timing), b.erase(timing);  // compute time
  EXPECT_EQ(a, b);
}

// Arm against body: the operator's arms hang (the robot's forearms come down from the ready
// posture onto the table in front of it) and both forearms move 4 cm toward the midline in
// half a second. The forearm, pressed along the table, used to reach the torso (724 contact
// steps, avoidance never stopping: it saw only the commands, which stayed clear while the
// measured arm was pushed in); the arm against the body is now a guarded pair (docs/geometry.md).
TEST(Teleop, AnArmPushedTowardTheBodyIsStoppedBeforeTheTorso) {
  const std::string path = testing::TempDir() + "ulna_toward_body.jsonl";
  {
    std::ofstream f(path);
    for (int k = 0; k <= 250; ++k) {
      const double t = 0.01 * k, a = std::clamp((t - 0.5) / 0.5, 0.0, 1.0);
      for (const char* side : {"right", "left"}) {
        const double y = (std::string(side) == "left" ? -0.04 : 0.04) * a;  // toward the midline
        f << "{\"side\":\"" << side << "\",\"t\":" << t << ",\"tracker\":{\"R\":[[1,0,0],[0,1,0],[0,0,1]],\"p\":[0," << y
          << ",-0.55]}}\n";
        f << "{\"side\":\"" << side << "\",\"t\":" << t
          << ",\"glove\":{\"hand\":[0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0],\"wrist_pitch\":0,\"wrist_yaw\":0}}\n";
      }
    }
  }
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  o.session_path = path;
  const json r = run(o);
  EXPECT_EQ(r["self_contacts"], 0);
  EXPECT_GT(r["min_distance"]["body"].get<double>(), 0.0);
  // 4 cm keeps the forearm outside its 1 cm limit from the torso, so avoidance need not act
  // here; the far and fast crossings that make it act are tests/control/test_avoidance.cpp's
  expect_safe(r, "toward the body");
}

// Pairs close by construction slow nothing in free motion: G1's upper arms hang 3-4 cm beside
// its torso, and every approach within 5 cm slowed its grasp (13 752 side-cycles); measured
// against their rest distance they slow only what comes closer than at rest.
TEST(Teleop, PairsCloseAtRestDoNotSlowFreeMotion) {
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/unitree_g1/scene.xml";
  o.scenario = "grasp";
  const json r = run(o);
  EXPECT_EQ(r["avoidance"]["slowed_cycles"], 0);
  EXPECT_EQ(r["self_contacts"], 0);
  EXPECT_GT(r["objects"]["cube"]["max_lift_m"].get<double>(), 0.05);
}

}  // namespace
}  // namespace ulna::teleop
