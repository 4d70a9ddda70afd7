// ulna — the command line's benchmarks (`ulna bench ik|geometry|sim|cycle`): ulna measured
// against peer libraries (KDL, FCL, MuJoCo) in the same run, ratios reported. The CLI
// (apps/ulna/) only parses their options.
#pragma once

#include <string>
#include <vector>

namespace ulna::bench {

struct IkBenchOptions {
  long solves = 1000000;
  long kdl_solves = 2000;
  bool json = false;
  unsigned seed = 42;
};
/// ulna's closed-form IK vs KDL's LMA and NR_JL on the same arm.
int run_bench_ik(const IkBenchOptions& o);

struct ChainIkBenchOptions {
  std::string model;                  ///< MJCF or URDF
  std::vector<std::string> chains;    ///< --chain side=J1,J2,... (empty: found by name)
  std::vector<std::string> trackers;  ///< --tracker-body side=BODY
  long solves = 200000;
  long kdl_solves = 2000;
  bool json = false;
  unsigned seed = 42;
};
/// The elbow-first chain IK of any robot's arms vs KDL's LMA on the same chain (needs MuJoCo).
int run_bench_chain_ik(const ChainIkBenchOptions& o);

struct GeometryBenchOptions {
  std::string model;
  int queries = 20000;
  bool json = false;
};
/// The geometric simulator's query vs brute-force FCL, KDL JntToMass and MuJoCo's mj_crb.
int run_bench_geometry(const GeometryBenchOptions& o);

struct SimBenchOptions {
  std::string model;
  double duration = 5.0;
  int frames = 120;
  bool json = false;
};
/// The simulation's real-time factor at 1 kHz and stereo frames per second.
int run_bench_sim(const SimBenchOptions& o);

struct CycleBenchOptions {
  std::string model;
  std::string scenario = "fast-reach";
  bool json = false;
  /// Also run the same cycle recording an episode here (images on): both medians, measured in
  /// one process one after the other, and their difference.
  std::string episode;
};
/// The whole control cycle vs the same cycle built from KDL and FCL, on the same inputs.
int run_bench_cycle(const CycleBenchOptions& b);

}  // namespace ulna::bench
