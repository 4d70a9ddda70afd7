// `ulna bench ik`: ulna's closed-form IK against KDL's iterative solvers, in one run.
#include <cstdio>
#include <iostream>
#include <numbers>
#include <random>

#include <nlohmann/json.hpp>

#include "bench_util.hpp"
#include "cli_bench.hpp"
#include "ulna/arm_kinematics.hpp"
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
constexpr double kPi = std::numbers::pi;

/// Random angles on the unique branch, away from the singularities by 0.05 rad.
ArmAngles random_angles(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> full(-kPi, kPi), roll(-kPi / 2 + 0.05, kPi / 2 - 0.05), elbow(-kPi + 0.05, -0.05);
  return {full(rng), roll(rng), full(rng), elbow(rng), full(rng), 0.0};
}

bool matches(const Pose& a, const Pose& b) { return (a.p - b.p).norm() <= 1e-6 && rotation_distance(a.R, b.R) <= 1e-6; }

}  // namespace

int run_bench_ik(const IkBenchOptions& o) {
  ArmParams arm;  // 0.30 m / 0.25 m, right arm, branch limits
  std::mt19937_64 rng(o.seed);
  constexpr std::size_t kPoses = 4096;  // 400 KB of poses: fits L2, like a live stream
  std::vector<Pose> poses(kPoses);
  for (auto& X : poses) X = tracker_pose(arm, random_angles(rng));
  auto progress = [&](const char* what) {
    if (!o.json) std::fprintf(stderr, "ulna bench ik: %s\n", what);
  };

  // --- ulna: every solve timed on its own, the clock's own cost subtracted -------------
  progress("timing ulna (closed form)...");
  const double overhead = timer_overhead_ns();
  std::vector<double> ulna_ns(static_cast<std::size_t>(o.solves));
  ArmAngles prev{};
  long ulna_ok = 0;
  for (long i = 0; i < o.solves; ++i) {
    const Pose& X = poses[static_cast<std::size_t>(i) % kPoses];
    const auto t0 = Clock::now();
    const IkResult r = solve_ik(arm, X, prev);
    do_not_optimize(r.q);
    const auto t1 = Clock::now();
    ulna_ns[static_cast<std::size_t>(i)] = std::max(0.0, ns_between(t0, t1) - overhead);
    if (i < static_cast<long>(kPoses) && matches(tracker_pose(arm, r.q), X)) ++ulna_ok;
  }
  const double ulna_success = static_cast<double>(ulna_ok) / std::min<long>(o.solves, kPoses);
  // Batch timing as a cross-check of the per-call numbers.
  const auto b0 = Clock::now();
  for (long i = 0; i < o.solves; ++i) {
    const IkResult r = solve_ik(arm, poses[static_cast<std::size_t>(i) % kPoses], prev);
    do_not_optimize(r.q);
  }
  const double ulna_batch_ns = ns_between(b0, Clock::now()) / static_cast<double>(o.solves);
  const double ulna_med = quantile(ulna_ns, 0.5), ulna_p99 = quantile(ulna_ns, 0.99);

  json out{{"solves", o.solves},
           {"seed", o.seed},
           {"ulna_ns_median", ulna_med},
           {"ulna_ns_p99", ulna_p99},
           {"ulna_ns_mean_batch", ulna_batch_ns},
           {"ulna_success", ulna_success},
           {"timer_overhead_ns", overhead}};

#ifdef ULNA_HAVE_KDL
  peers::KdlArm kdl(arm);
  const ArmAngles q_init{0.0, 0.0, 0.0, -kPi / 2, 0.0, 0.0};  // a nominal bent-elbow pose
  for (auto [solver, name] :
       {std::pair{peers::KdlArm::Solver::kLma, "kdl_lma"}, std::pair{peers::KdlArm::Solver::kNrJl, "kdl_nrjl"}}) {
    progress(solver == peers::KdlArm::Solver::kLma ? "timing KDL ChainIkSolverPos_LMA..."
                                                   : "timing KDL ChainIkSolverPos_NR_JL...");
    std::vector<double> ns;
    ns.reserve(static_cast<std::size_t>(o.kdl_solves));
    long ok = 0;
    for (long i = 0; i < o.kdl_solves; ++i) {
      const Pose& X = poses[static_cast<std::size_t>(i) % kPoses];
      ArmAngles q{};
      const auto t0 = Clock::now();
      kdl.ik(solver, X, q_init, q);
      const auto t1 = Clock::now();
      ns.push_back(std::max(0.0, ns_between(t0, t1) - overhead));
      if (matches(tracker_pose(arm, q), X)) ++ok;
    }
    const std::string n(name);
    out[n + "_ns_median"] = quantile(ns, 0.5);
    out[n + "_ns_p99"] = quantile(ns, 0.99);
    out[n + "_success"] = static_cast<double>(ok) / static_cast<double>(o.kdl_solves);
  }
  out["kdl_solves"] = o.kdl_solves;
  out["ratio_lma"] = out["kdl_lma_ns_median"].get<double>() / ulna_med;
  out["ratio_nrjl"] = out["kdl_nrjl_ns_median"].get<double>() / ulna_med;
#else
  out["kdl"] = "not built (install liborocos-kdl-dev and rebuild)";
#endif

  if (o.json) {
    std::cout << out.dump() << std::endl;
  } else {
    std::printf("IK of the seed's arm (e1 = 0.30 m, e2 = 0.25 m), random reachable poses, seed %u\n", o.seed);
    std::printf("  %-26s %12s %12s %10s\n", "solver", "median [ns]", "p99 [ns]", "success");
    std::printf("  %-26s %12.1f %12.1f %9.2f%%\n", "ulna closed form", ulna_med, ulna_p99, 100 * ulna_success);
#ifdef ULNA_HAVE_KDL
    for (const char* n : {"kdl_lma", "kdl_nrjl"}) {
      const std::string k(n);
      std::printf("  %-26s %12.1f %12.1f %9.2f%%\n", k == "kdl_lma" ? "KDL ChainIkSolverPos_LMA" : "KDL ChainIkSolverPos_NR_JL",
                  out[k + "_ns_median"].get<double>(), out[k + "_ns_p99"].get<double>(), 100 * out[k + "_success"].get<double>());
    }
    std::printf("  ratio KDL LMA / ulna (median): %.0fx;  KDL NR_JL / ulna: %.0fx\n", out["ratio_lma"].get<double>(),
                out["ratio_nrjl"].get<double>());
#endif
    std::printf(
        "  (%ld ulna solves, %ld per KDL solver; success = FK within 1e-6 m and 1e-6 rad;\n"
        "   clock overhead %.1f ns subtracted; ulna batch mean %.1f ns)\n",
        o.solves, o.kdl_solves, overhead, ulna_batch_ns);
  }
  return 0;
}

}  // namespace ulna::bench
