// `ulna bench ik --model M`: the elbow-first IK of a robot's arm chains against KDL's LMA on
// the same chains, in one run (docs/arm_chains.md).
#include <cstdio>
#include <iostream>
#include <random>

#include <nlohmann/json.hpp>

#include "bench_util.hpp"
#include "cli_bench.hpp"
#include "sim/arm_chain_mujoco.hpp"
#include "sim/mujoco_model.hpp"
#include "ulna/arm_chain.hpp"
#ifdef ULNA_HAVE_KDL
#include "peers/kdl_arm.hpp"
#endif

namespace ulna::bench {
namespace {

using cli::Clock;
using cli::do_not_optimize;
using cli::ns_between;
using cli::quantile;
using cli::timer_overhead_ns;
using nlohmann::json;

/// The pose that counts as reproduced: the whole tracker pose for chains of 5 or more joints,
/// the elbow point and the forearm's direction for 4-joint chains [1e-9 m, 1e-9 rad].
bool reproduced(const ArmChain& c, const Pose& want, const Pose& got, double tol) {
  const Eigen::Vector3d ew = want.R * c.p_TE + want.p, eg = got.R * c.p_TE + got.p;
  const Eigen::Vector3d fw = want.R * c.f_T, fg = got.R * c.f_T;
  bool ok = (ew - eg).norm() <= tol && std::atan2(fw.cross(fg).norm(), fw.dot(fg)) <= tol;
  if (c.size() >= 5) ok = ok && (want.p - got.p).norm() <= tol && rotation_distance(want.R, got.R) <= tol;
  return ok;
}

json bench_chain(const ArmChain& c, const ChainIkBenchOptions& o, std::uint64_t seed, double overhead) {
  std::mt19937_64 rng(seed);
  constexpr std::size_t kPoses = 4096;
  std::vector<Pose> poses(kPoses);
  for (auto& X : poses) {
    ChainAngles q{};
    for (int i = 0; i < c.size(); ++i) {
      q[i] = std::uniform_real_distribution<double>(c.joints[static_cast<std::size_t>(i)].lower,
                                                    c.joints[static_cast<std::size_t>(i)].upper)(rng);
    }
    X = chain_fk(c, q).X_WT;
  }
  ChainIkSolver ik(c);
  std::vector<double> ns(static_cast<std::size_t>(o.solves));
  long ok = 0;
  for (long i = 0; i < o.solves; ++i) {
    const Pose& X = poses[static_cast<std::size_t>(i) % kPoses];
    const auto t0 = Clock::now();
    const ChainIkResult r = ik.solve(X);
    do_not_optimize(r.q);
    ns[static_cast<std::size_t>(i)] = std::max(0.0, ns_between(t0, Clock::now()) - overhead);
    if (i < static_cast<long>(kPoses) && reproduced(c, X, chain_fk(c, r.q).X_WT, 1e-9)) ++ok;
  }
  // tracking: a smooth path through the workspace at 1 kHz (the previous solution is near)
  std::vector<double> track_ns;
  {
    ChainAngles q0{}, q1{};
    for (int i = 0; i < c.size(); ++i) {
      const auto& j = c.joints[static_cast<std::size_t>(i)];
      q0[i] = j.lower + 0.3 * (j.upper - j.lower);
      q1[i] = j.lower + 0.7 * (j.upper - j.lower);
    }
    ChainIkSolver tracker(c);
    tracker.reset(q0);
    for (int k = 0; k <= 2000; ++k) {
      const double s = 0.5 - 0.5 * std::cos(3.141592653589793 * k / 2000.0);
      ChainAngles q{};
      for (int i = 0; i < c.size(); ++i) q[i] = q0[i] + s * (q1[i] - q0[i]);
      const Pose X = chain_fk(c, q).X_WT;
      const auto t0 = Clock::now();
      const ChainIkResult r = tracker.solve(X);
      do_not_optimize(r.q);
      track_ns.push_back(std::max(0.0, ns_between(t0, Clock::now()) - overhead));
    }
  }
  json out{{"class", std::string(to_string(c.cls))},
           {"joints", c.size()},
           {"ulna_ns_median", quantile(ns, 0.5)},
           {"ulna_ns_p99", quantile(ns, 0.99)},
           {"success", static_cast<double>(ok) / static_cast<double>(std::min<long>(o.solves, kPoses))},
           {"ulna_tracking_ns_median", quantile(track_ns, 0.5)}};
#ifdef ULNA_HAVE_KDL
  peers::KdlChain kdl(c);
  std::vector<double> kns;
  long kok = 0;
  ChainAngles q_init = zero_configuration(c);
  for (int i = 0; i < c.size(); ++i) {
    const auto& j = c.joints[static_cast<std::size_t>(i)];
    q_init[i] = std::clamp(j.q0, j.lower, j.upper) * 0.5 + 0.25 * (j.lower + j.upper);  // a nominal pose inside the limits
  }
  for (long i = 0; i < o.kdl_solves; ++i) {
    const Pose& X = poses[static_cast<std::size_t>(i) % kPoses];
    ChainAngles q{};
    const auto t0 = Clock::now();
    kdl.ik_lma(X, q_init, q);
    kns.push_back(std::max(0.0, ns_between(t0, Clock::now()) - overhead));
    if (reproduced(c, X, chain_fk(c, q).X_WT, 1e-6)) ++kok;
  }
  out["kdl_lma_ns_median"] = quantile(kns, 0.5);
  out["kdl_lma_ns_p99"] = quantile(kns, 0.99);
  out["kdl_lma_success"] = static_cast<double>(kok) / static_cast<double>(o.kdl_solves);
  out["ratio_lma"] = out["kdl_lma_ns_median"].get<double>() / out["ulna_ns_median"].get<double>();
#endif
  return out;
}

}  // namespace

int run_bench_chain_ik(const ChainIkBenchOptions& o) {
  const sim::ModelPtr m = sim::load_model(o.model);
  std::array<sim::ChainSpec, 2> specs;
  for (const auto& c : o.chains) sim::parse_chain_option(c, specs, false);
  for (const auto& t : o.trackers) sim::parse_chain_option(t, specs, true);
  const double overhead = timer_overhead_ns();
  json out{
      {"model", o.model}, {"solves", o.solves}, {"kdl_solves", o.kdl_solves}, {"seed", o.seed}, {"timer_overhead_ns", overhead}};
  out["chains"] = json::object();
  for (int s = 0; s < 2; ++s) {
    ArmChain c;
    try {
      c = sim::read_arm_chain(m.get(), s == 0 ? Side::kRight : Side::kLeft, specs[static_cast<std::size_t>(s)]);
    } catch (const sim::ChainSpecError&) {
      throw;                                 // a given chain that is not one: the caller's (a usage error)
    } catch (const std::runtime_error& e) {  // a one-armed robot: time the arm it has
      if (!o.json) std::fprintf(stderr, "ulna bench ik: no %s arm: %s\n", s == 0 ? "right" : "left", e.what());
      continue;
    }
    if (!o.json)
      std::fprintf(stderr, "ulna bench ik: timing the %s arm (%s, %d joints)...\n", s == 0 ? "right" : "left",
                   to_string(c.cls).data(), c.size());
    out["chains"][s == 0 ? "right" : "left"] = bench_chain(c, o, o.seed + static_cast<unsigned>(s), overhead);
  }
  if (o.json) {
    std::cout << out.dump() << std::endl;
    return 0;
  }
  std::printf("IK of %s's arms, random reachable poses within the limits, seed %u\n", o.model.c_str(), o.seed);
  std::printf("  %-6s %-10s %12s %12s %9s %14s %12s %9s %8s\n", "arm", "class", "ulna [ns]", "p99 [ns]", "success",
              "tracking [ns]", "KDL LMA [ns]", "success", "ratio");
  if (out["chains"].empty()) throw std::runtime_error(o.model + ": no arm chain found (see ulna arm --model)");
  for (const char* side : {"right", "left"}) {
    if (!out["chains"].contains(side)) continue;
    const json& c = out["chains"][side];
    std::printf("  %-6s %-10s %12.1f %12.1f %8.2f%% %14.1f", side, c["class"].get<std::string>().c_str(),
                c["ulna_ns_median"].get<double>(), c["ulna_ns_p99"].get<double>(), 100 * c["success"].get<double>(),
                c["ulna_tracking_ns_median"].get<double>());
    if (c.contains("kdl_lma_ns_median")) {
      std::printf(" %12.1f %8.2f%% %7.0fx", c["kdl_lma_ns_median"].get<double>(), 100 * c["kdl_lma_success"].get<double>(),
                  c["ratio_lma"].get<double>());
    }
    std::printf("\n");
  }
  std::printf(
      "  (medians of single timed solves, clock overhead %.1f ns subtracted; success over the first 4096 poses: the\n"
      "   pose reproduced by the chain's kinematics (which equal MuJoCo's to 1e-12, tests/kinematics/test_arm_chain.cpp)\n"
      "   to 1e-9 m and rad for ulna (4-joint arms: the elbow and the forearm's direction), 1e-6 for KDL;\n"
      "   tracking = a smooth path at 1 kHz, the previous solution near)\n",
      overhead);
  return 0;
}

}  // namespace ulna::bench
