// A branch-light double-precision sincos for the chain IK's forward kinematics.
//
// glibc's sincos took about a sixth of a chain solve (perf, `ulna bench ik --model`): five per
// forward kinematics, a few forward kinematics per solve. Joint angles are a few turns at most,
// so the reduction is fdlibm's for moderate arguments (x - k pi/2 with pi/2 in two parts, the
// first exact in 33 bits: exact for |k| < 2^20) and the kernels are fdlibm's degree-13/14
// polynomials on [-pi/4, pi/4]. Outside |x| <= 1e5, or for a non-finite x, the C library's.
// tests/kinematics/test_fast_sincos.cpp checks it against std::sin and std::cos.
#pragma once

#include <cmath>

namespace ulna::detail {

inline void sincos_fast(double x, double* sin_x, double* cos_x) noexcept {
  if (!(std::abs(x) <= 1e5)) {  // also NaN and infinities
    *sin_x = std::sin(x);
    *cos_x = std::cos(x);
    return;
  }
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2_1 = 1.57079632673412561417e+00;   // the first 33 bits of pi/2
  constexpr double kPio2_1t = 6.07710050650619224932e-11;  // pi/2 - kPio2_1
  const double k = std::nearbyint(x * kTwoOverPi);
  const double r = (x - k * kPio2_1) - k * kPio2_1t;  // in [-pi/4, pi/4] (a hair beyond at the edges)
  const double z = r * r;
  // fdlibm __kernel_sin / __kernel_cos
  const double s =
      r + r * z *
              (-1.66666666666666324348e-01 +
               z * (8.33333333332248946124e-03 +
                    z * (-1.98412698298579493134e-04 +
                         z * (2.75573137070700676789e-06 + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const double c =
      1.0 - 0.5 * z +
      z * z *
          (4.16666666666666019037e-02 +
           z * (-1.38888888888741095749e-03 +
                z * (2.48015872894767294178e-05 +
                     z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
  switch (static_cast<long>(k) & 3) {
    case 0:
      *sin_x = s;
      *cos_x = c;
      break;
    case 1:
      *sin_x = c;
      *cos_x = -s;
      break;
    case 2:
      *sin_x = -s;
      *cos_x = -c;
      break;
    default:
      *sin_x = -c;
      *cos_x = s;
      break;
  }
}

}  // namespace ulna::detail
