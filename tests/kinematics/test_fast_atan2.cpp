// The IK's atan2 against the C library's, on every quadrant, every reduction range, and edges.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "kinematics/fast_atan2.hpp"

namespace {

using ulna::detail::atan2_fast;

TEST(FastAtan2, MatchesStdAtan2ToAFewUlp) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> logscale(-12.0, 12.0);
  double worst = 0;
  for (int n = 0; n < 2000000; ++n) {
    double y = u(rng), x = u(rng);
    if (n % 3 == 0) y *= std::pow(10.0, logscale(rng));
    if (n % 5 == 0) x *= std::pow(10.0, logscale(rng));
    const double ref = std::atan2(y, x);
    worst = std::max(worst, std::abs(atan2_fast(y, x) - ref));
    ASSERT_LE(std::abs(atan2_fast(y, x) - ref), 1e-15) << "y = " << y << ", x = " << x;
  }
  RecordProperty("worst_abs_error", testing::PrintToString(worst));
}

TEST(FastAtan2, RangeBoundariesAndEdges) {
  const double inf = std::numeric_limits<double>::infinity();
  for (double r : {0.0, 1e-300, 0.66, 0.6600000000000001, 1.0, 2.414213562373095, 2.4142135623730954, 1e300}) {
    for (double sx : {1.0, -1.0}) {
      for (double sy : {1.0, -1.0}) {
        EXPECT_NEAR(atan2_fast(sy * r, sx), std::atan2(sy * r, sx), 1e-15) << r;
        EXPECT_NEAR(atan2_fast(sx, sy * r), std::atan2(sx, sy * r), 1e-15) << r;
      }
    }
  }
  EXPECT_EQ(atan2_fast(0.0, 0.0), std::atan2(0.0, 0.0));
  EXPECT_EQ(atan2_fast(0.0, -0.0), std::atan2(0.0, -0.0));
  EXPECT_EQ(atan2_fast(-0.0, -1.0), std::atan2(-0.0, -1.0));
  EXPECT_EQ(atan2_fast(1.0, inf), std::atan2(1.0, inf));
  EXPECT_TRUE(std::isnan(atan2_fast(std::nan(""), 1.0)));
}

TEST(FastAtan2, CoarseIsWithinItsBound) {
  using ulna::detail::atan2_coarse;
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0;
  for (int n = 0; n < 2000000; ++n) {
    const double y = u(rng), x = u(rng);
    worst = std::max(worst, std::abs(atan2_coarse(y, x) - std::atan2(y, x)));
  }
  EXPECT_LE(worst, 1e-5);  // what it promises (a Newton start needs no more)
  for (double y : {0.0, 1.0, -1.0}) {
    for (double x : {0.0, 1.0, -1.0}) EXPECT_NEAR(atan2_coarse(y, x), std::atan2(y, x), 1e-5) << y << ", " << x;
  }
  EXPECT_TRUE(std::isnan(atan2_coarse(std::nan(""), 1.0)));
  RecordProperty("coarse_worst_abs_error", testing::PrintToString(worst));
}

}  // namespace
