// ulna — the One Euro filter (Casiez, Roussel, Vogel, CHI 2012) for tracker noise: a
// low-pass whose cutoff rises with speed, so a still hand is steady and a fast one is not
// lagged. Fixed-size, allocation-free.
#pragma once

#include <cmath>
#include <numbers>

#include "ulna/arm_kinematics.hpp"

namespace ulna::control {

struct OneEuroParams {
  double min_cutoff = 1.0;  ///< cutoff at rest [Hz]
  double beta = 0.5;        ///< cutoff increase per unit speed [Hz per (unit/s)]
  double d_cutoff = 1.0;    ///< cutoff of the speed estimate [Hz]
};

class OneEuro {
 public:
  double filter(double x, double dt, const OneEuroParams& p) noexcept {
    if (!init_ || !(dt > 0)) {
      init_ = true;
      x_ = x;
      dx_ = 0;
      return x;
    }
    const double dx = (x - x_) / dt;
    dx_ += alpha(p.d_cutoff, dt) * (dx - dx_);
    const double cutoff = p.min_cutoff + p.beta * std::abs(dx_);
    x_ += alpha(cutoff, dt) * (x - x_);
    return x_;
  }
  void reset() noexcept { init_ = false; }

 private:
  static double alpha(double cutoff, double dt) noexcept {
    const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff);
    return 1.0 / (1.0 + tau / dt);
  }
  bool init_ = false;
  double x_ = 0, dx_ = 0;
};

/// One Euro on a pose: position per axis [m]; orientation on the unit quaternion (sign kept
/// continuous, renormalised), speed in rad/s through the same parameters scaled by `rot_scale`.
class PoseFilter {
 public:
  struct Params {
    OneEuroParams position{1.2, 4.0, 1.0};     ///< beta per m/s
    OneEuroParams orientation{1.2, 0.6, 1.0};  ///< beta per rad/s (quaternion units ~ rad/2)
  };

  Pose filter(const Pose& X, double dt, const Params& p) noexcept {
    Pose out;
    for (int i = 0; i < 3; ++i) out.p[i] = pos_[i].filter(X.p[i], dt, p.position);
    Eigen::Quaterniond q(X.R);
    if (have_q_ && q.coeffs().dot(last_q_.coeffs()) < 0) q.coeffs() = -q.coeffs();
    last_q_ = q;
    have_q_ = true;
    Eigen::Vector4d c;
    for (int i = 0; i < 4; ++i) c[i] = rot_[i].filter(q.coeffs()[i], dt, p.orientation);
    out.R = Eigen::Quaterniond(c[3], c[0], c[1], c[2]).normalized().toRotationMatrix();
    return out;
  }
  void reset() noexcept {
    for (auto& f : pos_) f.reset();
    for (auto& f : rot_) f.reset();
    have_q_ = false;
  }

 private:
  OneEuro pos_[3], rot_[4];
  Eigen::Quaterniond last_q_ = Eigen::Quaterniond::Identity();
  bool have_q_ = false;
};

}  // namespace ulna::control
