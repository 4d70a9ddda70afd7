// Operator calibration and retargeting (include/ulna/operator.hpp).
#include "ulna/operator.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <limits>

namespace ulna::op {
namespace {

/// The tracker pose in C.
inline Pose in_C(const Pose& X_WT, const std::optional<Pose>& X_WC) noexcept {
  if (!X_WC) return X_WT;
  Pose X;
  X.R = X_WC->R.transpose() * X_WT.R;
  X.p = X_WC->R.transpose() * (X_WT.p - X_WC->p);
  return X;
}

inline Eigen::Vector3d any_perpendicular(const Eigen::Vector3d& n) noexcept {
  const Eigen::Vector3d t = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(t).normalized();
}

}  // namespace

const char* validate(const OperatorModel& m) noexcept {
  thread_local char why[200];
  for (int s = 0; s < 2; ++s) {
    const OperatorArm& a = m.arms[s];
    const char* side = s == 0 ? "right" : "left";
    auto bad = [&](const char* what, double v, const char* rule) {
      std::snprintf(why, sizeof why, "%s.%s = %g %s", side, what, v, rule);
      return why;
    };
    if (!a.p_CS.allFinite() || !a.p_TE.allFinite() || !a.axis_T.allFinite() || !a.x_T.allFinite() ||
        !std::isfinite(a.upper_arm)) {
      std::snprintf(why, sizeof why, "%s: a value is not finite", side);
      return why;
    }
    if (!(a.upper_arm >= kMinArmLength && a.upper_arm <= kMaxArmLength))
      return bad("upper_arm", a.upper_arm, "m is not a human upper arm (0.05 to 1 m)");
    if (!(a.forearm() >= kMinArmLength && a.forearm() <= kMaxArmLength))
      return bad("elbow_in_tracker (length)", a.forearm(), "m is not a human forearm (0.05 to 1 m)");
    const double reach = m.torso_reference ? 1.0 : 3.0;
    if (!(a.p_CS.norm() <= reach))
      return bad("shoulder (distance)", a.p_CS.norm(),
                 m.torso_reference ? "m from the chest reference (at most 1 m)" : "m from the origin (at most 3 m)");
    if (!(std::abs(a.axis_T.norm() - 1.0) < 1e-6)) return bad("forearm_axis (norm)", a.axis_T.norm(), "is not a unit vector");
    const Eigen::Vector3d x = a.x_T - a.x_T.dot(a.axis_T) * a.axis_T;
    if (!(x.norm() > 1e-3)) return bad("forearm_x (off the axis)", x.norm(), "is zero or along the forearm axis");
  }
  return nullptr;
}

Eigen::Matrix3d OperatorArm::R_TF() const noexcept {
  const Eigen::Vector3d z = axis_T.normalized();
  Eigen::Vector3d x = x_T - x_T.dot(z) * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - z.y() * z;
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

Eigen::Vector3d operator_elbow_C(const OperatorArm& arm, const Pose& X_WT, const std::optional<Pose>& X_WC) noexcept {
  const Pose X = in_C(X_WT, X_WC);
  return X.p + X.R * arm.p_TE;
}

namespace {

using Vector7d = Eigen::Matrix<double, 7, 1>;
using Matrix7d = Eigen::Matrix<double, 7, 7>;

/// The valid samples' tracker poses in C.
std::vector<Pose> valid_in_C(const std::vector<CalibrationSample>& samples) {
  std::vector<Pose> X;
  X.reserve(samples.size());
  for (const auto& s : samples) {
    if (validate_pose(s.X_WT) == nullptr && (!s.X_WC || validate_pose(*s.X_WC) == nullptr)) X.push_back(in_C(s.X_WT, s.X_WC));
  }
  return X;
}

/// The sum of squared distances of the elbow t[0..2] (in the tracker frame) from the sphere of
/// centre t[3..5] (the shoulder, in C) and radius t[6] (the upper arm).
double sphere_cost(const std::vector<Pose>& X, const Vector7d& t) {
  const int n = static_cast<int>(X.size());
  double e = 0;
  for (int i = 0; i < n; ++i) {
    const double r = (X[i].p + X[i].R * t.head<3>() - t.segment<3>(3)).norm() - t[6];
    e += r * r;
  }
  return e;
}

/// A start for the fit: the elbow 25 cm along one of the tracker's six axis directions (start
/// 0 to 5, +z first), the shoulder and upper arm from an algebraic sphere fit of those elbows.
Vector7d sphere_start(const std::vector<Pose>& X, int start) {
  const int n = static_cast<int>(X.size());
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  c[(start + 2) % 3] = start < 3 ? 0.25 : -0.25;  // +z first
  Eigen::Vector3d s;
  double L;
  Eigen::MatrixXd A(n, 4);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x = X[i].p + X[i].R * c;
    A.row(i) << 2 * x.x(), 2 * x.y(), 2 * x.z(), 1.0;
    b[i] = x.squaredNorm();
  }
  const Eigen::Vector4d sol = A.colPivHouseholderQr().solve(b);
  s = sol.head<3>();
  L = std::sqrt(std::max(sol[3] + s.squaredNorm(), 1e-6));
  Vector7d th;
  th << c, s, L;
  return th;
}

/// A sphere fit's parameters (elbow in T, shoulder in C, upper arm) and the Gauss-Newton
/// normal matrix of its last iteration.
struct SphereFit {
  Vector7d th;
  Matrix7d JtJ;
};

/// Levenberg-Marquardt from th: at most 100 iterations.
SphereFit refine_sphere(const std::vector<Pose>& X, Vector7d th) {
  const int n = static_cast<int>(X.size());
  Matrix7d JtJ;
  double lambda = 1e-3;
  for (int it = 0; it < 100; ++it) {
    JtJ.setZero();
    Vector7d Jtr = Vector7d::Zero();
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d d = X[i].p + X[i].R * th.head<3>() - th.segment<3>(3);
      const double dn = std::max(d.norm(), 1e-9);
      const Eigen::Vector3d u = d / dn;
      Eigen::Matrix<double, 1, 7> J;
      J << u.transpose() * X[i].R, -u.transpose(), -1.0;
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * (dn - th[6]);
    }
    const double c0 = sphere_cost(X, th);
    Matrix7d H = JtJ;
    H.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-12);
    const Vector7d step = H.ldlt().solve(-Jtr);
    if (sphere_cost(X, th + step) < c0) {
      th += step;
      lambda = std::max(lambda / 3, 1e-12);
      if (step.norm() < 1e-12) break;
    } else {
      lambda *= 4;
    }
  }
  return {th, JtJ};
}

/// Starts: the elbow 25 cm along each of the tracker's six axis directions (a tracker is
/// usually worn with z toward the elbow, but need not be), an algebraic sphere fit for the
/// shoulder; Levenberg-Marquardt from each; the best fit (with an upper arm over 5 cm) wins.
SphereFit fit_sphere(const std::vector<Pose>& X) {
  double best_cost = std::numeric_limits<double>::infinity();
  SphereFit best;
  for (int start = 0; start < 6; ++start) {
    const SphereFit fit = refine_sphere(X, sphere_start(X, start));
    const double c_final = sphere_cost(X, fit.th);
    if (c_final < best_cost && fit.th[6] > 0.05) {
      best_cost = c_final;
      best = fit;
    }
  }
  return best;
}

/// Forearm twists: relative rotations with the elbow (c, in T) still whose axis runs along the
/// forearm (about the tracker-to-elbow line); their angle-weighted axes summed, and their angles.
struct Twists {
  Eigen::Vector3d axis_sum = Eigen::Vector3d::Zero();
  double angle = 0;
};

Twists forearm_twists(const std::vector<Pose>& X, const Eigen::Vector3d& c) {
  const int n = static_cast<int>(X.size());
  Twists tw;
  const Eigen::Vector3d cdir = c.normalized();
  constexpr int kGap = 10;  // samples apart: the rotation then stands well above the tracker's noise
  for (int i = 0; i + kGap < n; ++i) {
    const Eigen::Vector3d e0 = X[i].p + X[i].R * c, e1 = X[i + kGap].p + X[i + kGap].R * c;
    if ((e1 - e0).norm() > 0.004) continue;
    const Eigen::AngleAxisd aa(X[i].R.transpose() * X[i + kGap].R);
    if (aa.angle() < 0.05 || aa.angle() > 0.8) continue;
    Eigen::Vector3d a = aa.axis();
    if (a.dot(cdir) < 0) a = -a;
    if (a.dot(cdir) < std::cos(0.5)) continue;  // an elbow bend, not a twist
    tw.axis_sum += aa.angle() * a;
    tw.angle += aa.angle();
  }
  return tw;
}

/// What makes the calibration doubtful: a poor fit, an undetermined one, implausible lengths, no twists.
void list_problems(ArmCalibration& out, double L, const Eigen::Vector3d& c) {
  if (out.rms_m > 0.005) {
    out.problems.push_back("the elbow does not stay on a sphere about the shoulder (RMS " + std::to_string(out.rms_m * 1000) +
                           " mm): the tracker slipped, or the shoulder moved");
  }
  if (!(out.conditioning < 1e10)) {
    out.problems.push_back(
        "the sequence does not determine the shoulder and the elbow: include elbow bends and "
        "upper-arm motions forward and sideways");
  }
  if (L < 0.15 || L > 0.45 || c.norm() < 0.1 || c.norm() > 0.45) {
    out.problems.push_back("implausible lengths: upper arm " + std::to_string(L) + " m, tracker to elbow " +
                           std::to_string(c.norm()) + " m");
  }
  if (!out.axis_from_twists) {
    out.problems.push_back("no forearm twists seen: the forearm axis is taken through the tracker");
  }
}

}  // namespace

ArmCalibration calibrate_arm(const std::vector<CalibrationSample>& samples) {
  ArmCalibration out;
  out.samples = static_cast<int>(samples.size());
  const std::vector<Pose> X = valid_in_C(samples);
  if (X.size() < 20) {
    out.problems.push_back("too few valid samples (" + std::to_string(X.size()) + "; at least 20)");
    return out;
  }
  const int n = static_cast<int>(X.size());
  const SphereFit fit = fit_sphere(X);
  const Vector7d& th = fit.th;
  const Eigen::Vector3d c = th.head<3>();
  const Eigen::Vector3d s = th.segment<3>(3);
  const double L = th[6];
  out.rms_m = std::sqrt(sphere_cost(X, th) / n);
  const Eigen::SelfAdjointEigenSolver<Matrix7d> eig(fit.JtJ);
  out.conditioning = eig.eigenvalues().maxCoeff() / std::max(eig.eigenvalues().minCoeff(), 1e-300);
  // Forearm axis from twists, averaged; else the axis through the tracker.
  const Twists tw = forearm_twists(X, c);
  out.arm.p_TE = c;
  out.arm.upper_arm = L;
  out.arm.p_CS = s;
  out.axis_from_twists = tw.angle > 3.5;  // forearm twists seen (summed over overlapping pairs)
  out.arm.axis_T = out.axis_from_twists ? Eigen::Vector3d(tw.axis_sum.normalized()) : Eigen::Vector3d(c.normalized());
  // The roll zero: the sequence starts with the arm hanging, palm facing backward (the
  // robot's q = 0), where the forearm's x points forward (C's x).
  Eigen::Vector3d fwd = Eigen::Vector3d::Zero();
  for (int i = 0; i < std::min(n, 20); ++i) fwd += X[i].R.transpose() * Eigen::Vector3d::UnitX();
  out.arm.x_T = fwd.normalized();
  list_problems(out, L, c);
  out.ok = out.problems.empty() || (out.problems.size() == 1 && !out.axis_from_twists);
  return out;
}

RetargetResult retarget(const OperatorModel& op, int side, const ArmParams& robot, const Pose& X_WT,
                        const std::optional<Pose>& X_WC, const RetargetOptions& options,
                        const Eigen::Vector3d* p_CS_measured) noexcept {
  const OperatorArm& arm = op.arms[side];
  const Pose X = in_C(X_WT, op.torso_reference ? X_WC : std::nullopt);
  const Eigen::Vector3d elbow = X.p + X.R * arm.p_TE;
  const Eigen::Vector3d shoulder = p_CS_measured && op.torso_reference && p_CS_measured->allFinite() ? *p_CS_measured : arm.p_CS;
  Eigen::Vector3d u = elbow - shoulder;
  u = u.norm() > 1e-9 ? Eigen::Vector3d(u.normalized()) : Eigen::Vector3d(0, 0, -1);
  const Eigen::Matrix3d R_CF = X.R * arm.R_TF();
  const double e1 = robot.upper_arm, e2 = robot.forearm;
  RetargetResult r;
  if (options.mode == RetargetMode::kPosture) {
    r.p_SE_S = e1 * u;
    r.X_ST.R = R_CF;
    r.X_ST.p = r.p_SE_S - e2 * R_CF.col(2);
    return r;
  }
  // position: the operator's wrist point, scaled, then the elbow on its swivel circle
  const Eigen::Vector3d w_op = elbow - arm.forearm_axial() * R_CF.col(2) - shoulder;
  const double k = options.scale > 0 ? options.scale : (e1 + e2) / (arm.upper_arm + arm.forearm_axial());
  Eigen::Vector3d t = k * w_op;
  const double rmax = e1 + e2 - 1e-6, rmin = std::abs(e1 - e2) + 1e-6;
  double d = t.norm();
  if (d > rmax) {
    t *= rmax / d;
    r.clamped = true;
  } else if (d < rmin) {
    t = (d > 1e-12 ? Eigen::Vector3d(t / d) : Eigen::Vector3d(0, 0, -1)) * rmin;
    r.clamped = true;
  }
  d = t.norm();
  const Eigen::Vector3d nrm = t / d;
  const double a = (e1 * e1 - e2 * e2 + d * d) / (2 * d);
  const Eigen::Vector3d centre = a * nrm;
  const double rad = std::sqrt(std::max(e1 * e1 - a * a, 0.0));
  Eigen::Vector3d v = e1 * u - centre;
  v -= v.dot(nrm) * nrm;
  v = v.norm() > 1e-9 ? Eigen::Vector3d(v.normalized()) : any_perpendicular(nrm);
  r.p_SE_S = centre + rad * v;
  const Eigen::Vector3d z = (r.p_SE_S - t).normalized();
  Eigen::Vector3d x = R_CF.col(0) - R_CF.col(0).dot(z) * z;
  if (x.norm() < 1e-6) x = R_CF.col(1) - R_CF.col(1).dot(z) * z;
  x.normalize();
  r.X_ST.R.col(0) = x;
  r.X_ST.R.col(1) = z.cross(x);
  r.X_ST.R.col(2) = z;
  r.X_ST.p = t;
  return r;
}

}  // namespace ulna::op
