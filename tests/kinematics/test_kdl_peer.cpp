// KDL as an independent reference: the same arm built as a KDL chain (axes mirrored for the
// left arm by hand, not by ulna's mirror code) has the same forward kinematics, and ulna's
// closed-form solutions are fixed points of KDL's iterative solver.
#include <gtest/gtest.h>

#include "arm_test_util.hpp"
#include "peers/kdl_arm.hpp"

namespace ulna::test {
namespace {

TEST(KdlPeer, ForwardKinematicsAgreeBothSides) {
  std::mt19937_64 rng(60);
  for (Side side : {Side::kRight, Side::kLeft}) {
    ArmParams a;
    a.side = side;
    a.upper_arm = 0.28;
    a.forearm = 0.26;
    peers::KdlArm kdl(a);
    for (int n = 0; n < 5000; ++n) {
      const ArmAngles q = random_branch_angles(rng, 0.0);
      const Pose X = tracker_pose(a, q), Y = kdl.fk(q);
      ASSERT_LE(position_error(X, Y), 1e-14);
      ASSERT_LE(rotation_error(X, Y), 1e-14);
    }
  }
}

TEST(KdlPeer, UlnaSolutionsAreKdlFixedPoints) {
  std::mt19937_64 rng(61);
  ArmParams a;
  peers::KdlArm kdl(a);
  for (int n = 0; n < 200; ++n) {
    const Pose X = tracker_pose(a, random_branch_angles(rng, 0.05));
    const IkResult r = solve_ik(a, X, {});
    ArmAngles q{};
    ASSERT_GE(kdl.ik(peers::KdlArm::Solver::kLma, X, r.q, q), 0);
    for (int i = 0; i < kTrackedDof; ++i) ASSERT_NEAR(q[i], r.q[i], 1e-9);
  }
}

}  // namespace
}  // namespace ulna::test
