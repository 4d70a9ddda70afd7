// The seed's arm: forward kinematics, the elbow-first inverse, singularities, limits, bad input.
#include <gtest/gtest.h>

#include "arm_test_util.hpp"
#include "seed_reference.hpp"

namespace ulna::test {
namespace {

class BothSides : public ::testing::TestWithParam<Side> {
 protected:
  ArmParams arm() const {
    ArmParams a;
    a.side = GetParam();
    return a;
  }
};

INSTANTIATE_TEST_SUITE_P(Arm, BothSides, ::testing::Values(Side::kRight, Side::kLeft),
                         [](const auto& info) { return std::string(to_string(info.param)); });

// --- forward kinematics ------------------------------------------------------------------

TEST(ForwardKinematics, MatchesSeedEquation2EntryByEntry) {
  std::mt19937_64 rng(1);
  ArmParams arm;
  arm.upper_arm = 0.31;
  arm.forearm = 0.27;
  for (int n = 0; n < 20000; ++n) {
    const ArmAngles q = random_branch_angles(rng, 0.0);
    const Pose X = tracker_pose(arm, q);
    const SeedPose S = seed_eq2(arm.upper_arm, arm.forearm, q.data());
    for (int r = 0; r < 3; ++r) {
      ASSERT_NEAR(X.p[r], S.p[r], 1e-14) << "p[" << r << "]";
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(X.R(r, c), S.R[r][c], 1e-14) << "R(" << r << "," << c << ")";
    }
  }
}

TEST(ForwardKinematics, HangsStraightDownAtZero) {
  ArmParams arm;
  const ArmFrames f = forward_kinematics(arm, ArmAngles{});
  EXPECT_TRUE(f.elbow.p.isApprox(Eigen::Vector3d(0, 0, -0.30)));
  EXPECT_TRUE(f.tracker.p.isApprox(Eigen::Vector3d(0, 0, -0.55)));
  EXPECT_TRUE(f.tracker.R.isIdentity());
}

TEST(ForwardKinematics, NegativeElbowBendsTheForearmForward) {
  ArmParams arm;
  const ArmFrames f = forward_kinematics(arm, ArmAngles{0, 0, 0, -kPi / 2, 0, 0});
  EXPECT_NEAR(f.tracker.p.x(), 0.25, 1e-15);
  EXPECT_NEAR(f.tracker.p.z(), -0.30, 1e-15);
  // and a negative shoulder pitch raises the upper arm forward
  const ArmFrames g = forward_kinematics(arm, ArmAngles{-kPi / 2, 0, 0, 0, 0, 0});
  EXPECT_NEAR(g.elbow.p.x(), 0.30, 1e-15);
}

TEST_P(BothSides, FramesAreConsistent) {
  std::mt19937_64 rng(2);
  const ArmParams a = arm();
  for (int n = 0; n < 1000; ++n) {
    const ArmAngles q = random_branch_angles(rng, 0.0);
    const ArmFrames f = forward_kinematics(a, q);
    EXPECT_NEAR(f.elbow.p.norm(), a.upper_arm, 1e-14);
    EXPECT_NEAR((f.tracker.p - f.elbow.p).norm(), a.forearm, 1e-14);
    // the tracker z axis points from the wrist back toward the elbow
    EXPECT_TRUE((f.tracker.p + a.forearm * f.tracker.R.col(2)).isApprox(f.elbow.p, 1e-12));
    EXPECT_TRUE(elbow_position(a, q).isApprox(f.elbow.p, 1e-13));
    EXPECT_NEAR(f.hand.R.determinant(), 1.0, 1e-12);
  }
}

// --- the mirror convention (docs/kinematics.md, "Forward kinematics": the left arm) -------------------------------------------------------

TEST(Mirror, LeftIsTheMirrorImageOfRight) {
  std::mt19937_64 rng(3);
  ArmParams right, left;
  left.side = Side::kLeft;
  const Eigen::Matrix3d M = mirror_xz();
  for (int n = 0; n < 10000; ++n) {
    const ArmAngles q = random_branch_angles(rng, 0.0);
    const ArmFrames fr = forward_kinematics(right, q), fl = forward_kinematics(left, q);
    const Pose* r[] = {&fr.shoulder_pitch, &fr.shoulder_roll, &fr.upper_arm, &fr.elbow, &fr.forearm, &fr.tracker, &fr.hand};
    const Pose* l[] = {&fl.shoulder_pitch, &fl.shoulder_roll, &fl.upper_arm, &fl.elbow, &fl.forearm, &fl.tracker, &fl.hand};
    for (int i = 0; i < 7; ++i) {
      ASSERT_LE((l[i]->p - M * r[i]->p).norm(), 1e-15);
      ASSERT_LE((l[i]->R - M * r[i]->R * M).cwiseAbs().maxCoeff(), 1e-15);
    }
    // and IK_left(p, R) = IK_right(M p, M R M)
    Pose Xm;
    Xm.p = M * fl.tracker.p;
    Xm.R = M * fl.tracker.R * M;
    const IkResult il = solve_ik(left, fl.tracker, {}), ir = solve_ik(right, Xm, {});
    for (int i = 0; i < kTrackedDof; ++i) ASSERT_EQ(il.q[i], ir.q[i]);
    ASSERT_LE((il.p_SE_S - M * ir.p_SE_S).norm(), 1e-15);
  }
}

// --- round trips ---------------------------------------------------------------------------

TEST_P(BothSides, AnglesRoundTripExactlyAndAgreeWithTheSeedReference) {
  std::mt19937_64 rng(GetParam() == Side::kRight ? 10 : 11);
  const ArmParams a = arm();
  const Eigen::Matrix3d M = mirror_xz();
  double worst = 0, worst_ref = 0;
  for (int n = 0; n < 100000; ++n) {
    const ArmAngles q = random_branch_angles(rng, 0.05);
    const Pose X = tracker_pose(a, q);
    const IkResult r = solve_ik(a, X, {});
    ASSERT_EQ(r.status, IkStatus::kOk) << "n = " << n;
    // the independent reference works on the right arm: mirror the left arm's pose
    SeedPose S;
    const Eigen::Matrix3d R = a.side == Side::kRight ? X.R : Eigen::Matrix3d(M * X.R * M);
    const Eigen::Vector3d p = a.side == Side::kRight ? X.p : Eigen::Vector3d(M * X.p);
    for (int i = 0; i < 3; ++i) {
      S.p[i] = p[i];
      for (int j = 0; j < 3; ++j) S.R[i][j] = R(i, j);
    }
    const auto ref = seed_ik_corrected(a.upper_arm, a.forearm, S);
    for (int i = 0; i < kTrackedDof; ++i) {
      worst = std::max(worst, std::abs(angle_diff(r.q[i], q[i])));
      worst_ref = std::max(worst_ref, std::abs(angle_diff(r.q[i], ref[i])));
    }
    ASSERT_LE(worst, 1e-9) << "n = " << n;
    ASSERT_LE(worst_ref, 1e-9) << "n = " << n;
    // unique branch
    ASSERT_LE(r.q[kElbow], 0.0);
    ASSERT_LE(std::abs(r.q[kShoulderRoll]), kPi / 2);
    ASSERT_LE((r.p_SE_S - elbow_position(a, q)).norm(), 1e-13);
  }
  RecordProperty("worst_angle_error_rad", testing::PrintToString(worst));
  RecordProperty("worst_reference_difference_rad", testing::PrintToString(worst_ref));
}

TEST_P(BothSides, PosesRoundTripTo1e12) {
  std::mt19937_64 rng(GetParam() == Side::kRight ? 20 : 21);
  const ArmParams a = arm();
  ArmIkSolver solver(a);
  for (int n = 0; n < 100000; ++n) {
    const Pose X = tracker_pose(a, random_branch_angles(rng, 0.0));
    const IkResult r = solver.solve(X);
    ASSERT_NE(r.status, IkStatus::kInvalidInput);
    const Pose Y = tracker_pose(a, r.q);
    ASSERT_LE(position_error(X, Y), 1e-12) << "n = " << n;
    ASSERT_LE(rotation_error(X, Y), 1e-12) << "n = " << n;
  }
}

// --- singular configurations ---------------------------------------------------------------

TEST_P(BothSides, StraightElbowKeepsThePreviousShoulderYaw) {
  std::mt19937_64 rng(30);
  const ArmParams a = arm();
  for (int n = 0; n < 10000; ++n) {
    ArmAngles q = random_branch_angles(rng, 0.05);
    q[kElbow] = 0.0;
    const Pose X = tracker_pose(a, q);
    ArmAngles prev = random_branch_angles(rng, 0.05);
    const IkResult r = solve_ik(a, X, prev);
    ASSERT_TRUE(all_finite(r));
    ASSERT_EQ(r.status, IkStatus::kSingular);
    ASSERT_TRUE(r.flags & kFlagSingularElbow);
    ASSERT_EQ(r.q[kShoulderYaw], prev[kShoulderYaw]);
    const Pose Y = tracker_pose(a, r.q);
    ASSERT_LE(position_error(X, Y), 1e-9);
    ASSERT_LE(rotation_error(X, Y), 1e-9);
  }
}

TEST_P(BothSides, UpperArmAlongYKeepsThePreviousShoulderPitch) {
  std::mt19937_64 rng(31);
  const ArmParams a = arm();
  for (int n = 0; n < 10000; ++n) {
    ArmAngles q = random_branch_angles(rng, 0.05);
    q[kShoulderRoll] = (n % 2 ? 1 : -1) * kPi / 2;
    const Pose X = tracker_pose(a, q);
    ArmAngles prev = random_branch_angles(rng, 0.05);
    const IkResult r = solve_ik(a, X, prev);
    ASSERT_TRUE(all_finite(r));
    ASSERT_TRUE(r.flags & kFlagSingularShoulder);
    ASSERT_EQ(r.q[kShoulderPitch], prev[kShoulderPitch]);
    const Pose Y = tracker_pose(a, r.q);
    ASSERT_LE(position_error(X, Y), 1e-9);
    ASSERT_LE(rotation_error(X, Y), 1e-9);
  }
}

TEST_P(BothSides, BothSingularitiesAtOnce) {
  const ArmParams a = arm();
  for (double q1 : {-2.0, 0.0, 0.7}) {
    for (double q35 : {-1.0, 0.5}) {
      const ArmAngles q{q1, kPi / 2, 0.3, 0.0, q35, 0.0};
      const Pose X = tracker_pose(a, q);
      const ArmAngles prev{0.1, 1.2, -0.4, -0.2, 0.0, 0.0};
      const IkResult r = solve_ik(a, X, prev);
      ASSERT_TRUE(all_finite(r));
      EXPECT_EQ(r.flags & (kFlagSingularElbow | kFlagSingularShoulder), kFlagSingularElbow | kFlagSingularShoulder);
      const Pose Y = tracker_pose(a, r.q);
      EXPECT_LE(position_error(X, Y), 1e-9);
      EXPECT_LE(rotation_error(X, Y), 1e-9);
    }
  }
}

TEST_P(BothSides, NearSingularInputsStayExactAndFinite) {
  std::mt19937_64 rng(32);
  const ArmParams a = arm();
  for (double eps : {1e-4, 1e-6, 1e-8, 1e-9, 3e-10, 1e-10, 1e-12, 1e-15}) {
    for (int n = 0; n < 2000; ++n) {
      ArmAngles q = random_branch_angles(rng, 0.05);
      if (n % 2) {
        q[kElbow] = -eps;
      } else {
        q[kShoulderRoll] = (n % 4 ? 1 : -1) * (kPi / 2 - eps);
      }
      const Pose X = tracker_pose(a, q);
      const IkResult r = solve_ik(a, X, random_branch_angles(rng));
      ASSERT_TRUE(all_finite(r)) << "eps = " << eps;
      const Pose Y = tracker_pose(a, r.q);
      ASSERT_LE(position_error(X, Y), 1e-9) << "eps = " << eps;
      ASSERT_LE(rotation_error(X, Y), 1e-9) << "eps = " << eps;
    }
  }
}

TEST_P(BothSides, ContinuousThroughTheStraightElbow) {
  const ArmParams a = arm();
  ArmIkSolver solver(a, {-0.4, 0.2, 0.6, -0.3, 0.1, 0.0});
  ArmAngles last = solver.previous();
  // The elbow straightens and bends again while the forearm rolls: q4 passes exactly 0.
  const int steps = 2001;
  double max_step = 0;
  for (int k = 0; k < steps; ++k) {
    const double s = static_cast<double>(k) / (steps - 1);  // 0..1
    const ArmAngles q{-0.4, 0.2, 0.6, -0.3 * std::abs(1 - 2 * s), 0.1 + 0.8 * s, 0.0};
    const IkResult r = solver.solve(tracker_pose(a, q));
    ASSERT_TRUE(all_finite(r));
    for (int i = 0; i < kTrackedDof; ++i) {
      max_step = std::max(max_step, std::abs(r.q[i] - last[i]));
      ASSERT_NEAR(r.q[i], q[i], 1e-9) << "k = " << k << " joint " << i;
    }
    last = r.q;
  }
  EXPECT_LE(max_step, 1e-3);  // the path moves 0.8 / 2000 = 4e-4 rad per step at most
}

TEST_P(BothSides, ContinuousThroughTheShoulderSingularity) {
  const ArmParams a = arm();
  ArmIkSolver solver(a, {0.3, 1.2, 0.2, -0.8, 0.1, 0.0});
  const int steps = 2001;
  for (int k = 0; k < steps; ++k) {
    const double s = static_cast<double>(k) / (steps - 1);
    // q2 rises to exactly pi/2 and comes back while the forearm moves
    const double q2 = kPi / 2 - 0.4 * std::abs(1 - 2 * s);
    const ArmAngles q{0.3, q2, 0.2 + 0.3 * s, -0.8, 0.1, 0.0};
    const IkResult r = solver.solve(tracker_pose(a, q));
    ASSERT_TRUE(all_finite(r));
    for (int i = 0; i < kTrackedDof; ++i) ASSERT_NEAR(r.q[i], q[i], 1e-7) << "k = " << k << " joint " << i;
  }
}

// --- input no arm can take --------------------------------------------------------------------

TEST_P(BothSides, InconsistentInputUsesTheElbowDirectionAndReportsTheResidual) {
  std::mt19937_64 rng(40);
  const ArmParams a = arm();
  for (double delta : {-0.05, -0.01, 0.02, 0.10}) {
    for (int n = 0; n < 1000; ++n) {
      const ArmAngles q = random_branch_angles(rng, 0.05);
      Pose X = tracker_pose(a, q);
      const Eigen::Vector3d u = elbow_position(a, q).normalized();
      X.p += delta * u;  // the measured elbow is delta further out than e1
      const IkResult r = solve_ik(a, X, {});
      ASSERT_EQ(r.status, IkStatus::kInconsistent);
      ASSERT_NEAR(r.residual, delta, 1e-12);
      ASSERT_LE((r.p_SE_S - a.upper_arm * u).norm(), 1e-12);  // same direction, on the sphere
      // orientation is honoured exactly; only the position is off, by delta along u
      const Pose Y = tracker_pose(a, r.q);
      ASSERT_LE(rotation_error(X, Y), 1e-12);
      ASSERT_LE((X.p - Y.p - delta * u).norm(), 1e-12);
    }
  }
}

TEST_P(BothSides, ElbowAtTheShoulderIsInconsistentAndFinite) {
  const ArmParams a = arm();
  Pose X;
  X.R = rot_y(-0.7) * rot_z(0.3);
  X.p = -a.forearm * X.R.col(2);  // puts the "elbow" at the shoulder centre
  const ArmAngles prev{-0.2, 0.1, 0.3, -1.0, 0.2, 0.0};
  const IkResult r = solve_ik(a, X, prev);
  EXPECT_TRUE(all_finite(r));
  EXPECT_EQ(r.status, IkStatus::kInconsistent);
  EXPECT_NEAR(r.residual, -a.upper_arm, 1e-15);
  EXPECT_EQ(r.q[kShoulderPitch], prev[kShoulderPitch]);
  EXPECT_EQ(r.q[kShoulderRoll], prev[kShoulderRoll]);
  EXPECT_LE(rotation_error(X, tracker_pose(a, r.q)), 1e-12);
}

// --- bad input -------------------------------------------------------------------------------

TEST_P(BothSides, BadInputIsRejectedAndLeavesThePreviousSolution) {
  const ArmParams a = arm();
  const ArmAngles prev{-0.2, 0.1, 0.3, -1.0, 0.2, 0.4};
  const Pose good = tracker_pose(a, prev);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<std::pair<std::string, Pose>> bad;
  Pose X = good;
  X.p.x() = nan;
  bad.emplace_back("NaN position", X);
  X = good;
  X.p.z() = -inf;
  bad.emplace_back("Inf position", X);
  X = good;
  X.R(1, 2) = nan;
  bad.emplace_back("NaN rotation", X);
  X = good;
  X.R(0, 0) = inf;
  bad.emplace_back("Inf rotation", X);
  X = good;
  X.R *= 1.01;
  bad.emplace_back("scaled rotation", X);
  X = good;
  X.R.col(1) = X.R.col(0);
  bad.emplace_back("repeated axis", X);
  X = good;
  X.R.col(2) = -X.R.col(2);
  bad.emplace_back("reflection", X);
  X = good;
  X.R.setZero();
  bad.emplace_back("zero rotation", X);
  ArmIkSolver solver(a, prev);
  for (const auto& [what, Xb] : bad) {
    EXPECT_NE(validate_pose(Xb), nullptr) << what;
    const IkResult r = solver.solve(Xb);
    EXPECT_EQ(r.status, IkStatus::kInvalidInput) << what;
    EXPECT_EQ(r.flags, kFlagInvalid) << what;
    EXPECT_EQ(r.q, prev) << what;
    EXPECT_EQ(solver.previous(), prev) << what;
  }
  ArmParams broken = a;
  broken.upper_arm = -0.3;
  EXPECT_EQ(solve_ik(broken, good, prev).status, IkStatus::kInvalidInput);
}

TEST(Validation, MessagesSayWhy) {
  Pose X;
  X.p.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STREQ(validate_pose(X), "position is not finite");
  X = Pose{};
  X.R(0, 1) = 0.5;
  EXPECT_STREQ(validate_pose(X), "rotation is not orthonormal");
  X = Pose{};
  X.R(2, 2) = -1;
  X.R(1, 1) = 1;
  EXPECT_STREQ(validate_pose(X), "rotation is a reflection (det < 0)");
  EXPECT_EQ(validate_pose(Pose{}), nullptr);
}

// --- joint limits -----------------------------------------------------------------------------

TEST_P(BothSides, ClampsToLimitsAndSaysWhich) {
  ArmParams a = arm();
  a.limits = JointLimits::human();
  const ArmAngles q{-0.5, 0.2, 0.3, -3.0, 0.1, 0.0};  // elbow folded beyond 150 degrees
  const IkResult r = solve_ik(a, tracker_pose(a, q), {});
  EXPECT_EQ(r.status, IkStatus::kClamped);
  EXPECT_EQ(r.clamped_mask, 1u << kElbow);
  EXPECT_DOUBLE_EQ(r.q[kElbow], a.limits.lower[kElbow]);
  EXPECT_NEAR(r.q[kShoulderPitch], q[kShoulderPitch], 1e-12);
  // every returned angle is within the limits, for any pose
  std::mt19937_64 rng(50);
  for (int n = 0; n < 20000; ++n) {
    const IkResult s = solve_ik(a, tracker_pose(a, random_branch_angles(rng, 0.0)), {});
    for (int i = 0; i < kTrackedDof; ++i) {
      ASSERT_GE(s.q[i], a.limits.lower[i]);
      ASSERT_LE(s.q[i], a.limits.upper[i]);
    }
    ASSERT_EQ(s.clamped_mask != 0, s.status == IkStatus::kClamped);
  }
}

TEST(Limits, WideLimitsPickTheRepresentativeNearestThePrevious) {
  ArmParams a;
  a.limits.lower[kForearmRoll] = -4.0;
  a.limits.upper[kForearmRoll] = 4.0;
  const ArmAngles q{-0.5, 0.2, 0.3, -1.0, 3.1, 0.0};
  const Pose X = tracker_pose(a, q);
  ArmAngles prev = q;
  prev[kForearmRoll] = 3.0;
  EXPECT_NEAR(solve_ik(a, X, prev).q[kForearmRoll], 3.1, 1e-12);
  prev[kForearmRoll] = -3.0;
  EXPECT_NEAR(solve_ik(a, X, prev).q[kForearmRoll], 3.1 - 2 * kPi, 1e-12);
}

TEST(Limits, TheDefaultBranchClampsNothing) {
  std::mt19937_64 rng(51);
  ArmParams a;
  for (int n = 0; n < 20000; ++n) {
    const IkResult r = solve_ik(a, tracker_pose(a, random_branch_angles(rng, 0.0)), {});
    ASSERT_EQ(r.clamped_mask, 0);
  }
}

TEST(Names, JointNamesFollowTheConvention) {
  EXPECT_EQ(kArmJointSuffix[kShoulderPitch], "shoulder_pitch");
  EXPECT_EQ(kArmJointSuffix[kElbow], "elbow");
  EXPECT_EQ(kArmJointSuffix[kWristPitch], "wrist_pitch");
  EXPECT_EQ(to_string(IkStatus::kInconsistent), "inconsistent");
}

}  // namespace
}  // namespace ulna::test
