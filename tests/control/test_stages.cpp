// The control cycle's stages one by one (include/ulna/control/*.hpp), on plain data and a
// fake clock: the mode machine, input validation, retargeting, targets, shaping, the
// interlock brake's deceleration bound and the torque laws.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "ulna/control/input_check.hpp"
#include "ulna/control/interlock_brake.hpp"
#include "ulna/control/mode_machine.hpp"
#include "ulna/control/retarget.hpp"
#include "ulna/control/shaping.hpp"
#include "ulna/control/targets.hpp"
#include "ulna/control/torque_laws.hpp"

namespace ulna::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// --- the mode machine (Stage::kModeMachine) -----------------------------------------------------------

TEST(ModeMachine, TracksHoldsStopsAndResumesOnTheFreshnessOfTheInput) {
  const ModeConfig c;  // hold after 50 ms, stop after 500 ms, resume after 300 ms of good input
  ModeState s;
  // the samples here are stamped when they arrive (t_sample = t)
  EXPECT_EQ(step_mode(c, s, false, kInf, 0.0, 0.0).safe_stop, false);
  EXPECT_EQ(s.mode, SideMode::kWaiting) << "nothing yet";
  step_mode(c, s, true, 0.0, 1.0, 1.0);
  EXPECT_EQ(s.mode, SideMode::kTracking);
  EXPECT_EQ(s.t_ramp, 1.0) << "the velocity ramp starts at the first sample";
  step_mode(c, s, false, 0.049, 1.049, 1.0);
  EXPECT_EQ(s.mode, SideMode::kTracking);
  EXPECT_TRUE(step_mode(c, s, false, 0.051, 1.051, 1.0).stale_hold);
  EXPECT_EQ(s.mode, SideMode::kHolding);
  step_mode(c, s, true, 0.0, 1.2, 1.2);
  EXPECT_EQ(s.mode, SideMode::kTracking) << "holding ends with a fresh sample";
  EXPECT_TRUE(step_mode(c, s, false, 0.501, 1.701, 1.2).safe_stop);
  EXPECT_EQ(s.mode, SideMode::kSafeStop);
  EXPECT_EQ(resume_need(c, s).seconds, c.resume_after);
  EXPECT_EQ(resume_need(c, s).samples, c.resume_samples);
  // good input again: tracking after resume_after, ramping from there
  for (int k = 0; k < 30; ++k) {  // 2.00 .. 2.29 s: less than resume_after
    step_mode(c, s, true, 0.0, 2.0 + 0.01 * k, 2.0 + 0.01 * k);
    ASSERT_EQ(s.mode, SideMode::kSafeStop) << k;
  }
  EXPECT_NEAR(resume_need(c, s).seconds, 0.01, 1e-9) << "what the side waits for";
  EXPECT_EQ(resume_need(c, s).samples, 0);
  step_mode(c, s, true, 0.0, 2.31, 2.31);
  EXPECT_EQ(s.mode, SideMode::kTracking);
  EXPECT_EQ(s.t_ramp, 2.31);
  EXPECT_EQ(resume_need(c, s).seconds, 0.0);
  // a sample-time gap longer than resume_gap restarts the count
  step_mode(c, s, false, 0.6, 3.0, 2.31);
  step_mode(c, s, true, 0.0, 3.1, 3.1);
  step_mode(c, s, false, 0.06, 3.3, 3.1);
  step_mode(c, s, true, 0.0, 3.35, 3.35);
  EXPECT_EQ(s.t_resume_start, 3.35);
  EXPECT_EQ(s.resume_count, 1);
  // latched: held whatever the input
  s.latched = true;
  for (int k = 0; k < 100; ++k) step_mode(c, s, true, 0.0, 4.0 + 0.01 * k, 4.0 + 0.01 * k);
  EXPECT_EQ(s.mode, SideMode::kSafeStop);
}

// A headset's frames come unevenly: 11 ms apart, with gaps of up to 80 ms at random. Once a
// safe stop needed 0.3 s without any 50 ms gap, and with such frames the arm stayed stopped for
// up to 100 s while valid frames kept coming. Judged on the samples' own time stamps, it
// leaves the safe stop within 1 s of good input, at a 1 kHz control loop, for every seed.
TEST(ModeMachine, UnevenFramesLeaveASafeStopWithinASecondOfGoodInput) {
  const ModeConfig c;
  for (unsigned seed = 1; seed <= 50; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> gap(1.0 / 90.0, 0.080);  // [s] between two frames
    ModeState s;
    step_mode(c, s, true, 0.0, 0.0, 0.0);
    step_mode(c, s, false, 0.6, 0.6, 0.0);  // the input lost for 0.6 s: a safe stop
    ASSERT_EQ(s.mode, SideMode::kSafeStop);
    const double t0 = 1.0;  // good input again from here
    double next = t0, last = 0.0;
    double left = kInf;
    for (long k = 1000; k <= 3000 && left == kInf; ++k) {  // the loop's cycles, 1 ms apart
      const double t = 1e-3 * static_cast<double>(k);
      const bool arrived = t >= next - 1e-12;
      if (arrived) {
        last = t;  // stamped when received, as the headset's samples are
        next = t + gap(rng);
      }
      step_mode(c, s, arrived, t - last, t, last);
      if (s.mode == SideMode::kTracking) left = t;
    }
    EXPECT_LE(left - t0, 1.0) << "seed " << seed;
    EXPECT_GE(left - t0, c.resume_after - 1e-9) << "seed " << seed << ": not before resume_after of good input";
  }
}

// --- the input gate (Stage::kInputGate) -------------------------------------------------------------

TrackerSample sample(double t, const ArmAngles& q, const ArmParams& arm = {}) { return {t, tracker_pose(arm, q)}; }

TEST(InputCheck, TrackerSamplesAreCheckedForEveryFault) {
  const TrackerCheckConfig c;
  const ArmParams arm;
  TrackerTrack track;
  double dt = -1;
  const ArmAngles q{-0.6, 0.25, -0.4, -1.3, 0.7, 0.0};
  EXPECT_EQ(check_tracker(c, arm, track, sample(1.0, q), dt), InputVerdict::kAccepted);
  EXPECT_EQ(dt, 0.0) << "the first sample";
  EXPECT_EQ(check_tracker(c, arm, track, sample(1.0, q), dt), InputVerdict::kFrozen) << "the same time stamp";
  EXPECT_EQ(check_tracker(c, arm, track, sample(1.01, q), dt), InputVerdict::kAccepted);
  EXPECT_NEAR(dt, 0.01, 1e-12);
  TrackerSample nan = sample(1.02, q);
  nan.X_ST.p.x() = std::nan("");
  EXPECT_EQ(check_tracker(c, arm, track, nan, dt), InputVerdict::kInvalid);
  TrackerSample far = sample(1.02, q);
  far.X_ST.p *= 3.0;
  EXPECT_EQ(check_tracker(c, arm, track, far, dt), InputVerdict::kOutside);
  // 20 cm in 10 ms: a jump (3 m/s explains 3 cm, plus 5 cm), rejected until confirmed
  ArmAngles moved = q;
  moved[kShoulderPitch] += 0.7;
  for (int k = 0; k + 1 < c.jump_confirm; ++k) {
    EXPECT_EQ(check_tracker(c, arm, track, sample(1.02 + 0.001 * k, moved), dt), InputVerdict::kJump) << k;
  }
  EXPECT_EQ(check_tracker(c, arm, track, sample(1.03, moved), dt), InputVerdict::kReanchored);
  EXPECT_TRUE(track.last_accepted.p.isApprox(tracker_pose(arm, moved).p));
}

TEST(InputCheck, GloveSamplesAreCheckedForRangeRateAndTime) {
  const GloveCheckConfig c;
  std::array<double, kGloveValues> lo, hi;
  lo.fill(-0.5);
  hi.fill(1.5);
  GloveTrack track;
  GloveSample g;
  g.t = 1.0;
  g.hand.fill(0.2);
  EXPECT_EQ(check_glove(c, lo, hi, track, g, 1.0), InputVerdict::kAccepted);
  EXPECT_EQ(check_glove(c, lo, hi, track, g, 1.001), InputVerdict::kFrozen);
  g.t = 1.01;
  g.hand[3] = 2.5;  // 1 rad past its joint's limit (margin 0.5)
  EXPECT_EQ(check_glove(c, lo, hi, track, g, 1.01), InputVerdict::kOutside);
  g.hand[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(check_glove(c, lo, hi, track, g, 1.01), InputVerdict::kInvalid);
  g.hand[3] = 0.3;  // 0.1 rad in 10 ms: 10 rad/s, within the rate
  EXPECT_EQ(check_glove(c, lo, hi, track, g, 1.01), InputVerdict::kAccepted);
  EXPECT_NEAR(track.velocity[2 + 3], 10.0, 1e-9);
  g.t = 1.02;
  g.hand[3] = 1.4;  // 1.1 rad in 10 ms
  EXPECT_EQ(check_glove(c, lo, hi, track, g, 1.02), InputVerdict::kJump);
  EXPECT_NEAR(track.target[2 + 3], 0.3, 1e-12) << "the spike never became a target";
  g.t = 1.03;
  g.hand[3] = 0.35;
  EXPECT_EQ(check_glove(c, lo, hi, track, g, 1.03), InputVerdict::kAccepted);
  EXPECT_NEAR(track.velocity[2 + 3], 2.5, 1e-9) << "0.05 rad since the last accepted sample, 20 ms before";
  g.t = 1.03 + 1e-9;  // 1 ns later: accepted, but no rate from it
  g.hand[3] = 0.36;
  EXPECT_EQ(check_glove(c, lo, hi, track, g, 1.03), InputVerdict::kAccepted);
  EXPECT_EQ(track.velocity[2 + 3], 0.0);
}

// --- retargeting (Stage::kRetarget) ------------------------------------------------------------------

TEST(Retarget, TheIkTargetsAndTheirRatePredictTheArm) {
  FilterConfig f;
  f.enabled = false;  // the IK on the raw sample
  ArmTarget a;
  const ArmParams arm;
  a.ik = ArmIkSolver(arm);
  const ArmAngles q0{-0.6, 0.25, -0.4, -1.3, 0.7, 0.0}, q1{-0.59, 0.25, -0.4, -1.3, 0.7, 0.0};
  retarget_arm(f, a, tracker_pose(arm, q0), 0.0, false, false, 1.0);
  for (int k = 0; k < kTrackedDof; ++k) EXPECT_NEAR(a.q[k], q0[k], 1e-9);
  EXPECT_EQ(a.t_seen, 1.0);
  retarget_arm(f, a, tracker_pose(arm, q1), 0.01, false, true, 1.01);
  EXPECT_NEAR(a.v[kShoulderPitch], 1.0, 1e-6) << "0.01 rad in 10 ms";
  retarget_arm(f, a, tracker_pose(arm, q0), 0.01, false, /*tracking=*/false, 1.02);
  EXPECT_EQ(a.v[kShoulderPitch], 0.0) << "no rate unless the side was tracking";
  retarget_arm(f, a, tracker_pose(arm, q1), 0.00001, false, true, 1.03);
  EXPECT_EQ(a.v[kShoulderPitch], 0.0) << "samples 10 us apart say nothing of the rate";
}

// --- targets and shaping (Stage::kTargets, kShaping) -----------------------------------------------------

TEST(Shaping, ACommandFollowsItsTargetCriticallyDampedWithinItsLimits) {
  const double w = 2 * std::numbers::pi * 8.0;
  auto step_response = [&](double step, double& peak_v, double& peak_a, double& over) {
    double q = 0, v = 0, a = 0;
    peak_v = peak_a = over = 0;
    for (int k = 0; k < 3000; ++k) {
      shape_joint(step, 0.0, q, v, a, w, 6.0, 60.0, 0.001);
      peak_v = std::max(peak_v, std::abs(v));
      peak_a = std::max(peak_a, std::abs(a));
      over = std::max(over, q - step);
    }
    return q;
  };
  double peak_v, peak_a, over;
  // a small step (w^2 x 0.01 rad = 25 rad/s^2: inside the limits) is the linear response
  EXPECT_NEAR(step_response(0.01, peak_v, peak_a, over), 0.01, 1e-9);
  EXPECT_LE(over, 1e-9) << "critically damped: no overshoot";
  // a large one saturates the acceleration limit: it stays within the limits and arrives
  EXPECT_NEAR(step_response(1.0, peak_v, peak_a, over), 1.0, 1e-6);
  EXPECT_LE(peak_v, 6.0 + 1e-12);
  EXPECT_LE(peak_a, 60.0 + 1e-9);
  // a lowered velocity limit (the stop-time limit) is reached within the acceleration limit
  double q = 0, v = 5.0, a = 0;
  shape_joint(10.0, 0.0, q, v, a, w, 1.0, 60.0, 0.001);
  EXPECT_NEAR(v, 5.0 - 0.06, 1e-12);
}

TEST(Targets, TheInterlockAndTheLimitsOverlayTheModes) {
  const ShapingConfig c;
  SideJoints J;
  for (int k = 0; k < kSideJoints; ++k) J[k] = k;
  std::vector<JointInfo> joints(kSideJoints, JointInfo{"j", -1.0, 1.0, 10.0});
  ArmTarget arm;
  arm.q.fill(5.0);  // far outside the limits
  arm.v.fill(0.0);
  arm.t_seen = 0.0;
  GloveTrack glove;
  std::vector<double> q_cmd(kSideJoints, 0.25), target(kSideJoints), tvel(kSideJoints);
  side_targets(c, J, joints, SideInputs{SideMode::kTracking, arm, glove, false}, 0.0, 0.001, q_cmd, target, tvel);
  EXPECT_DOUBLE_EQ(target[0], 1.0 - c.limit_margin) << "clamped inside the limits";
  EXPECT_DOUBLE_EQ(target[kArmDof + 1], 0.25) << "no glove yet: the hand holds";
  side_targets(c, J, joints, SideInputs{SideMode::kTracking, arm, glove, true}, 0.0, 0.001, q_cmd, target, tvel);
  for (int k = 0; k < kSideJoints; ++k) EXPECT_DOUBLE_EQ(target[k], 0.25) << "the interlock: at rest where commanded";
  // the glove lost in a safe stop: the hand opens at hand_open_rate
  glove.have = glove.stale = true;
  side_targets(c, J, joints, SideInputs{SideMode::kSafeStop, arm, glove, false}, 0.0, 0.001, q_cmd, target, tvel);
  EXPECT_NEAR(target[kArmDof + 1], 0.25 - c.hand_open_rate * 0.001, 1e-12);
  EXPECT_NEAR(tvel[kArmDof + 1], -c.hand_open_rate, 1e-9);
  EXPECT_TRUE(glove.opening);
}

// --- the interlock brake and the torque laws --------------------------------------------------

TEST(InterlockBrake, PathDecelerationKeepsEveryTorqueInsideItsWindow) {
  // random 6-joint problems: the best alpha keeps f - alpha m within [t_lo, t_hi] when feasible
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int feasible = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Vec6 m, f, lo, hi;
    for (int k = 0; k < 6; ++k) {
      m[k] = 2.0 * u(rng);
      f[k] = 5.0 * u(rng);
      lo[k] = -10.0;
      hi[k] = 10.0;
    }
    const AlphaRange r = path_deceleration(m, f, lo, hi, 1000.0);
    if (r.lo > r.hi) continue;
    ++feasible;
    const double a = r.best();
    EXPECT_LE(a, 1000.0);
    for (int k = 0; k < 6; ++k) {
      EXPECT_LE(f[k] - a * m[k], hi[k] + 1e-9);
      EXPECT_GE(f[k] - a * m[k], lo[k] - 1e-9);
    }
    // and no larger alpha would do (unless capped)
    if (a < 1000.0) {
      bool violated = false;
      for (int k = 0; k < 6; ++k) violated = violated || f[k] - (a + 1e-6) * m[k] > hi[k] || f[k] - (a + 1e-6) * m[k] < lo[k];
      EXPECT_TRUE(violated) << trial;
    }
  }
  EXPECT_GT(feasible, 1000);
}

TEST(InterlockBrake, TheStopSpeedBudgetsDetectionRiseAndTransport) {
  InterlockConfig c;
  c.stop_within = 0.02;
  c.stop_detection = 0.005;
  // 20 ms - 5 ms detection - 2 x 2 ms rise and ease-out - 2 x 1 ms transport = 9 ms of braking
  EXPECT_NEAR(stop_speed(c, 100.0, 0.001), 0.9, 1e-12);
  EXPECT_EQ(stop_speed(c, 1.0, 0.001), c.stop_min_speed) << "never below the minimum";
}

TEST(TorqueLaws, TheScheduledLawIsComputedTorqueAndTheFixedOneAPdWithGravity) {
  geometry::ArmMassProperties mp;
  mp.M = Eigen::Matrix<double, 6, 6>::Identity() * 2.0;
  mp.gravity = Vec6::Constant(3.0);
  const Vec6 h = Vec6::Constant(0.5);
  const ArmDynamics d{mp, h};
  ArmErrors x{Vec6::Constant(0.1), Vec6::Constant(0.2), Vec6::Constant(1.0)};
  TorqueConfig c;
  c.acceleration_feedforward = 1.0;
  const Vec6 t = scheduled_torque(c, 100.0, 20.0, d, x);
  EXPECT_NEAR(t[0], 2.0 * (1.0 + 10.0 + 4.0) + 0.5 + 3.0, 1e-12);
  std::array<double, kArmDof> kp{}, kd{};
  kp.fill(50.0);
  kd.fill(5.0);
  EXPECT_NEAR(fixed_torque(kp, kd, d, x)[3], 5.0 + 1.0 + 3.0, 1e-12) << "no h: the fixed baseline has no model but gravity";
  EXPECT_EQ(servo(20.0, 0.6, 0.1, -1.0), 20.0 * 0.1 - 0.6);
}

}  // namespace
}  // namespace ulna::control
