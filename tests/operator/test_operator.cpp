// Real operators: calibration from a noisy synthetic sequence; posture and position retargeting.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>
#include <random>

#include "ulna/operator.hpp"

namespace ulna::op {
namespace {

constexpr double kPi = std::numbers::pi;

/// A synthetic person: shoulder, arm lengths, and a tracker strapped 3 cm off the forearm axis,
/// turned against it.
struct Person {
  Side side = Side::kRight;
  Eigen::Vector3d shoulder_W{0.02, -0.19, 1.42};
  double upper = 0.29, axial = 0.22;       // shoulder-elbow; elbow to the axis point level with the tracker
  Eigen::Vector3d p_FT{0.03, 0.005, 0.0};  // the tracker origin in F (off the axis)
  Eigen::Matrix3d R_FT =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())).toRotationMatrix();

  ArmParams arm() const {
    ArmParams a;
    a.upper_arm = upper;
    a.forearm = axial;
    a.side = side;
    return a;
  }
  Pose tracker_W(const ArmAngles& q) const {
    const Pose F = tracker_pose(arm(), q);  // the forearm frame at the axis point, in S
    Pose X;
    X.R = F.R * R_FT;
    X.p = shoulder_W + F.p + F.R * p_FT;
    return X;
  }
  Eigen::Vector3d elbow_T() const { return R_FT.transpose() * (Eigen::Vector3d(0, 0, axial) - p_FT); }
};

/// The documented sequence: arm hanging, raised forward, raised sideways, elbow bends,
/// forearm twists — smooth, 100 Hz, with tracker noise (1 mm, 0.5 degree).
std::vector<CalibrationSample> sequence(const Person& p, double pos_noise, double rot_noise, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<ArmAngles> qs;
  auto segment = [&](ArmAngles a, ArmAngles b, int steps) {
    for (int k = 0; k < steps; ++k) {
      const double s = 0.5 - 0.5 * std::cos(kPi * k / steps);
      ArmAngles q;
      for (int i = 0; i < kArmDof; ++i) q[i] = a[i] + s * (b[i] - a[i]);
      qs.push_back(q);
    }
  };
  const ArmAngles hang{0, 0, 0, -0.1, 0, 0};
  segment(hang, {-1.3, 0, 0, -0.1, 0, 0}, 150);  // forward
  segment({-1.3, 0, 0, -0.1, 0, 0}, hang, 150);
  segment(hang, {0, -1.2, 0, -0.1, 0, 0}, 150);  // sideways
  segment({0, -1.2, 0, -0.1, 0, 0}, hang, 150);
  segment(hang, {-0.4, -0.2, 0.3, -2.0, 0, 0}, 150);  // elbow bend
  segment({-0.4, -0.2, 0.3, -2.0, 0, 0}, {-0.4, -0.2, 0.3, -1.2, 0, 0}, 100);
  segment({-0.4, -0.2, 0.3, -1.2, 0, 0}, {-0.4, -0.2, 0.3, -1.2, 1.2, 0}, 100);  // twists
  segment({-0.4, -0.2, 0.3, -1.2, 1.2, 0}, {-0.4, -0.2, 0.3, -1.2, -1.2, 0}, 200);
  std::vector<CalibrationSample> out;
  for (const auto& q : qs) {
    CalibrationSample s;
    s.X_WT = p.tracker_W(q);
    s.X_WT.p += pos_noise * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.X_WT.R =
        Eigen::AngleAxisd(rot_noise * n(rng), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized()).toRotationMatrix() * s.X_WT.R;
    out.push_back(s);
  }
  return out;
}

TEST(OperatorCalibration, RecoversShoulderAndLengthsFromNoisyTracking) {
  for (unsigned seed : {1u, 2u, 3u}) {
    Person p;
    const ArmCalibration c = calibrate_arm(sequence(p, 0.001, 0.5 * kPi / 180, seed));
    ASSERT_TRUE(c.ok) << (c.problems.empty() ? "" : c.problems.front());
    EXPECT_LT((c.arm.p_CS - p.shoulder_W).norm(), 0.005) << "shoulder centre within 5 mm";
    EXPECT_NEAR(c.arm.forearm(), p.elbow_T().norm(), 0.005) << "tracker-to-elbow length within 5 mm";
    EXPECT_NEAR(c.arm.upper_arm, p.upper, 0.005);
    EXPECT_TRUE(c.axis_from_twists);
    EXPECT_LT(std::acos(std::min(1.0, c.arm.axis_T.dot(p.R_FT.transpose() * Eigen::Vector3d::UnitZ()))), 3.0 * kPi / 180);
    EXPECT_NEAR(c.arm.mounting_offset(), p.p_FT.norm(), 0.006);
    EXPECT_LT(c.rms_m, 0.003);
    // the calibrated model retargets like the true one (forearm orientation within 1.5 degrees)
    OperatorModel est, truth;
    est.arms[0] = c.arm;
    truth.arms[0] = {p.shoulder_W, p.elbow_T(), p.R_FT.transpose() * Eigen::Vector3d::UnitZ(),
                     p.R_FT.transpose() * Eigen::Vector3d::UnitX(), p.upper};
    const Pose X = p.tracker_W({-0.6, 0.1, 0.3, -1.1, 0.5, 0.0});
    const RetargetResult a = retarget(est, 0, ArmParams{}, X, std::nullopt, {});
    const RetargetResult b = retarget(truth, 0, ArmParams{}, X, std::nullopt, {});
    EXPECT_LT(rotation_distance(a.X_ST.R, b.X_ST.R), 1.5 * kPi / 180);
    RecordProperty("shoulder_error_m_seed" + std::to_string(seed), testing::PrintToString((c.arm.p_CS - p.shoulder_W).norm()));
  }
}

TEST(OperatorCalibration, SaysWhenTheSequenceIsNotGoodEnough) {
  Person p;
  auto s = sequence(p, 0.001, 0.0, 1);
  s.resize(10);
  EXPECT_FALSE(calibrate_arm(s).ok);
  // only elbow bends, the upper arm still: the shoulder is not determined
  std::vector<CalibrationSample> bends;
  for (int k = 0; k < 200; ++k) bends.push_back({p.tracker_W({-0.4, -0.2, 0.3, -0.3 - 1.5 * k / 200.0, 0, 0}), std::nullopt});
  const ArmCalibration c = calibrate_arm(bends);
  EXPECT_FALSE(c.ok);
  EXPECT_FALSE(c.problems.empty());
}

OperatorModel model_of(const Person& p) {
  OperatorModel m;
  m.arms[0].p_CS = p.shoulder_W;
  m.arms[0].p_TE = p.elbow_T();
  m.arms[0].axis_T = p.R_FT.transpose() * Eigen::Vector3d::UnitZ();
  m.arms[0].upper_arm = p.upper;
  m.arms[0].x_T = p.R_FT.transpose() * Eigen::Vector3d::UnitX();
  return m;
}

TEST(Retargeting, PostureModeReproducesTheOperatorsPostureExactly) {
  Person p;  // 0.29 / 0.22 operator on a 0.30 / 0.25 robot
  const OperatorModel m = model_of(p);
  ArmParams robot;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> full(-kPi, kPi), roll(-1.4, 1.4), elbow(-2.8, -0.1);
  for (int n = 0; n < 5000; ++n) {
    const ArmAngles q{full(rng), roll(rng), full(rng), elbow(rng), full(rng), 0.0};
    const Pose X = p.tracker_W(q);
    const RetargetResult r = retarget(m, 0, robot, X, std::nullopt, {});
    const IkResult ik = solve_ik(robot, r.X_ST, {});
    ASSERT_EQ(ik.status, IkStatus::kOk) << "the retargeted pose is one the robot arm takes exactly";
    const ArmFrames f = forward_kinematics(robot, ik.q);
    const ArmFrames o = forward_kinematics(p.arm(), q);
    ASSERT_LE((f.elbow.p.normalized() - o.elbow.p.normalized()).norm(), 1e-9) << "upper-arm direction";
    ASSERT_LE((f.tracker.R - o.tracker.R).cwiseAbs().maxCoeff(), 1e-9) << "forearm orientation";
  }
}

TEST(Retargeting, PositionModeReachesScaledWristsAndClampsTheRest) {
  Person p;
  const OperatorModel m = model_of(p);
  ArmParams robot;
  const double k = (robot.upper_arm + robot.forearm) / (p.upper + p.axial);
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> full(-kPi, kPi), roll(-1.4, 1.4), elbow(-2.5, -0.2);
  int reached = 0, clamped = 0;
  for (int n = 0; n < 5000; ++n) {
    const ArmAngles q{full(rng), roll(rng), full(rng), elbow(rng), full(rng), 0.0};
    const Pose X = p.tracker_W(q);
    const Eigen::Vector3d wrist_op = forward_kinematics(p.arm(), q).tracker.p;  // from the shoulder
    RetargetOptions opt;
    opt.mode = RetargetMode::kPosition;
    const RetargetResult r = retarget(m, 0, robot, X, std::nullopt, opt);
    const IkResult ik = solve_ik(robot, r.X_ST, {});
    ASSERT_EQ(ik.status, IkStatus::kOk);
    const Eigen::Vector3d wrist = forward_kinematics(robot, ik.q).tracker.p;
    if (!r.clamped) {
      ++reached;
      ASSERT_LE((wrist - k * wrist_op).norm(), 1e-9);
    }
    // out of reach: on the workspace boundary, in the operator's direction
    opt.scale = 1.6 * k;
    const RetargetResult far = retarget(m, 0, robot, X, std::nullopt, opt);
    if (far.clamped) {
      ++clamped;
      const Eigen::Vector3d w = forward_kinematics(robot, solve_ik(robot, far.X_ST, {}).q).tracker.p;
      ASSERT_NEAR(w.norm(), robot.upper_arm + robot.forearm, 1e-5);
      ASSERT_LE((w.normalized() - wrist_op.normalized()).norm(), 1e-6);
    }
  }
  EXPECT_GT(reached, 4000);
  EXPECT_GT(clamped, 500);
}

TEST(Retargeting, ATorsoReferenceMovesTheShoulderWithTheOperator) {
  Person p;
  OperatorModel m = model_of(p);
  m.torso_reference = true;
  m.arms[0].p_CS = p.shoulder_W - Eigen::Vector3d(0, 0, 1.0);  // in a chest frame 1 m up
  const ArmAngles q{-0.5, 0.1, 0.2, -1.0, 0.3, 0.0};
  Pose chest;
  chest.p = Eigen::Vector3d(0, 0, 1.0);
  const RetargetResult still = retarget(m, 0, ArmParams{}, p.tracker_W(q), chest, {});
  // the operator leans and turns: chest and arm move together
  Pose moved;
  moved.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  moved.p = Eigen::Vector3d(0.1, 0.05, 1.0);
  Pose X = p.tracker_W(q);
  X.R = moved.R * X.R;
  X.p = moved.p + moved.R * (X.p - chest.p);
  const RetargetResult leaned = retarget(m, 0, ArmParams{}, X, moved, {});
  EXPECT_LE((leaned.X_ST.p - still.X_ST.p).norm(), 1e-12);
  EXPECT_LE((leaned.X_ST.R - still.X_ST.R).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace ulna::op
