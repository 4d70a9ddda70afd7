// The one percentile definition (nearest rank) and the bounded histogram that stands in for
// a long measurement's values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "ulna/stats.hpp"

namespace ulna {
namespace {

TEST(Stats, QuantileIsTheNearestRank) {
  EXPECT_EQ(quantile({3, 1, 2}, 0.5), 2);
  EXPECT_EQ(quantile({4, 1, 3, 2}, 0.5), 3) << "index round(1.5) = 2: the upper middle value";
  EXPECT_EQ(quantile({4, 1, 3, 2}, 0.0), 1);
  EXPECT_EQ(quantile({4, 1, 3, 2}, 1.0), 4);
  std::vector<double> v(1000);
  for (int i = 0; i < 1000; ++i) v[i] = 999 - i;
  EXPECT_EQ(quantile(v, 0.99), 989) << "index round(0.99 * 999) = 989";
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
}

TEST(Stats, TheHistogramIsWithinAQuarterPercentOfTheExactQuantile) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> cycle_us(std::log(15.0), 0.5);  // like cycle times, with a long tail
  std::vector<double> exact;
  LogHistogram h;
  for (int i = 0; i < 200000; ++i) {
    const double v = cycle_us(rng);
    exact.push_back(v);
    h.add(v);
  }
  EXPECT_EQ(h.count(), 200000);
  for (double q : {0.01, 0.25, 0.5, 0.9, 0.99, 0.999}) {
    const double e = quantile(exact, q);
    EXPECT_LE(std::abs(h.quantile(q) - e), 0.0025 * e) << q;
  }
  EXPECT_EQ(h.max(), *std::max_element(exact.begin(), exact.end())) << "exact";
  EXPECT_EQ(h.min(), *std::min_element(exact.begin(), exact.end()));
  EXPECT_EQ(h.quantile(1.0), h.max());
  EXPECT_LE(sizeof(LogHistogram), 33000u) << "fixed memory however many values";
}

TEST(Stats, TheHistogramCopesWithValuesOutsideItsRangeAndWithNothing) {
  LogHistogram h;
  EXPECT_TRUE(std::isnan(h.quantile(0.5)));
  h.add(-5.0);
  h.add(std::nan(""));
  h.add(1e12);
  h.add(0.0);
  EXPECT_EQ(h.count(), 4);
  EXPECT_EQ(h.max(), 1e12);
  EXPECT_EQ(h.min(), -5.0);
  EXPECT_GE(h.quantile(0.5), -5.0);
  EXPECT_LE(h.quantile(0.5), 1e12);
}

}  // namespace
}  // namespace ulna
