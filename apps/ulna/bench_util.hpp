// Small timing helpers shared by the `ulna bench ...` commands.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

namespace ulna::cli {

using Clock = std::chrono::steady_clock;

inline double ns_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::nano>(b - a).count();
}

/// q-quantile (0..1) of `v` (sorted in place).
inline double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

/// Median cost of one steady_clock::now() pair [ns], subtracted from single-call timings.
inline double timer_overhead_ns(int samples = 100000) {
  std::vector<double> d(samples);
  for (auto& x : d) {
    const auto a = Clock::now();
    const auto b = Clock::now();
    x = ns_between(a, b);
  }
  return quantile(d, 0.5);
}

/// Keeps a value alive so the optimiser cannot drop the computation that made it.
template <class T>
inline void do_not_optimize(const T& value) {
  asm volatile("" : : "r,m"(value) : "memory");
}

}  // namespace ulna::cli
