// A tracked hand as a glove: include/ulna/hand/webxr_hand.hpp.
#include "ulna/hand/webxr_hand.hpp"

#include <algorithm>
#include <cmath>

namespace ulna::hand {

const std::array<const char*, kXrHandJoints> kXrHandJointNames = {"wrist",
                                                                  "thumb-metacarpal",
                                                                  "thumb-phalanx-proximal",
                                                                  "thumb-phalanx-distal",
                                                                  "thumb-tip",
                                                                  "index-finger-metacarpal",
                                                                  "index-finger-phalanx-proximal",
                                                                  "index-finger-phalanx-intermediate",
                                                                  "index-finger-phalanx-distal",
                                                                  "index-finger-tip",
                                                                  "middle-finger-metacarpal",
                                                                  "middle-finger-phalanx-proximal",
                                                                  "middle-finger-phalanx-intermediate",
                                                                  "middle-finger-phalanx-distal",
                                                                  "middle-finger-tip",
                                                                  "ring-finger-metacarpal",
                                                                  "ring-finger-phalanx-proximal",
                                                                  "ring-finger-phalanx-intermediate",
                                                                  "ring-finger-phalanx-distal",
                                                                  "ring-finger-tip",
                                                                  "pinky-finger-metacarpal",
                                                                  "pinky-finger-phalanx-proximal",
                                                                  "pinky-finger-phalanx-intermediate",
                                                                  "pinky-finger-phalanx-distal",
                                                                  "pinky-finger-tip"};

namespace {

Eigen::Matrix3d rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

/// The wrist joint's frame in a straight wrist's forearm frame: Z = z_F, Y = x_F, X = Y x Z = −y_F.
Eigen::Matrix3d R_F_wrist() {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = Eigen::Vector3d::UnitX();
  R.col(2) = Eigen::Vector3d::UnitZ();
  return R;
}

/// The sign that makes "toward the thumb" positive along a joint frame's X: the right hand's thumb
/// is on its −X side, the left's on its +X side (X = Y x Z on both hands).
double thumbward(bool left) { return left ? 1.0 : -1.0; }

/// A child bone's flexion and abduction in its parent's frame: R_PC = Rx(−flexion) Ry(β), with
/// the bone's direction d = R_PC (0, 0, −1) = (−sin β, −sin φ cos β, −cos φ cos β).
void flex_abd(const Eigen::Matrix3d& R_P, const Eigen::Matrix3d& R_C, bool left, double& flexion, double& abduction) {
  const Eigen::Vector3d d = -(R_P.transpose() * R_C.col(2));
  flexion = std::atan2(-d.y(), -d.z());
  abduction = std::asin(std::clamp(thumbward(left) * d.x(), -1.0, 1.0));
}

/// The proximal joint's bone lengths [m] (nominal adult hand) per finger: metacarpal (the
/// thumb's too), proximal, intermediate (the thumb: distal), distal (the thumb: none).
constexpr double kBone[5][4] = {{0.046, 0.034, 0.029, 0.0},
                                {0.068, 0.044, 0.025, 0.022},
                                {0.066, 0.048, 0.029, 0.024},
                                {0.062, 0.045, 0.028, 0.024},
                                {0.058, 0.035, 0.020, 0.021}};
/// Each metacarpal's base in the wrist's frame, across the palm toward the thumb [m].
constexpr double kBase[5] = {0.025, 0.022, 0.004, -0.012, -0.026};

}  // namespace

Eigen::Matrix3d straight_forearm(const Eigen::Matrix3d& R_wrist) noexcept { return R_wrist * R_F_wrist().transpose(); }

void webxr_hand_angles(const XrHandPoses& j, bool left, const Eigen::Matrix3d* R_F,
                       std::span<double, kHumanJoints> out) noexcept {
  const Eigen::Matrix3d& W = j[0].R;
  // the wrist, in the forearm
  if (R_F) {
    double pitch, yaw;
    flex_abd(*R_F * R_F_wrist(), W, left, pitch, yaw);
    out[0] = pitch;
    out[1] = yaw;
  } else {
    out[0] = 0.0;
    out[1] = 0.0;
  }
  // the thumb: its metacarpal's direction in the wrist's frame, in the palm's plane and out of it
  {
    const Eigen::Vector3d d = -(W.transpose() * j[1].R.col(2));
    out[2] = std::atan2(thumbward(left) * d.x(), -d.z());  // cmc abduction
    out[3] = std::asin(std::clamp(-d.y(), -1.0, 1.0));     // cmc flexion
    double abd;
    flex_abd(j[1].R, j[2].R, left, out[4], abd);  // mcp
    flex_abd(j[2].R, j[3].R, left, out[5], abd);  // ip
  }
  for (int f = 1; f < 5; ++f) {
    const int b = 5 * f;  // the finger's metacarpal
    const int h = 2 + 4 * f;
    flex_abd(j[static_cast<std::size_t>(b)].R, j[static_cast<std::size_t>(b + 1)].R, left, out[h + 1], out[h]);  // mcp
    double abd;
    flex_abd(j[static_cast<std::size_t>(b + 1)].R, j[static_cast<std::size_t>(b + 2)].R, left, out[h + 2], abd);  // pip
    flex_abd(j[static_cast<std::size_t>(b + 2)].R, j[static_cast<std::size_t>(b + 3)].R, left, out[h + 3], abd);  // dip
  }
}

XrHandPoses synth_webxr_hand(std::span<const double, kHumanJoints> a, bool left, const Pose& X_F) noexcept {
  XrHandPoses j;
  const double s = -thumbward(left);  // Ry's angle per unit of abduction toward the thumb
  auto chain = [&](std::size_t first, const Eigen::Matrix3d& R0, const Eigen::Vector3d& p0, const double* flex, int n,
                   const double* len) {
    j[first].R = R0;
    j[first].p = p0;
    for (int k = 0; k < n; ++k) {
      const std::size_t i = first + static_cast<std::size_t>(k);
      j[i + 1].p = j[i].p + j[i].R * Eigen::Vector3d(0, 0, -len[k]);
      j[i + 1].R = k + 1 < n ? Eigen::Matrix3d(j[i].R * rx(-flex[k + 1])) : j[i].R;  // the tip: its bone's frame
    }
  };
  // the wrist, in the forearm: R = R_F R_F_wrist Rx(−pitch) Ry(s yaw)
  j[0].R = X_F.R * R_F_wrist() * rx(-a[0]) * ry(s * a[1]);
  j[0].p = X_F.p;
  const Eigen::Matrix3d& W = j[0].R;
  const Eigen::Vector3d lateral = W.col(0) * (-s);  // toward the thumb
  {  // the thumb: the metacarpal's direction (cmc abduction in the palm's plane, flexion out of it)
    // the chain: metacarpal -> proximal (mcp) -> distal (ip) -> tip
    const double flex[3] = {0.0, a[4], a[5]};
    chain(1, W * ry(s * a[2]) * rx(-a[3]), W.col(2) * -0.02 + lateral * kBase[0] + j[0].p, flex, 3, kBone[0]);
  }
  for (int f = 1; f < 5; ++f) {
    const std::size_t b = static_cast<std::size_t>(5 * f);
    const int h = 2 + 4 * f;
    // the metacarpal fixed in the palm; the proximal phalanx: Rx(−mcp flexion) Ry(s abduction)
    j[b].R = W;
    j[b].p = j[0].p + lateral * kBase[f];
    const double flex[3] = {0.0, a[h + 2], a[h + 3]};
    chain(b + 1, W * rx(-a[h + 1]) * ry(s * a[h]), j[b].p + W * Eigen::Vector3d(0, 0, -kBone[f][0]), flex, 3, &kBone[f][1]);
  }
  return j;
}

}  // namespace ulna::hand
