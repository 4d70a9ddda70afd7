// Avoidance against the robot itself (docs/geometry.md, "Pair decisions"): pairs close by
// construction slow nothing in free motion, and an arm driven fast and far into the torso is
// held off it (with and without the table under the forearms), tracking again afterwards.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>

#include "sim/robot_context.hpp"
#include "teleop/teleop.hpp"
#include "ulna/geometry/pair_rules.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;
namespace geo = ulna::geometry;

const std::string kModels = ULNA_MODEL_DIR;
const std::string kTestData = ULNA_TEST_DATA_DIR;

/// The most a point of the robot moves in one control cycle at the shaping's velocity limit
/// (6 rad/s for 1 ms, summed over the five arm joints' levers of at most 0.6 m) [m]: a seed
/// pair measured this far beyond d_slow may have been inside it when the cycle's scale was
/// decided.
constexpr double kOneCycleReach = 5 * 6.0 * 0.001 * 0.6;

struct FreeMotion {
  long cycles = 0, free_cycles = 0, slowed_free_cycles = 0, guarded_free_cycles = 0;
  double worst_scale = 1.0;
};

/// Runs `o` and counts the cycles in which no seed pair (arm-arm, an arm vs the other hand,
/// hand-hand) has been within d_slow for the scale's release time, and of those the ones in
/// which either side's avoidance scale is below 1, and those in which avoidance changed a
/// command otherwise (a guarded pair's projection: the controller's slowed or stopped cycles).
FreeMotion free_motion_scales(const RunOptions& o) {
  const sim::RobotContext ctx = sim::load_robot(o.model);
  const geo::GeometryModel& G = ctx.geometry;
  const control::AvoidanceConfig ac = o.control.avoidance;
  const long release_cycles = static_cast<long>(std::ceil(ac.release_time / o.control.period)) + 2;
  FreeMotion f;
  long last_near = -1000000, acted_before = 0;
  run(o, [&](const CycleView& v) {
    const long acted = v.controller.counters().slowed_cycles + v.controller.counters().stopped_cycles;
    const geo::GeometryData& d = v.controller.predicted();
    for (std::size_t p = 0; p < G.pairs.size(); ++p) {
      if (geo::is_seed_pair(G, G.pairs[p]) && d.pairs[p].exact && d.pairs[p].distance < ac.d_slow + kOneCycleReach) {
        last_near = f.cycles;
      }
    }
    if (f.cycles - last_near > release_cycles) {
      ++f.free_cycles;
      const double s = std::min(v.controller.avoidance_scale(0), v.controller.avoidance_scale(1));
      if (s < 1.0) ++f.slowed_free_cycles, f.worst_scale = std::min(f.worst_scale, s);
      if (s >= 1.0 && acted > acted_before) ++f.guarded_free_cycles;
    }
    acted_before = acted;
    ++f.cycles;
  });
  return f;
}

/// A reach with the glove's wrist and thumb moving: the hand flexes toward its own forearm
/// while both arms reach forward and down to the table and back (4 s).
std::string write_reach_with_thumb(const std::string& name) {
  const std::string path = testing::TempDir() + name;
  std::ofstream f(path);
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.01 * k, a = 0.5 - 0.5 * std::cos(std::numbers::pi * std::clamp(t / 2.0, 0.0, 1.0) * 2.0);
    for (const char* side : {"right", "left"}) {
      f << "{\"side\":\"" << side << "\",\"t\":" << t << ",\"tracker\":{\"R\":[[1,0,0],[0,1,0],[0,0,1]],\"p\":[" << 0.25 * a
        << ",0," << -0.55 + 0.2 * a << "]}}\n";
      f << "{\"side\":\"" << side << "\",\"t\":" << t << ",\"glove\":{\"hand\":[" << a << "," << a << "," << a << "," << a;
      for (int j = 4; j < 20; ++j) f << "," << 0.5 * a;
      f << "],\"wrist_pitch\":" << 0.8 * a << ",\"wrist_yaw\":" << 0.3 * a << "}}\n";
    }
  }
  return path;
}

TEST(Avoidance, PairsCloseByConstructionDoNotSlowFreeMotion) {
  // ulna's thumb sits 39.5 mm from its own forearm in free motion (every reach was scaled to
  // 0.74); G1's upper arms hang 26-34 mm beside its torso
  for (const char* model : {"/scene.xml", "/unitree_g1/scene.xml"}) {
    for (const char* scenario : {"reach", "cross-arms", ""}) {
      RunOptions o;
      o.model = kModels + model;
      o.scenario = scenario;
      if (o.scenario.empty()) o.session_path = write_reach_with_thumb("ulna_reach_thumb.jsonl");
      const FreeMotion f = free_motion_scales(o);
      const std::string what = std::string(model) + " " + (*scenario ? scenario : "reach with the wrist and thumb");
      EXPECT_GT(f.free_cycles, f.cycles / 4) << what << ": the run has free motion to judge";
      EXPECT_EQ(f.slowed_free_cycles, 0) << what << ": scaled to " << f.worst_scale << " with no seed pair near";
      // nor does a guarded pair act in the scenarios' free motion; in the wrist-and-thumb reach
      // the hand really flexes toward its own forearm, and its guard may
      if (*scenario) {
        EXPECT_EQ(f.guarded_free_cycles, 0) << what << ": a guarded pair's projection in free motion";
      }
      std::fprintf(stderr, "%s: %ld of %ld cycles free of seed pairs; the guard acted in %ld of them\n", what.c_str(),
                   f.free_cycles, f.cycles, f.guarded_free_cycles);
    }
  }
}

/// Both forearm trackers, `x` ahead of the shoulder and `z` below it [m], sweep `distance` [m]
/// toward and across the midline in `sweep` [s] from 0.5 s, hold there, and sweep back from
/// 2.5 s; the session ends at 4 s.
std::string write_inward_crossing(const std::string& name, double distance, double sweep, double x, double z) {
  const std::string path = testing::TempDir() + name;
  std::ofstream f(path);
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.01 * k;
    const double a = t < 2.5 ? std::clamp((t - 0.5) / sweep, 0.0, 1.0) : std::clamp(1.0 - (t - 2.5) / sweep, 0.0, 1.0);
    for (const char* side : {"right", "left"}) {
      const double y = (std::string(side) == "right" ? distance : -distance) * a;
      f << "{\"side\":\"" << side << "\",\"t\":" << t << ",\"tracker\":{\"R\":[[1,0,0],[0,1,0],[0,0,1]],\"p\":[" << x << "," << y
        << "," << z << "]}}\n";
      f << "{\"side\":\"" << side << "\",\"t\":" << t
        << ",\"glove\":{\"hand\":[0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0],\"wrist_pitch\":0,\"wrist_yaw\":0}}\n";
    }
  }
  return path;
}

TEST(Avoidance, FastFarInwardCrossingsNeverTouchTheTorso) {
  // the forearms driven fast and far across the body (the table under them or not): the
  // step is projected off the torso and retreats where the measured arm is pushed inside its
  // limit; once the target leaves the body the arm follows it back
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> distance(0.1, 0.22), sweep(0.15, 0.6), height(-0.6, -0.5);
  for (int k = 0; k < 6; ++k) {
    const double d = distance(rng), s = sweep(rng), z = height(rng);
    RunOptions o;
    o.model = k % 2 == 0 ? kModels + "/scene.xml" : kTestData + "/scene_no_table.xml";
    o.session_path = write_inward_crossing("ulna_inward.jsonl", d, s, 0.0, z);
    const json r = run(o);
    const std::string what = o.model + ": " + std::to_string(d) + " m in " + std::to_string(s) + " s at z " + std::to_string(z);
    EXPECT_EQ(r["self_contacts"], 0) << what;
    EXPECT_GT(r["avoidance"]["slowed_cycles"].get<long>() + r["avoidance"]["stopped_cycles"].get<long>(), 0)
        << what << ": avoidance acted";
    EXPECT_EQ(r["nan_commands"], 0) << what;
    EXPECT_LT(r["max_command_step"]["rad"].get<double>(), 0.01) << what;
    EXPECT_LT(r["max_command_step"]["nm"].get<double>(), 12.0) << what;
    EXPECT_EQ(r["input"]["rejected"], 0) << what << ": every sample inside the workspace";
    // once the target has left the body the arms follow it again: the last 20 ms window's
    // joint error (the commanded target against the measured joints) as small as in free
    // tracking (EveryScenarioRunsSafely's bound)
    EXPECT_LT(r["series"]["joint_error_rad"].back().get<double>(), 0.05) << what << ": tracking at the end [rad]";
  }
}

TEST(Avoidance, InwardCrossingsAheadOfTheShoulderOverTheTableNeverTouchTheTorso) {
  // the forearms held ahead of the shoulder, their hands reaching under the table's top: the
  // table pushes a forearm in faster than the command retreats unless the retreat starts as
  // far out as the measured arm closes in within guard_time (these arms may stay caught under
  // the table, as with avoidance off: no tracking asked of them here)
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> distance(0.1, 0.22), sweep(0.15, 0.6), height(-0.6, -0.5), ahead(0.03, 0.08);
  for (int k = 0; k < 6; ++k) {
    const double d = distance(rng), s = sweep(rng), z = height(rng), x = ahead(rng);
    RunOptions o;
    o.model = kModels + "/scene.xml";
    o.session_path = write_inward_crossing("ulna_inward_ahead.jsonl", d, s, x, z);
    const json r = run(o);
    const std::string what =
        std::to_string(d) + " m in " + std::to_string(s) + " s at x " + std::to_string(x) + ", z " + std::to_string(z);
    EXPECT_EQ(r["self_contacts"], 0) << what;
    EXPECT_GT(r["table_contacts"].get<long>(), 0) << what << ": the table under the forearms";
    EXPECT_EQ(r["nan_commands"], 0) << what;
    EXPECT_LT(r["max_command_step"]["rad"].get<double>(), 0.01) << what;
    EXPECT_LT(r["max_command_step"]["nm"].get<double>(), 12.0) << what;
  }
}

TEST(Avoidance, EveryBundledRobotHasItsPairsDecided) {
  // per pair from the model: the seed's pairs scaled; the robot against itself guarded where
  // it can touch (with a limit below its rest distance), excluded where it cannot
  for (const char* model : {"/scene.xml", "/unitree_g1/scene.xml", "/unitree_h1/scene.xml"}) {
    const sim::RobotContext ctx = sim::load_robot(kModels + model);
    const geo::GeometryModel& G = ctx.geometry;
    control::Avoidance av(G, -1, {});
    const auto& dec = av.decisions();
    ASSERT_EQ(dec.size(), G.pairs.size()) << model;
    int guarded = 0;
    for (std::size_t p = 0; p < G.pairs.size(); ++p) {
      const bool seed = geo::is_seed_pair(G, G.pairs[p]);
      EXPECT_EQ(dec[p].rule == geo::PairRule::kScaled, seed) << model << " pair " << p;
      if (dec[p].rule == geo::PairRule::kGuarded) {
        ++guarded;
        // one the other's ancestor: it touches over the joints between; else both move freely
        if (dec[p].joints_between > 0) {
          EXPECT_LE(dec[p].min_over_joints, 1e-3) << model << " pair " << p << ": it can touch";
        }
        EXPECT_LT(dec[p].limit, dec[p].rest_distance) << model << " pair " << p << ": free at rest";
      }
      if (dec[p].reason == geo::PairReason::kCannotTouch) {  // apart over the joints between, sampled
        EXPECT_GT(dec[p].joints_between, 0) << model << " pair " << p;
        EXPECT_GT(dec[p].min_over_joints, 1e-3) << model << " pair " << p;
      }
    }
    EXPECT_GT(guarded, 0) << model << ": the arms can reach the torso";
  }
}

}  // namespace
}  // namespace ulna::teleop
