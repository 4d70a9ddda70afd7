// The teleoperation loop end to end (headless, deterministic): every scenario, avoidance,
// input faults, gain scheduling.
#include <gtest/gtest.h>

#include "teleop/teleop.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;

json run_scenario(const std::string& name, bool avoidance = true, control::Gains gains = control::Gains::kScheduled) {
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  o.scenario = name;
  o.control.avoidance = avoidance;
  o.control.gains = gains;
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
    for (const char* k : {"duration_s", "cycles", "cycle_us", "tracking", "self_contacts", "min_distance", "avoidance",
                          "input", "safe_stops", "max_command_step", "nan_commands"}) {
      EXPECT_TRUE(r.contains(k)) << name << " " << k;
    }
  }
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

#include "io/session_json.hpp"
#include "ulna/sim/sim_robot.hpp"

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
    return e.side == 0 && ((e.type == OperatorEvent::Type::kGlove && e.t > 7.5) ||
                           (e.type == OperatorEvent::Type::kTracker && e.t > 9.0));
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
    const auto* robot = static_cast<const sim::SimRobot*>(v.robot);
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

}  // namespace
}  // namespace ulna::teleop
