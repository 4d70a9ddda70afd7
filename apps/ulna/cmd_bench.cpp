// `ulna bench ik`: ulna's closed-form IK against KDL's iterative solvers, in one run.
#include <cstdio>
#include <iostream>
#include <numbers>
#include <random>

#include <nlohmann/json.hpp>

#include "cli_bench.hpp"
#include "commands.hpp"
#include "ulna/arm_kinematics.hpp"
#ifdef ULNA_HAVE_KDL
#include "peers/kdl_arm.hpp"
#endif
#ifdef ULNA_HAVE_SIM
#include "sim/arm_chain_mujoco.hpp"
#endif

namespace ulna::cli {
namespace {

using nlohmann::json;
constexpr double kPi = std::numbers::pi;

}  // namespace

void register_bench(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "benchmarks against peer libraries, measured in one run");
  bench->require_subcommand(1);
  static bench::IkBenchOptions ik;
  auto* cmd = bench->add_subcommand("ik", "closed-form IK vs KDL LMA and NR_JL on the same arm");
  cmd->footer(
      "Times ulna's elbow-first IK on random reachable poses (each solve timed, median and p99)\n"
      "and KDL's ChainIkSolverPos_LMA and ChainIkSolverPos_NR_JL on the same arm built as a KDL\n"
      "chain (from a nominal start pose; success = within 1e-6 m and 1e-6 rad). With --model, a robot's\n"
      "arm chains (docs/arm_chains.md) against KDL's LMA built from the same chains:\n"
      "  {\"chains\": {\"right\": {\"class\", \"ulna_ns_median\", \"ulna_ns_p99\", \"success\", \"kdl_lma_ns_median\",\n"
      "   \"kdl_lma_success\", \"ratio_lma\", ...}, \"left\": {...}}}\n\n"
      "Examples:\n  ulna bench ik --json\n  ulna bench ik --model models/unitree_g1/scene.xml");
  cmd->add_option("--solves", ik.solves, "ulna solves to time")->check(CLI::Range(1000L, 100000000L))->capture_default_str();
  cmd->add_option("--kdl-solves", ik.kdl_solves, "solves per KDL solver")
      ->check(CLI::Range(10L, 10000000L))
      ->capture_default_str();
  cmd->add_option("--seed", ik.seed, "random seed")->capture_default_str();
  cmd->add_flag("--json", ik.json, "print one JSON object");
  static bench::ChainIkBenchOptions chain;
  cmd->add_option("--model", chain.model, "a robot's description: time its arm chains' IK vs KDL LMA on the same chains")
      ->check(CLI::ExistingFile);
  cmd->add_option("--chain", chain.chains, "with --model: side=J1,J2,...");
  cmd->add_option("--tracker-body", chain.trackers, "with --model: side=BODY");
  cmd->callback([] {
    if (chain.model.empty()) {
      exit_code() = bench::run_bench_ik(ik);
      return;
    }
#ifdef ULNA_HAVE_SIM
    chain.json = ik.json;
    chain.seed = ik.seed;
    chain.kdl_solves = ik.kdl_solves;
    if (ik.solves != bench::IkBenchOptions{}.solves) chain.solves = ik.solves;
    try {
      exit_code() = bench::run_bench_chain_ik(chain);
    } catch (const sim::ChainSpecError& e) {
      throw CLI::ValidationError(e.what());
    }
#else
    throw std::runtime_error("--model needs MuJoCo (this ulna was built without it)");
#endif
  });
}

}  // namespace ulna::cli
