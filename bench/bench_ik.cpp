// Google Benchmark: the seed's arm, ulna's closed form against KDL on the same chain.
#include <benchmark/benchmark.h>

#include <numbers>
#include <random>
#include <vector>

#include "ulna/arm_kinematics.hpp"
#ifdef ULNA_HAVE_KDL
#include "peers/kdl_arm.hpp"
#endif

namespace {

using namespace ulna;

std::vector<Pose> random_poses(const ArmParams& arm, std::size_t n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> full(-std::numbers::pi, std::numbers::pi),
      roll(-1.5, 1.5), elbow(-3.0, -0.05);
  std::vector<Pose> v(n);
  for (auto& X : v) X = tracker_pose(arm, {full(rng), roll(rng), full(rng), elbow(rng), full(rng), 0.0});
  return v;
}

void BM_UlnaIk(benchmark::State& state) {
  ArmParams arm;
  arm.side = state.range(0) ? Side::kLeft : Side::kRight;
  const auto poses = random_poses(arm, 4096);
  ArmAngles prev{};
  std::size_t i = 0;
  for (auto _ : state) {
    IkResult r = solve_ik(arm, poses[i++ & 4095], prev);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_UlnaIk)->Arg(0)->Arg(1)->ArgName("left");

void BM_UlnaFk(benchmark::State& state) {
  ArmParams arm;
  ArmAngles q{-0.5, 0.2, 0.3, -1.1, 0.4, 0.1};
  for (auto _ : state) {
    ArmFrames f = forward_kinematics(arm, q);
    benchmark::DoNotOptimize(f);
    q[0] += 1e-9;
  }
}
BENCHMARK(BM_UlnaFk);

#ifdef ULNA_HAVE_KDL
void BM_KdlIk(benchmark::State& state) {
  ArmParams arm;
  const auto poses = random_poses(arm, 256);
  peers::KdlArm kdl(arm);
  const auto solver = state.range(0) ? peers::KdlArm::Solver::kNrJl : peers::KdlArm::Solver::kLma;
  const ArmAngles init{0, 0, 0, -std::numbers::pi / 2, 0, 0};
  std::size_t i = 0;
  ArmAngles q{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(kdl.ik(solver, poses[i++ & 255], init, q));
  }
}
BENCHMARK(BM_KdlIk)->Arg(0)->Arg(1)->ArgName("nrjl")->Unit(benchmark::kMicrosecond);
#endif

}  // namespace

namespace {
void BM_ValidatePose(benchmark::State& state) {
  ulna::ArmParams arm;
  const auto poses = random_poses(arm, 4096);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(ulna::validate_pose(poses[i++ & 4095]));
}
BENCHMARK(BM_ValidatePose);
}  // namespace
