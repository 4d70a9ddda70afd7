// Google Benchmark: the seed's arm, ulna's closed form against KDL on the same chain; a
// tracked hand's 25 joint poses to the glove's 22 angles and the robot hand's targets (the
// headset's hands, docs/xr.md), beside the arm's IK of the same sample; and the neck's solve
// from the headset's orientation (warm, as in the cycle, and cold) against KDL's LMA on the
// same three-joint chain.
#include <benchmark/benchmark.h>

#include <numbers>
#include <random>
#include <vector>

#include "ulna/arm_kinematics.hpp"
#include "ulna/control/neck.hpp"
#include "ulna/hand/glove.hpp"
#include "ulna/hand/webxr_hand.hpp"
#ifdef ULNA_HAVE_KDL
#include <kdl/chain.hpp>
#include <kdl/chainiksolverpos_lma.hpp>

#include "peers/kdl_arm.hpp"
#endif

namespace {

using namespace ulna;

std::vector<Pose> random_poses(const ArmParams& arm, std::size_t n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> full(-std::numbers::pi, std::numbers::pi), roll(-1.5, 1.5), elbow(-3.0, -0.05);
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

/// Hands of random angles in random forearm poses (webxr_hand.hpp's synthetic hand).
std::vector<hand::XrHandPoses> random_hands(std::size_t n) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<hand::XrHandPoses> v(n);
  for (auto& h : v) {
    std::array<double, hand::kHumanJoints> a{};
    for (double& x : a) x = 1.2 * u(rng) - 0.2;
    Pose X;
    X.R = Eigen::Quaterniond(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized().toRotationMatrix();
    h = hand::synth_webxr_hand(a, false, X);
  }
  return v;
}

void BM_WebXrHandAngles(benchmark::State& state) {
  const auto hands = random_hands(1024);
  const Eigen::Matrix3d R_F = Eigen::Matrix3d::Identity();
  std::array<double, hand::kHumanJoints> out{};
  std::size_t i = 0;
  for (auto _ : state) {
    hand::webxr_hand_angles(hands[i++ & 1023], false, &R_F, out);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_WebXrHandAngles);

void BM_WebXrHandToRobotHand(benchmark::State& state) {  // the angles, then the glove mapper
  const auto hands = random_hands(1024);
  const hand::GloveMapper mapper(hand::builtin_layout("webxr-hand"), hand::ulna_hand_map());
  const Eigen::Matrix3d R_F = Eigen::Matrix3d::Identity();
  std::array<double, hand::kHumanJoints> raw{};
  std::size_t i = 0;
  for (auto _ : state) {
    hand::webxr_hand_angles(hands[i++ & 1023], false, &R_F, raw);
    GloveSample g = mapper.map(0.0, raw, false);
    benchmark::DoNotOptimize(g);
  }
}
BENCHMARK(BM_WebXrHandToRobotHand);

}  // namespace

namespace {
using namespace ulna;

/// A neck of `n` joints (yaw Z, pitch Y, roll X) and a head looking around: 4096 orientations
/// 1/90 s apart along a smooth path (the headset's frames), within the neck's reach.
control::NeckChain neck_chain(int n) {
  control::NeckChain c;
  const Eigen::Vector3d axes[3] = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
  for (int k = 0; k < n; ++k) {
    c.axis_B[k] = axes[k];
    c.lower[k] = -1.4;
    c.upper[k] = 1.4;
  }
  c.n = n;
  return c;
}
std::vector<Eigen::Matrix3d> head_path() {
  std::vector<Eigen::Matrix3d> v(4096);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double t = static_cast<double>(i) / 90.0;
    v[i] = (Eigen::AngleAxisd(1.1 * std::sin(0.9 * t), Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(0.5 * std::sin(1.3 * t), Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(0.3 * std::sin(0.7 * t), Eigen::Vector3d::UnitX()))
               .toRotationMatrix();
  }
  return v;
}

/// state.range(0): the neck's joints; range(1): 1 warm (from the last frame's solution), 0 cold.
void BM_NeckSolve(benchmark::State& state) {
  const control::NeckChain c = neck_chain(static_cast<int>(state.range(0)));
  const auto path = head_path();
  std::array<double, control::kMaxNeckJoints> theta{};
  std::size_t i = 0;
  for (auto _ : state) {
    if (!state.range(1)) theta = {};
    benchmark::DoNotOptimize(control::solve_neck(c, path[i++ & 4095], theta));
  }
}
BENCHMARK(BM_NeckSolve)->Args({2, 1})->Args({2, 0})->Args({3, 1})->Args({3, 0})->ArgNames({"joints", "warm"});

#ifdef ULNA_HAVE_KDL
/// KDL's LMA on the same three-joint neck, orientation only (its position weights 0), from the
/// last frame's solution.
void BM_KdlNeckSolve(benchmark::State& state) {
  KDL::Chain chain;
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ)));
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotY)));
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotX)));
  Eigen::Matrix<double, 6, 1> L;
  L << 0, 0, 0, 1, 1, 1;
  KDL::ChainIkSolverPos_LMA lma(chain, L);
  const auto path = head_path();
  KDL::JntArray q(3), out(3);
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::Matrix3d& R = path[i++ & 4095];
    const KDL::Frame f(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)));
    benchmark::DoNotOptimize(lma.CartToJnt(q, f, out));
    q = out;
  }
}
BENCHMARK(BM_KdlNeckSolve);
#endif

}  // namespace
