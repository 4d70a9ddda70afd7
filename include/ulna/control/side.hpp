// ulna — one side of the robot as the controller sees it: its joints in the controller's
// order and its operating mode. Shared by the control cycle's stages (controller.hpp).
#pragma once

#include <array>
#include <cstdint>

#include "ulna/arm_kinematics.hpp"
#include "ulna/operator_input.hpp"

namespace ulna::control {

/// Joints of one side, in the controller's per-side order: q1..q6, wrist yaw, the 20 hand
/// joints (ulna::kHandJoints order).
inline constexpr int kSideJoints = kArmDof + 1 + kHandJoints;
/// Each side joint's index in the robot's joint vector.
using SideJoints = std::array<int, kSideJoints>;
/// Values a glove sample carries: wrist pitch, wrist yaw, the hand joints.
inline constexpr int kGloveValues = 2 + kHandJoints;
/// The side joint (kSideJoints order) of glove value k.
constexpr int glove_joint(int k) noexcept { return k == 0 ? kWristPitch : kArmDof + k - 1; }
/// Samples closer in time than this give no velocity estimate [s].
inline constexpr double kMinSampleDt = 1e-4;

enum class SideMode : std::uint8_t { kWaiting, kTracking, kHolding, kSafeStop };
/// "waiting", "tracking", "holding", "safe_stop".
constexpr const char* to_string(SideMode m) noexcept {
  switch (m) {
    case SideMode::kWaiting:
      return "waiting";
    case SideMode::kTracking:
      return "tracking";
    case SideMode::kHolding:
      return "holding";
    case SideMode::kSafeStop:
      return "safe_stop";
  }
  return "?";
}

}  // namespace ulna::control
