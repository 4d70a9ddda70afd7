// The seed's errata (docs/kinematics.md, "Errata of the seed's equations"), each demonstrated: the seed's formula as printed fails where
// ulna's closed form (and the corrected reference) succeeds.
#include <gtest/gtest.h>

#include "arm_test_util.hpp"
#include "seed_reference.hpp"

namespace ulna::test {
namespace {

constexpr double e1 = 0.30, e2 = 0.25;

SeedPose to_seed(const Pose& X) {
  SeedPose S;
  for (int i = 0; i < 3; ++i) {
    S.p[i] = X.p[i];
    for (int j = 0; j < 3; ++j) S.R[i][j] = X.R(i, j);
  }
  return S;
}

// Erratum 1: eq. 7 has the wrong sign; eq. 8 then returns pi - |theta4|.
TEST(SeedErrata, Eq7HasTheWrongSignAndEq8ReturnsTheInteriorAngle) {
  std::mt19937_64 rng(100);
  ArmParams arm;
  for (int n = 0; n < 1000; ++n) {
    const ArmAngles q = random_branch_angles(rng, 0.05);
    const Pose X = tracker_pose(arm, q);
    const double pp = X.p.squaredNorm();
    const double c4 = std::cos(q[kElbow]);
    EXPECT_NEAR(pp, e1 * e1 + e2 * e2 + 2 * e1 * e2 * c4, 1e-14);      // corrected
    const double seed_eq7_rhs = e1 * e1 + e2 * e2 - 2 * e1 * e2 * c4;  // as printed
    EXPECT_NEAR(pp - seed_eq7_rhs, 4 * e1 * e2 * c4, 1e-14);
    const double seed_eq8 = std::acos((e1 * e1 + e2 * e2 - pp) / (2 * e1 * e2));
    EXPECT_NEAR(seed_eq8, kPi - std::abs(q[kElbow]), 1e-7);
  }
  // A straight arm (|p| = e1 + e2): the seed's eq. 8 says "fully folded".
  const Pose straight = tracker_pose(arm, ArmAngles{});
  const double pp = straight.p.squaredNorm();
  EXPECT_NEAR(std::acos(std::clamp((e1 * e1 + e2 * e2 - pp) / (2 * e1 * e2), -1.0, 1.0)), kPi, 1e-6);
  EXPECT_NEAR(solve_ik(arm, straight, {}).q[kElbow], 0.0, 1e-12);
}

// Erratum 2: eq. 6's tan^-1(x4 / z4) loses the quadrant of theta1.
TEST(SeedErrata, Eq6LosesTheQuadrantOfTheta1) {
  ArmParams arm;
  for (double q1 : {-2.5, -2.0, 1.8, 2.9}) {  // upper arm raised above the horizontal
    const ArmAngles q{q1, 0.2, 0.3, -0.9, 0.1, 0.0};
    const Eigen::Vector3d elbow = elbow_position(arm, q);
    const double seed = std::atan(elbow.x() / elbow.z());
    EXPECT_GT(std::abs(angle_diff(seed, q1)), 1.0) << "q1 = " << q1;
    EXPECT_NEAR(std::atan2(-elbow.x(), -elbow.z()), q1, 1e-12);
    EXPECT_NEAR(solve_ik(arm, tracker_pose(arm, q), {}).q[kShoulderPitch], q1, 1e-12);
  }
}

// Erratum 3: eqs. 10 and 13 use sin^-1 and cos^-1, each one of two candidates.
TEST(SeedErrata, Eq10AndEq13LoseSigns) {
  ArmParams arm;
  // theta3 with cos(theta3) < 0: sin^-1 returns pi - theta3.
  {
    const ArmAngles q{-0.5, 0.2, 2.4, -0.9, 0.1, 0.0};
    const Pose X = tracker_pose(arm, q);
    const double C2 = std::cos(q[1]), S2 = std::sin(q[1]), C4 = std::cos(q[3]), S4 = std::sin(q[3]);
    const double a21 = -C2 * S4 * e2, a22 = S2 * (C4 * e2 + e1);
    const double seed_th3 = std::asin((X.p.y() - a22) / a21);
    EXPECT_NEAR(seed_th3, kPi - q[2], 1e-9);
    EXPECT_NEAR(solve_ik(arm, X, {}).q[kShoulderYaw], q[2], 1e-12);
  }
  // theta5 < 0: cos^-1 returns -theta5.
  {
    const ArmAngles q{-0.5, 0.2, 0.3, -0.9, -1.1, 0.0};
    const Pose X = tracker_pose(arm, q);
    const double C1 = std::cos(q[0]), S1 = std::sin(q[0]), C2 = std::cos(q[1]), S2 = std::sin(q[1]);
    const double C3 = std::cos(q[2]), S3 = std::sin(q[2]), C4 = std::cos(q[3]), S4 = std::sin(q[3]);
    const double b11 = C1 * C3 * C4 + S1 * S2 * S3 * C4 - S1 * C2 * S4, b12 = -C1 * S3 + S1 * S2 * C3;
    const double b21 = C2 * S3 * C4 + S2 * S4, b22 = C2 * C3;
    const double seed_th5 = std::acos((X.R(0, 0) * b22 - X.R(1, 0) * b12) / (b11 * b22 - b12 * b21));
    EXPECT_NEAR(seed_th5, 1.1, 1e-9);
    EXPECT_NEAR(solve_ik(arm, X, {}).q[kForearmRoll], -1.1, 1e-12);
  }
}

// Erratum 4: eqs. 9-13 divide by coefficients that vanish at the singular configurations.
TEST(SeedErrata, Eqs9To13DivideByZeroAtSingularities) {
  ArmParams arm;
  // straight elbow: a21 = -C2 S4 e2 = 0
  {
    const ArmAngles q{-0.5, 0.2, 0.3, 0.0, 0.4, 0.0};
    const Pose X = tracker_pose(arm, q);
    const double a21 = -std::cos(q[1]) * std::sin(q[3]) * e2;
    EXPECT_EQ(a21, 0.0);
    const auto ref = seed_ik_corrected(e1, e2, to_seed(X));  // even the corrected seed method fails here
    bool seed_ok = true;
    for (double v : ref) seed_ok = seed_ok && std::isfinite(v);
    if (seed_ok) {
      ArmAngles qs{ref[0], ref[1], ref[2], ref[3], ref[4], 0.0};
      seed_ok = rotation_error(tracker_pose(arm, qs), X) < 1e-6;
    }
    EXPECT_FALSE(seed_ok) << "the seed's division by a21 = 0 should not give a usable answer";
    const IkResult r = solve_ik(arm, X, {});
    EXPECT_TRUE(all_finite(r));
    EXPECT_LE(rotation_error(tracker_pose(arm, r.q), X), 1e-12);
  }
  // upper arm along Y (cos q2 = 0): a21 vanishes again, and q1 is undetermined
  {
    const ArmAngles q{-0.5, kPi / 2, 0.3, -0.8, 0.4, 0.0};
    const double a21 = -std::cos(q[1]) * std::sin(q[3]) * e2;  // eq. 10 divides by this
    EXPECT_LT(std::abs(a21), 1e-16);
    const Pose X = tracker_pose(arm, q);
    const IkResult r = solve_ik(arm, X, {});
    EXPECT_TRUE(all_finite(r));
    EXPECT_LE(position_error(tracker_pose(arm, r.q), X), 1e-9);
    EXPECT_LE(rotation_error(tracker_pose(arm, r.q), X), 1e-9);
  }
}

}  // namespace
}  // namespace ulna::test
