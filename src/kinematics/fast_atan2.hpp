// A branch-light double-precision atan2 for the IK hot path.
//
// glibc's atan2 took about 64% of an IK solve (perf, `ulna_bench`); this one uses Cephes'
// atan range reduction (0, 0.66, tan(3 pi / 8)) and its degree 4/5 rational approximation
// (relative error about 2e-16 on the reduced range). tests/kinematics/test_fast_atan2.cpp
// checks it against std::atan2 over every quadrant and the edge cases.
#pragma once

#include <cmath>

namespace ulna::detail {

inline double atan2_fast(double y, double x) noexcept {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kPiO2 = 1.57079632679489661923;
  constexpr double kPiO4 = 0.78539816339744830962;
  constexpr double kT3P8 = 2.41421356237309504880;  // tan(3 pi / 8)
  constexpr double kMoreBits = 6.123233995736765886130e-17;
  const double ax = std::abs(x), ay = std::abs(y);
  if (!(ax > 0.0 || ay > 0.0) || !std::isfinite(ax) || !std::isfinite(ay)) return std::atan2(y, x);
  // Range reduction without branches (selects compile to blends): random angles would
  // otherwise mispredict about one branch in two.
  const bool big = ay > kT3P8 * ax;    // |y/x| > tan(3 pi / 8): atan = pi/2 - atan(x/y)
  const bool small = ay <= 0.66 * ax;  // |y/x| <= 0.66: atan directly
  const double num = big ? -ax : (small ? ay : ay - ax);
  const double den = big ? ay : (small ? ax : ay + ax);
  const double base = big ? kPiO2 : (small ? 0.0 : kPiO4);
  const double more = big ? kMoreBits : (small ? 0.0 : 0.5 * kMoreBits);
  const double z = num / den;
  const double zz = z * z;
  const double p = (((-8.750608600031904122785e-1 * zz - 1.615753718733365076637e1) * zz - 7.500855792314704667340e1) * zz -
                    1.228866684490136173410e2) *
                       zz -
                   6.485021904942025371773e1;
  const double q = ((((zz + 2.485846490142306297962e1) * zz + 1.650270098316988542046e2) * zz + 4.328810604912902668951e2) * zz +
                    4.853903996359136964868e2) *
                       zz +
                   1.945506571482613964425e2;
  const double a = base + (z + z * (zz * p / q) + more);  // atan(ay / ax) in [0, pi/2]
  const bool neg_x = std::signbit(x);
  return std::copysign(neg_x ? kPi - a : a, y);
}

/// atan2 to better than 1e-5 rad with one division (a degree-11 odd polynomial for atan on [0, 1]):
/// for the chain IK's Levenberg-Marquardt starts, which an arm's offsets put centimetres off anyway.
/// tests/kinematics/test_fast_atan2.cpp bounds its error.
inline double atan2_coarse(double y, double x) noexcept {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kPiO2 = 1.57079632679489661923;
  const double ax = std::abs(x), ay = std::abs(y);
  const double big = ax > ay ? ax : ay, small = ax > ay ? ay : ax;
  const double z = small / big;
  if (!std::isfinite(z)) return std::atan2(y, x);  // 0/0, infinities, NaN
  const double zz = z * z;
  double a =
      z * (0.99997726 + zz * (-0.33262347 + zz * (0.19354346 + zz * (-0.11643287 + zz * (0.05265332 + zz * -0.01172120)))));
  if (ay > ax) a = kPiO2 - a;
  if (std::signbit(x)) a = kPi - a;
  return std::copysign(a, y);
}

}  // namespace ulna::detail
