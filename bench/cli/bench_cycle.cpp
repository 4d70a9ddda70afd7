// `ulna bench cycle`: the whole control cycle against the same cycle built from KDL and FCL.
#include <cstdio>
#include <functional>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "bench_util.hpp"
#include "cli_bench.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/mujoco_model.hpp"
#include "sim/robot_context.hpp"
#include "teleop/teleop.hpp"
#ifdef ULNA_HAVE_FCL
#include "peers/fcl_pairs.hpp"
#endif
#ifdef ULNA_HAVE_KDL
#include "peers/kdl_arm.hpp"
#endif

namespace ulna::bench {
namespace {

using cli::Clock;
using cli::ns_between;
using cli::quantile;

}  // namespace

int run_bench_cycle(const CycleBenchOptions& b) {
  teleop::RunOptions o;
  o.model = b.model;
  o.scenario = b.scenario;
  const sim::RobotContext ctx = sim::load_robot(o.model);
  const geometry::GeometryModel& geo = ctx.geometry;
  const std::array<ArmParams, 2>& arms = ctx.arms;
  std::vector<double> peer_us, ik_us, fcl_us, mass_us;
  std::function<void(const teleop::CycleView&)> observer;
#if defined(ULNA_HAVE_FCL) && defined(ULNA_HAVE_KDL)
  // The same cycle built from peers, on the same inputs each cycle: KDL's LMA for each arm's
  // IK (warm-started from its previous solution), brute-force FCL over every pair at the
  // commanded configuration, KDL's JntToMass for each arm.
  std::array<std::unique_ptr<peers::KdlArm>, 2> kdl_ik = {std::make_unique<peers::KdlArm>(arms[0]),
                                                          std::make_unique<peers::KdlArm>(arms[1])};
  peers::FclPairs fcl(geo);
  geometry::GeometryData data0 = geometry::make_data(geo);
  geometry::forward_kinematics(geo, data0, ctx.config0);
  std::array<std::unique_ptr<peers::KdlArmDynamics>, 2> kdl_dyn = {peers::KdlArmDynamics::from_geometry(geo, data0, Side::kRight),
                                                                   peers::KdlArmDynamics::from_geometry(geo, data0, Side::kLeft)};
  std::array<ArmAngles, 2> warm{};
  std::vector<geometry::DistanceResult> brute;
  double sink = 0;
  observer = [&](const teleop::CycleView& v) {
    const auto t0 = Clock::now();
    for (int s = 0; s < 2; ++s) {
      if (!v.controller.has_tracker(s)) continue;
      ArmAngles q{};
      kdl_ik[s]->ik(peers::KdlArm::Solver::kLma, v.controller.tracker_pose(s), warm[s], q);
      warm[s] = q;
    }
    const auto t1 = Clock::now();
    sink += fcl.all_pairs(v.controller.predicted(), brute);
    const auto t2 = Clock::now();
    for (int s = 0; s < 2; ++s) sink += kdl_dyn[s]->mass(warm[s])(0, 0);
    const auto t3 = Clock::now();
    ik_us.push_back(ns_between(t0, t1) * 1e-3);
    fcl_us.push_back(ns_between(t1, t2) * 1e-3);
    mass_us.push_back(ns_between(t2, t3) * 1e-3);
    peer_us.push_back(ns_between(t0, t3) * 1e-3);
  };
#endif
  if (!b.json)
    std::fprintf(stderr, "ulna bench cycle: running \"%s\" headless with the peer cycle alongside...\n", b.scenario.c_str());
  const nlohmann::json r = teleop::run(o, observer);
  nlohmann::json out{{"scenario", b.scenario},
                     {"cycles", r["cycles"]},
                     {"cycle_us_median", r["cycle_us"]["median"]},
                     {"cycle_us_p99", r["cycle_us"]["p99"]},
                     {"cycle_us_max", r["cycle_us"]["max"]}};
  if (!peer_us.empty()) {
    out["peer_cycle_us_median"] = quantile(peer_us, 0.5);
    out["peer_cycle_us_p99"] = quantile(peer_us, 0.99);
    out["peer_ik_us_median"] = quantile(ik_us, 0.5);
    out["peer_fcl_us_median"] = quantile(fcl_us, 0.5);
    out["peer_mass_us_median"] = quantile(mass_us, 0.5);
    out["ratio_peer"] = out["peer_cycle_us_median"].get<double>() / out["cycle_us_median"].get<double>();
  }
  if (!b.episode.empty()) {
    // the same run again, recording an episode (the hand-off is inside the cycle's timing; the
    // headless run waits for the writer outside it); the peers are not run alongside this time
    teleop::RunOptions oe = o;
    oe.episode.path = b.episode;
    if (!b.json) std::fprintf(stderr, "ulna bench cycle: again, recording the episode %s...\n", b.episode.c_str());
    const nlohmann::json plain = teleop::run(o);
    const nlohmann::json rec = teleop::run(oe);
    out["plain_cycle_us_median"] = plain["cycle_us"]["median"];
    out["episode_cycle_us_median"] = rec["cycle_us"]["median"];
    out["episode_cycle_us_p99"] = rec["cycle_us"]["p99"];
    out["episode_cost_us_median"] = rec["cycle_us"]["median"].get<double>() - plain["cycle_us"]["median"].get<double>();
    out["episode_dropped_steps"] = rec["episode"]["dropped_steps"];
    out["episode_steps"] = rec["episode"]["steps"];
  }
  if (b.json) {
    std::cout << out.dump() << std::endl;
  } else {
    std::printf(
        "Control cycle (both arms and hands: validate, filter, IK, limits, interference prediction,\n"
        "mass properties, torques), scenario %s, %ld cycles:\n",
        b.scenario.c_str(), r["cycles"].get<long>());
    std::printf("  ulna:  median %.1f us, p99 %.1f us, max %.1f us\n", out["cycle_us_median"].get<double>(),
                out["cycle_us_p99"].get<double>(), out["cycle_us_max"].get<double>());
    if (out.contains("peer_cycle_us_median")) {
      std::printf("  peers: median %.1f us, p99 %.1f us (KDL LMA IK %.1f + brute-force FCL %.1f + KDL JntToMass %.1f)\n",
                  out["peer_cycle_us_median"].get<double>(), out["peer_cycle_us_p99"].get<double>(),
                  out["peer_ik_us_median"].get<double>(), out["peer_fcl_us_median"].get<double>(),
                  out["peer_mass_us_median"].get<double>());
      std::printf("  ratio peers / ulna (median): %.1fx\n", out["ratio_peer"].get<double>());
    }
    if (out.contains("episode_cycle_us_median")) {
      std::printf("  recording an episode: median %.2f us vs %.2f us without (%+.2f us), p99 %.1f us; %ld steps, %ld dropped\n",
                  out["episode_cycle_us_median"].get<double>(), out["plain_cycle_us_median"].get<double>(),
                  out["episode_cost_us_median"].get<double>(), out["episode_cycle_us_p99"].get<double>(),
                  out["episode_steps"].get<long>(), out["episode_dropped_steps"].get<long>());
    }
  }
  return 0;
}

}  // namespace ulna::bench
