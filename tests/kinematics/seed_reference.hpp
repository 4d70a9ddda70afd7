// An independent implementation of the seed's arm, for tests only.
//
// Written from the seed's own equations (JP2005-46931A, eqs. 2-13) with the corrections of
// docs/kinematics.md, "Errata of the seed's equations": law of cosines with the right sign, two-argument arctangents, Cramer's rule for
// theta5 on the best-conditioned pair of rows — not from ulna's Z-Y-Z decomposition, so the
// two agree only if both are right. Right arm only; plain arrays, no Eigen.
#pragma once

#include <array>
#include <cmath>

namespace ulna::test {

struct SeedPose {
  double R[3][3];  // columns: the tracker's x (u), y (v... see eq. 1), z axes
  double p[3];
};

/// The seed's equation 2, entry by entry, for the right arm.
inline SeedPose seed_eq2(double e1, double e2, const double* th) {
  const double C1 = std::cos(th[0]), S1 = std::sin(th[0]), C2 = std::cos(th[1]), S2 = std::sin(th[1]);
  const double C3 = std::cos(th[2]), S3 = std::sin(th[2]), C4 = std::cos(th[3]), S4 = std::sin(th[3]);
  const double C5 = std::cos(th[4]), S5 = std::sin(th[4]);
  SeedPose X;
  // x axis (u_xs, v_xs, w_xs)
  X.R[0][0] = C1 * C3 * C4 * C5 + S1 * S2 * S3 * C4 * C5 - S1 * C2 * S4 * C5 - C1 * S3 * S5 + S1 * S2 * C3 * S5;
  X.R[1][0] = C2 * S3 * C4 * C5 + S2 * S4 * C5 + C2 * C3 * S5;
  X.R[2][0] = -S1 * C3 * C4 * C5 + C1 * S2 * S3 * C4 * C5 - C1 * C2 * S4 * C5 + S1 * S3 * S5 + C1 * S2 * C3 * S5;
  // y axis
  X.R[0][1] = -C1 * C3 * C4 * S5 - S1 * S2 * S3 * C4 * S5 + S1 * C2 * S4 * S5 - C1 * S3 * C5 + S1 * S2 * C3 * C5;
  X.R[1][1] = -C2 * S3 * C4 * S5 - S2 * S4 * S5 + C2 * C3 * C5;
  X.R[2][1] = S1 * C3 * C4 * S5 - C1 * S2 * S3 * C4 * S5 + C1 * C2 * S4 * S5 + S1 * S3 * C5 + C1 * S2 * C3 * C5;
  // z axis
  X.R[0][2] = C1 * C3 * S4 + S1 * S2 * S3 * S4 + S1 * C2 * C4;
  X.R[1][2] = C2 * S3 * S4 - S2 * C4;
  X.R[2][2] = -S1 * C3 * S4 + C1 * S2 * S3 * S4 + C1 * C2 * C4;
  // position
  X.p[0] = -C1 * C3 * S4 * e2 - S1 * S2 * S3 * S4 * e2 - S1 * C2 * C4 * e2 - S1 * C2 * e1;
  X.p[1] = -C2 * S3 * S4 * e2 + S2 * C4 * e2 + S2 * e1;
  X.p[2] = S1 * C3 * S4 * e2 - C1 * S2 * S3 * S4 * e2 - C1 * C2 * C4 * e2 - C1 * C2 * e1;
  return X;
}

/// The seed's inverse, corrected (docs/kinematics.md, "Errata of the seed's equations"). Valid away from the singular configurations.
inline std::array<double, 5> seed_ik_corrected(double e1, double e2, const SeedPose& X) {
  // eq. 3: the elbow
  const double x4 = X.R[0][2] * e2 + X.p[0], y4 = X.R[1][2] * e2 + X.p[1], z4 = X.R[2][2] * e2 + X.p[2];
  // eq. 6 with the quadrant kept
  const double th1 = std::atan2(-x4, -z4);
  const double th2 = std::asin(y4 / e1);
  // eq. 7/8 with the sign corrected; the branch bends the elbow one way (theta4 <= 0)
  const double pp = X.p[0] * X.p[0] + X.p[1] * X.p[1] + X.p[2] * X.p[2];
  const double c4 = (pp - e1 * e1 - e2 * e2) / (2 * e1 * e2);
  const double th4 = -std::acos(c4 > 1 ? 1 : (c4 < -1 ? -1 : c4));
  const double C1 = std::cos(th1), S1 = std::sin(th1), C2 = std::cos(th2), S2 = std::sin(th2);
  const double C4 = std::cos(th4), S4 = std::sin(th4);
  // eq. 9/10: y_s = a21 sin th3 + a22; the cosine from x' = (Ry(th1)^T p)_x = -C3 S4 e2
  const double a21 = -C2 * S4 * e2, a22 = S2 * (C4 * e2 + e1);
  const double xprime = C1 * X.p[0] - S1 * X.p[2];
  const double th3 = std::atan2((X.p[1] - a22) / a21, -xprime / (S4 * e2));
  const double C3 = std::cos(th3), S3 = std::sin(th3);
  // eq. 11/12: (u, v, w)_xs = b_i1 C5 + b_i2 S5; Cramer on the best-conditioned pair of rows
  const double b[3][2] = {{C1 * C3 * C4 + S1 * S2 * S3 * C4 - S1 * C2 * S4, -C1 * S3 + S1 * S2 * C3},
                          {C2 * S3 * C4 + S2 * S4, C2 * C3},
                          {-S1 * C3 * C4 + C1 * S2 * S3 * C4 - C1 * C2 * S4, S1 * S3 + C1 * S2 * C3}};
  const double u[3] = {X.R[0][0], X.R[1][0], X.R[2][0]};
  int bi = 0, bj = 1;
  double best = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const double d = std::abs(b[i][0] * b[j][1] - b[i][1] * b[j][0]);
      if (d > best) best = d, bi = i, bj = j;
    }
  }
  const double det = b[bi][0] * b[bj][1] - b[bi][1] * b[bj][0];
  const double C5 = (u[bi] * b[bj][1] - u[bj] * b[bi][1]) / det;
  const double S5 = (b[bi][0] * u[bj] - b[bj][0] * u[bi]) / det;
  return {th1, th2, th3, th4, std::atan2(S5, C5)};
}

}  // namespace ulna::test
