// ulna — a tracked hand as a glove (docs/xr.md, "Hand tracking"): the 25 joint poses of the
// WebXR Hand Input module become the 22 human joint angles of ulna's glove sample (the
// "webxr-hand" layout of include/ulna/hand/glove.hpp), which are then calibrated and mapped to
// the robot's hand like any glove's readings.
//
//   joints: WebXR's order (wrist; thumb metacarpal, proximal, distal, tip; then per finger
//   metacarpal, proximal, intermediate, distal, tip for index, middle, ring, pinky). Each joint's
//   frame (the WebXR Hand Input module): −Z along its bone, away from the wrist; −Y out of the
//   palm (+Y out of the back of the hand); X = Y × Z. Any common frame of the 25 poses will do:
//   only relative rotations are used.
//
//   a joint's angles, from its child bone's frame in its parent bone's, R_PC = Rx(−flexion) ·
//   Ry(±abduction): flexion curls toward the palm, about the parent's X (atan2, so up to 180°);
//   abduction turns the bone about its own Y, positive toward the thumb on either hand.
//     finger MCP: the proximal phalanx in the metacarpal (flexion, abduction)
//     finger PIP, DIP: intermediate in proximal, distal in intermediate (flexion)
//     thumb CMC: the thumb's metacarpal in the wrist — abduction its angle from the palm's
//       distal axis toward the thumb side, in the palm's plane; flexion its angle out of that
//       plane toward the palm (opposition); the thumb's rest angles are the layout's offsets
//     thumb MCP, IP: proximal in metacarpal, distal in proximal (flexion)
//     wrist pitch, yaw: the hand's wrist frame in the forearm's (where the forearm is known: a
//       controller strapped to it), flexion positive toward the palm, yaw positive toward the
//       thumb (radial); without a forearm, 0 (the forearm is then estimated from this wrist).
//
// Plain code on plain data, no allocation: it runs in the viewer's I/O thread for every frame.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <span>

#include "ulna/arm_kinematics.hpp"
#include "ulna/hand/glove.hpp"

namespace ulna::hand {

/// The WebXR Hand Input module's joints.
inline constexpr int kXrHandJoints = 25;
/// "wrist", "thumb-metacarpal", ..., "pinky-finger-tip" (WebXR's XRHandJoint order).
extern const std::array<const char*, kXrHandJoints> kXrHandJointNames;

/// A tracked hand: the joint poses in one frame (WebXR's reference space, or ulna's W).
using XrHandPoses = std::array<Pose, kXrHandJoints>;

/// The joint angles [rad] (kHumanJoints, human_joint_names() order: wrist pitch, wrist yaw, then
/// the 20 hand joints) of a tracked hand, as measured (the "webxr-hand" layout's raw values: its
/// gain and offset, 1 and the rest angle, or calibrated, make them the human joint angles). `R_F`: the forearm frame in the poses' frame (z along
/// the forearm toward the elbow, x out of the back of the hand when the wrist is straight), or
/// null (the wrist's angles 0). Non-finite poses give non-finite angles (the mapper's clamp and
/// the controller's validation see them).
void webxr_hand_angles(const XrHandPoses& joints, bool left, const Eigen::Matrix3d* R_F,
                       std::span<double, kHumanJoints> out) noexcept;

/// R_WF of the forearm that a straight wrist at `wrist` (the WebXR wrist joint's frame) implies:
/// z = the wrist's +Z (toward the elbow), x = its +Y (the back of the hand).
Eigen::Matrix3d straight_forearm(const Eigen::Matrix3d& R_wrist) noexcept;

/// The hand of given measured angles (kHumanJoints, as webxr_hand_angles() returns them): its
/// exact inverse, for a hand of nominal bone lengths whose forearm frame is X_F (the wrist joint
/// at X_F.p); for tests, synthetic sessions and the benchmark.
XrHandPoses synth_webxr_hand(std::span<const double, kHumanJoints> angles, bool left, const Pose& X_F) noexcept;

}  // namespace ulna::hand
