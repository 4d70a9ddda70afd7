// ulna — the one percentile definition of every report and benchmark, and a bounded
// histogram for measurements that run for hours.
//
// Percentiles are **nearest rank**: the q-quantile (0 <= q <= 1) of n values is the value at
// index round(q (n - 1)) of the values sorted; q = 0.5 is the median (the upper of the two
// middle values when n is even, by rounding half away from zero), q = 1 the maximum. Every
// "median", "p99" and "max" in ulna's reports, benches and README is this.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace ulna {

/// The q-quantile of v (nearest rank); NaN for an empty v.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto k = static_cast<std::size_t>(std::lround(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// A bounded stand-in for the vector of a long measurement's values (cycle times, latencies):
/// fixed memory (32 KiB) however long it runs, no allocation after construction. Values are
/// counted in log-spaced bins, each 0.5 % wide, from kLowest to kHighest (beyond them: the
/// first and last bin); quantile() is the nearest rank of the same definition as above,
/// returned as its bin's geometric centre: within 0.25 % of the exact value (min and max are
/// exact). Negative values and NaN count in the first bin.
class LogHistogram {
 public:
  static constexpr double kLowest = 1e-3, kHighest = 1e7;  ///< in the caller's unit (e.g. us: 1 ns to 10 s)
  static constexpr double kRatio = 1.005;                  ///< one bin's upper / lower edge

  void add(double v) noexcept {
    ++counts_[bin(v)];
    ++n_;
    if (v < min_) min_ = v;
    if (v > max_) max_ = v;
  }
  std::int64_t count() const noexcept { return n_; }
  double min() const noexcept { return n_ ? min_ : std::numeric_limits<double>::quiet_NaN(); }
  double max() const noexcept { return n_ ? max_ : std::numeric_limits<double>::quiet_NaN(); }

  double quantile(double q) const noexcept {
    if (n_ == 0) return std::numeric_limits<double>::quiet_NaN();
    const auto rank = static_cast<std::int64_t>(std::lround(std::clamp(q, 0.0, 1.0) * static_cast<double>(n_ - 1)));
    if (rank == 0) return min_;
    if (rank == n_ - 1) return max_;
    std::int64_t seen = 0;
    for (std::size_t b = 0; b < counts_.size(); ++b) {
      seen += counts_[b];
      if (seen > rank) return std::clamp(centre(b), min_, max_);
    }
    return max_;
  }

 private:
  static constexpr std::size_t kBins = 4096;  // ln(kHighest / kLowest) / ln(kRatio) = 3231 bins used
  static std::size_t bin(double v) noexcept {
    if (!(v > kLowest)) return 0;
    const double b = std::log(v / kLowest) / std::log(kRatio);
    return b >= static_cast<double>(kBins - 1) ? kBins - 1 : static_cast<std::size_t>(b);
  }
  static double centre(std::size_t b) noexcept { return kLowest * std::pow(kRatio, static_cast<double>(b) + 0.5); }

  std::array<std::int64_t, kBins> counts_{};
  std::int64_t n_ = 0;
  double min_ = std::numeric_limits<double>::infinity(), max_ = -std::numeric_limits<double>::infinity();
};

}  // namespace ulna
