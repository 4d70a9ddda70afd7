// `ulna bench` (the program ulna-bench, which `ulna bench` runs: the peers it measures against,
// KDL and FCL, are linked here and not into ulna): ik, sim, geometry, cycle.
#include <stdexcept>

#include "cli_bench.hpp"
#include "commands.hpp"
#ifdef ULNA_HAVE_SIM
#include "sim/arm_chain_mujoco.hpp"
#endif

namespace ulna::cli {
namespace {

/// `ulna bench ik`: ulna's IK against KDL's, the seed's arm or a robot's chains.
void register_bench_ik(CLI::App& bench) {
  static bench::IkBenchOptions ik;
  auto* cmd = bench.add_subcommand("ik", "closed-form IK vs KDL LMA and NR_JL on the same arm");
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

#ifdef ULNA_HAVE_SIM
/// `ulna bench sim`, `geometry`, `cycle`: the simulator, the geometric simulator, the cycle.
void register_bench_sim(CLI::App& bench) {
  static bench::SimBenchOptions sim_bench;
  auto* bs = bench.add_subcommand("sim", "simulation real-time factor at 1 kHz and stereo frames per second");
  bs->footer("Example:\n  ulna bench sim --json");
  bs->add_option("--model", sim_bench.model, "MJCF scene (default: models/scene.xml)");
  bs->add_option("--duration", sim_bench.duration, "simulated time for the physics run [s]")
      ->capture_default_str()
      ->check(kDuration);
  bs->add_option("--frames", sim_bench.frames, "stereo frames to render")->check(CLI::Range(1, 1000000))->capture_default_str();
  bs->add_flag("--json", sim_bench.json, "print one JSON object");
  bs->callback([] { exit_code() = bench::run_bench_sim(sim_bench); });

  static bench::GeometryBenchOptions geo_bench;
  auto* b = bench.add_subcommand("geometry", "geometric simulator query vs brute-force FCL, KDL JntToMass and MuJoCo mj_crb");
  b->footer("Example:\n  ulna bench geometry --json");
  b->add_option("--model", geo_bench.model, "MJCF scene (default: models/scene.xml)");
  b->add_option("--queries", geo_bench.queries, "queries to time")->check(CLI::Range(1, 100000000))->capture_default_str();
  b->add_flag("--json", geo_bench.json, "print one JSON object");
  b->callback([] { exit_code() = bench::run_bench_geometry(geo_bench); });
  static bench::CycleBenchOptions cb;
  auto* bc = bench.add_subcommand("cycle", "the full control cycle vs the same cycle built from peers");
  bc->footer("Examples:\n  ulna bench cycle --json\n  ulna bench cycle --record-episode /tmp/bench.hdf5");
  bc->add_option("--model", cb.model, "MJCF scene (default: models/scene.xml)");
  bc->add_option("--scenario", cb.scenario, "scenario to run")->check(scenario_name())->capture_default_str();
  bc->add_flag("--json", cb.json, "print one JSON object");
  bc->add_option("--record-episode", cb.episode, "also time the cycle recording an episode to this file (docs/episodes.md)");
  bc->callback([] { exit_code() = bench::run_bench_cycle(cb); });
}
#endif

}  // namespace

void register_bench(CLI::App& bench) {
  register_bench_ik(bench);
#ifdef ULNA_HAVE_SIM
  register_bench_sim(bench);
#endif
}

}  // namespace ulna::cli
