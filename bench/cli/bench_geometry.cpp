// `ulna bench geometry`: the geometric simulator against brute-force FCL, KDL and MuJoCo.
#include <cstdio>
#include <iostream>
#include <random>

#include <nlohmann/json.hpp>

#include "bench_util.hpp"
#include "cli_bench.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/mujoco_model.hpp"
#include "sim/robot_context.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#ifdef ULNA_HAVE_FCL
#include "peers/fcl_pairs.hpp"
#endif
#ifdef ULNA_HAVE_KDL
#include "peers/kdl_arm.hpp"
#endif

namespace ulna::bench {
namespace {

using nlohmann::json;
namespace geo = ulna::geometry;
using cli::Clock;
using cli::do_not_optimize;
using cli::ns_between;
using cli::quantile;

}  // namespace

int run_bench_geometry(const GeometryBenchOptions& o) {
  const sim::RobotContext ctx = sim::load_robot(o.model);
  const mjModel* m = ctx.model.get();
  const geo::GeometryModel& model = ctx.geometry;
  geo::GeometryData data = geo::make_data(model);
  auto say = [&](const char* s) {
    if (!o.json) std::fprintf(stderr, "ulna bench geometry: %s\n", s);
  };
  // Configurations: half uniform within the joint limits, half near the "ready" posture.
  std::mt19937_64 rng(11);
  const int nconf = 512;
  std::vector<std::vector<double>> confs(nconf, ctx.config0);
  for (int c = 0; c < nconf; ++c) {
    for (const auto& jt : model.joints) {
      const int mj = mj_name2id(m, mjOBJ_JOINT, jt.name.c_str());
      const double lo = m->jnt_range[2 * mj], hi = m->jnt_range[2 * mj + 1];
      std::uniform_real_distribution<double> u(lo, hi);
      confs[c][jt.qpos] = (c % 2 == 0) ? u(rng) : std::clamp(0.5 * (lo + hi) + 0.15 * (u(rng) - 0.5 * (lo + hi)), lo, hi);
    }
  }
  const geo::InterferenceOptions opt;
  say("ulna: pose + interference (all pairs, exact minima) + mass properties of both arms...");
  std::vector<double> query, inter, mass;
  long evaluations = 0;
  double sink = 0;
  for (int i = 0; i < o.queries; ++i) {
    const auto& q = confs[i % nconf];
    const auto t0 = Clock::now();
    geo::forward_kinematics(model, data, q);
    const auto t1 = Clock::now();
    geo::check_interference(model, data, opt);
    const auto t2 = Clock::now();
    const auto r = geo::arm_mass_properties(model, data, Side::kRight);
    const auto l = geo::arm_mass_properties(model, data, Side::kLeft);
    const auto t3 = Clock::now();
    do_not_optimize(r.M(0, 0) + l.M(0, 0));
    sink += data.min_distance[0];
    evaluations += data.exact_evaluations;
    query.push_back(ns_between(t0, t3) * 1e-3);
    inter.push_back(ns_between(t1, t2) * 1e-3);
    mass.push_back(ns_between(t2, t3) * 1e-3);
  }
  json out{{"query_us_median", quantile(query, 0.5)},
           {"query_us_p99", quantile(query, 0.99)},
           {"query_us_max", quantile(query, 1.0)},
           {"interference_us_median", quantile(inter, 0.5)},
           {"mass_both_arms_us_median", quantile(mass, 0.5)},
           {"pairs_checked", model.pairs.size()},
           {"exact_evaluations_mean", static_cast<double>(evaluations) / o.queries},
           {"queries", o.queries}};

#ifdef ULNA_HAVE_FCL
  say("FCL: pose + every pair, brute force...");
  peers::FclPairs fcl(model);
  std::vector<geo::DistanceResult> fres;
  std::vector<double> fcl_us;
  const int fq = std::max(200, o.queries / 20);
  for (int i = 0; i < fq; ++i) {
    const auto& q = confs[i % nconf];
    const auto t0 = Clock::now();
    geo::forward_kinematics(model, data, q);
    sink += fcl.all_pairs(data, fres);
    fcl_us.push_back(ns_between(t0, Clock::now()) * 1e-3);
  }
  out["fcl_bruteforce_us_median"] = quantile(fcl_us, 0.5);
  out["ratio_fcl"] = out["fcl_bruteforce_us_median"].get<double>() / out["query_us_median"].get<double>();
#endif

  say("MuJoCo: mj_kinematics + mj_comPos + mj_crb on a private mjData...");
  sim::DataPtr d(mj_makeData(m));
  std::vector<double> mj_us;
  for (int i = 0; i < o.queries / 4; ++i) {
    const auto& q = confs[i % nconf];
    std::copy(q.begin(), q.end(), d->qpos);
    const auto t0 = Clock::now();
    mj_kinematics(m, d.get());
    mj_comPos(m, d.get());
    mj_crb(m, d.get());
    mj_us.push_back(ns_between(t0, Clock::now()) * 1e-3);
    sink += d->qM[0];
  }
  out["mujoco_crb_us_median"] = quantile(mj_us, 0.5);

#ifdef ULNA_HAVE_KDL
  say("KDL: ChainDynParam::JntToMass on the arm chain...");
  {
    geo::forward_kinematics(model, data, ctx.config0);
    const auto dyn = peers::KdlArmDynamics::from_geometry(model, data, Side::kRight);
    std::vector<double> kdl_us;
    for (int i = 0; i < o.queries / 4; ++i) {
      const auto& q = confs[i % nconf];
      ArmAngles a{};
      for (int k = 0; k < kArmDof; ++k) a[k] = q[model.joints[model.arms[0].joints[k]].qpos];
      const auto t0 = Clock::now();
      const auto M = dyn->mass(a);
      kdl_us.push_back(ns_between(t0, Clock::now()) * 1e-3);
      sink += M(0, 0);
    }
    out["kdl_jnttomass_us_median"] = quantile(kdl_us, 0.5);
  }
#endif
  do_not_optimize(sink);

  if (o.json) {
    std::cout << out.dump() << std::endl;
  } else {
    std::printf("Geometric simulator, %s: %zu geoms, %zu pairs\n", model.bodies.front().name.c_str(), model.geoms.size(),
                model.pairs.size());
    std::printf("  full query (pose + interference + mass properties of both arms): median %.2f us, p99 %.2f us\n",
                out["query_us_median"].get<double>(), out["query_us_p99"].get<double>());
    std::printf("    interference %.2f us (%.1f exact pair distances per query), mass properties %.2f us\n",
                out["interference_us_median"].get<double>(), out["exact_evaluations_mean"].get<double>(),
                out["mass_both_arms_us_median"].get<double>());
    if (out.contains("fcl_bruteforce_us_median")) {
      std::printf("  FCL brute force, pose + all %zu pairs: median %.1f us  (ratio %.1fx)\n", model.pairs.size(),
                  out["fcl_bruteforce_us_median"].get<double>(), out["ratio_fcl"].get<double>());
    }
    std::printf("  MuJoCo mj_kinematics + mj_comPos + mj_crb (whole model, nv = %d): median %.2f us\n", m->nv,
                out["mujoco_crb_us_median"].get<double>());
    if (out.contains("kdl_jnttomass_us_median")) {
      std::printf("  KDL ChainDynParam::JntToMass, one arm: median %.2f us\n", out["kdl_jnttomass_us_median"].get<double>());
    }
  }
  return 0;
}

}  // namespace ulna::bench
