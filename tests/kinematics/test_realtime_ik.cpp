// The kinematics are real-time safe: no allocation (global operator new counted, Eigen's
// runtime malloc check on) and no exceptions (noexcept checked at compile time).
#include <gtest/gtest.h>

#include <random>

#include "arm_test_util.hpp"
#include "support/allocation_counter.hpp"

namespace ulna::test {
namespace {

static_assert(noexcept(solve_ik(std::declval<const ArmParams&>(), std::declval<const Pose&>(),
                                std::declval<const ArmAngles&>())));
static_assert(noexcept(forward_kinematics(std::declval<const ArmParams&>(), std::declval<const ArmAngles&>())));
static_assert(noexcept(std::declval<ArmIkSolver&>().solve(std::declval<const Pose&>())));

TEST(RealTime, IkAndFkAllocateNothing) {
  std::mt19937_64 rng(7);
  std::vector<Pose> poses;
  for (int n = 0; n < 4000; ++n) {
    ArmAngles q = random_branch_angles(rng, 0.0);
    if (n % 10 == 0) q[kElbow] = 0.0;  // singular branches too
    if (n % 15 == 0) q[kShoulderRoll] = kPi / 2;
    Pose X = tracker_pose(ArmParams{}, q);
    if (n % 7 == 0) X.p *= 1.1;                                           // inconsistent
    if (n % 13 == 0) X.p.x() = std::numeric_limits<double>::quiet_NaN();  // invalid
    poses.push_back(X);
  }
  ArmParams right, left;
  left.side = Side::kLeft;
  left.limits = JointLimits::human();
  ArmIkSolver sr(right), sl(left);
  double sink = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  AllocationScope scope;
  for (const Pose& X : poses) {
    sink += sr.solve(X).q[0] + sl.solve(X).q[1];
    sink += forward_kinematics(left, sr.previous()).hand.p.x();
  }
  const long allocated = scope.count();
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(allocated, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(RealTime, TheAllocationCounterWorks) {
  AllocationScope scope;
  std::vector<int> v(100);
  asm volatile("" : : "r"(v.data()) : "memory");  // keep the allocation
  EXPECT_GE(scope.count(), 1);
}

}  // namespace
}  // namespace ulna::test
