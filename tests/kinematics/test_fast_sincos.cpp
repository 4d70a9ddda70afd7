// The chain IK's sincos against the C library's sin and cos: random angles of a few turns,
// the quadrant boundaries, large and non-finite arguments.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "kinematics/fast_sincos.hpp"

namespace {

using ulna::detail::sincos_fast;

void expect_close(double x, double tol_sin, double tol_cos) {
  double s, c;
  sincos_fast(x, &s, &c);
  ASSERT_LE(std::abs(s - std::sin(x)), tol_sin) << "sin(" << x << ")";
  ASSERT_LE(std::abs(c - std::cos(x)), tol_cos) << "cos(" << x << ")";
}
void expect_close(double x, double tol) { expect_close(x, tol, tol); }

TEST(FastSincos, MatchesTheCLibraryOnJointAngles) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> turns(-4 * std::numbers::pi, 4 * std::numbers::pi);
  std::uniform_real_distribution<double> small(-1e-3, 1e-3);
  for (int n = 0; n < 2000000; ++n) {
    expect_close(turns(rng), 4e-16);
    const double x = small(rng);
    expect_close(x, 4e-16 * std::abs(x), 4e-16);  // near zero the sine's error is relative
  }
}

TEST(FastSincos, QuadrantBoundariesLargeAndNonFinite) {
  for (int k = -64; k <= 64; ++k) {
    const double b = k * std::numbers::pi / 4;
    for (double x : {b, std::nextafter(b, 1e9), std::nextafter(b, -1e9)}) expect_close(x, 4e-16);
  }
  expect_close(0.0, 0.0);
  expect_close(9.9e4, 1e-15);
  expect_close(-9.9e4, 1e-15);
  expect_close(3e7, 0.0);  // beyond 1e5: the C library's own
  double s = 0, c = 0;
  sincos_fast(std::numeric_limits<double>::quiet_NaN(), &s, &c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  sincos_fast(std::numeric_limits<double>::infinity(), &s, &c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

}  // namespace
