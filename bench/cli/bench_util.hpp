// Small timing helpers shared by the `ulna bench ...` commands.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "ulna/stats.hpp"

namespace ulna::cli {

using Clock = std::chrono::steady_clock;

inline double ns_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::nano>(b - a).count();
}

/// Percentiles: ulna::quantile (include/ulna/stats.hpp), nearest rank, for every bench.
using ::ulna::quantile;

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
