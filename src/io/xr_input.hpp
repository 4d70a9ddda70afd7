// ulna — the operator's headset as the seed's operator unit (docs/xr.md): the WebXR page
// (/xr) sends, per XR frame, the headset's pose and each controller's grip pose over the
// viewer's WebSocket; this turns them into tracker samples in the robot's shoulder frames.
//
//   frames: WebXR's reference space ("local-floor": X right, Y up, −Z forward at the session's
//   start, metres) is turned into ulna's W (X forward, Y left, Z up): p_W = (−z, −x, y).
//   A controller strapped to the forearm near the wrist is the tracker T (its grip space);
//   the headset H, with a fixed offset, is the torso reference C (docs/operators.md allows it):
//   C's origin follows the head (offset_H below it, in C's axes), C's heading is the head's at
//   calibration (turning the head to look around does not turn the robot's shoulders).
//
//   calibration (one frame, in the headset: arms hanging straight, palms facing backward, a
//   button pressed): each forearm's axis is then vertical and its roll zero "forward", so with
//   the operator's upper-arm and tracker-to-elbow lengths the mounting of each controller on
//   its forearm and the shoulder centres in C follow in closed form (an op::OperatorModel);
//   every later frame is retargeted by op::retarget onto the robot's arms, exactly as a
//   calibrated tracker session.
//
// Plain code on plain data: no sockets, no clock (the caller passes the time), so tests and
// fuzz/fuzz_xr_message.cpp drive it with any input.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "ulna/arm_kinematics.hpp"
#include "ulna/hand/webxr_hand.hpp"
#include "ulna/operator.hpp"
#include "ulna/operator_input.hpp"

namespace ulna::io {

/// A message from the page: at most this long [bytes], this deep (JSON nesting). Two hands' 350
/// numbers at the page's 5 decimals are about 4 KB.
inline constexpr std::size_t kXrMessageLimit = 16 * 1024;
inline constexpr int kXrMessageDepth = 6;
inline constexpr std::size_t kXrPoseNameLimit = 32;  ///< "hand_pose": a glove layout's pose name [characters]

/// A pose as WebXR gives it: position [m], orientation quaternion (x, y, z, w; normalised
/// here), both in the XR reference space.
struct XrPose {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

/// One XR frame from the page (docs/xr.md, "The messages"):
///   {"xr": 1, "t": 12.345, "head": {"p": [x,y,z], "q": [x,y,z,w]},
///    "right": {"p": [...], "q": [...]}, "left": {...},
///    "hands": {"right": [x,y,z, qx,qy,qz,qw, ... 25 joints: 175 numbers], "left": [...]},
///    "calibrate": true, "clutch": false, "stop": false, "page": "k3x9q2", "hand_pose": "fist"}
/// or a command alone: {"xr": 1, "t": 12.4, "cmd": "release" | "end_session", "page": "..."}.
/// "right", "left" (a controller's grip pose) are optional (a controller not tracked); so are
/// "hands" and each hand (a tracked hand's 25 joint poses, WebXR's joint order); "calibrate"
/// optional (false); "hand_pose" optional: the glove calibration pose the page asks the
/// operator to hold now (ulna run --xr --record-hands); "calibrate", "clutch", "stop" whether
/// the operator holds that button now (docs/xr.md, "The buttons": A/X, B/Y, a thumbstick
/// pressed); "page" the page's own name for itself (shown on the HUDs: who holds control).
/// A message that is a command, not a frame (docs/xr.md, "One operator at a time", "The session's end").
enum class XrCommand : std::uint8_t {
  kNone,        ///< a frame
  kRelease,     ///< the page gives control up
  kEndSession,  ///< the operator ends the run (the page's "end session")
};

struct XrFrame {
  double t_page = 0.0;               ///< the page's clock when the frame was made [s]
  XrCommand cmd = XrCommand::kNone;  ///< kNone: a frame (head present); else nothing but "page"
  std::string page;                  ///< the page's name for itself ("" none; a word of at most 32 characters)
  XrPose head;
  std::array<std::optional<XrPose>, 2> grip;  ///< [0] right, [1] left
  /// A tracked hand's joints ([0] right, [1] left), in the XR reference space (R from q).
  std::array<std::optional<hand::XrHandPoses>, 2> hand;
  bool calibrate = false;
  bool clutch = false;    ///< B or Y held (engages and disengages the arms on each press)
  bool stop = false;      ///< a thumbstick held pressed (a stop; held 2 s, the session's end)
  std::string hand_pose;  ///< "" none
};

/// Parses one message; nullopt with `error` saying what is wrong (too long, too deep, not
/// JSON, a missing or malformed field, a non-finite or absurd number: positions beyond
/// 100 m, quaternions of norm outside [0.5, 2]).
std::optional<XrFrame> parse_xr_frame(std::string_view text, std::string* error);

/// WebXR's reference space to ulna's W (see above).
Pose xr_to_world(const XrPose& x) noexcept;

/// How the forearm follows from a tracked hand alone (no controller on that forearm; docs/xr.md,
/// "Hands alone: the forearm from the wrist, and how well").
enum class HandForearm {
  kStraightWrist,        ///< the forearm in line with the hand's wrist joint (the wrist assumed straight)
  kShoulderConstrained,  ///< that elbow moved to the nearest point the arm's lengths allow from the calibrated shoulder
};

struct XrOperatorOptions {
  double upper_arm = 0.29;     ///< the operator's shoulder centre to elbow centre [m]
  double forearm = 0.25;       ///< the controller's grip origin to the elbow centre [m]
  double hand_forearm = 0.26;  ///< a tracked hand's wrist joint to the elbow centre [m]
  HandForearm hand_estimate = HandForearm::kShoulderConstrained;
  /// The torso reference's origin from the headset, in C's axes [m]: behind and below the eyes,
  /// between the shoulders.
  Eigen::Vector3d offset_H = Eigen::Vector3d(-0.08, 0.0, -0.22);
  op::RetargetOptions retarget;
};

/// The calibration pose's check (docs/xr.md, "Calibration"): what a frame must show before it
/// is taken as "arms hanging straight, palms back". Each side's controller grip (or, without
/// one, its hand's wrist) lies below its shoulder (the torso reference C from the head):
struct XrPoseCheck {
  double max_from_vertical = 0.35;  ///< the shoulder-to-controller line from C's vertical, forward or back [rad] (20°)
  double arm_tolerance = 0.25;      ///< its drop below C within this fraction of the arm's length (upper arm + forearm)
  double min_half_width = 0.05, max_half_width = 0.40;  ///< each side's distance from the body's mid-plane [m]
  double min_shoulders = 0.20, max_shoulders = 0.70;    ///< the two sides apart [m]: one person's shoulders
  double max_uneven = 0.10;                             ///< the two sides' heights apart [m]
  double min_head = 0.9, max_head = 2.3;                ///< the headset above the floor (local-floor's y = 0) [m]: seated to tall
};

/// What a calibration took, for the page to overlay (docs/xr.md): per side ([0] right, [1] left)
/// the shoulder centre, the elbow and the controller's grip (or the wrist), in the XR
/// reference space [m], and the page's time of the frame.
struct XrCalibrationPoints {
  std::array<std::array<Eigen::Vector3d, 3>, 2> shoulder_elbow_tracker{};
  double t_page = 0.0;
};

/// What a side's tracker sample comes from.
enum class XrArmSource { kNone, kController, kHand };

/// What one XR frame gives, per side ([0] right, [1] left): XrOperator::read().
struct XrInputs {
  std::array<XrArmSource, 2> source{XrArmSource::kNone, XrArmSource::kNone};  ///< what drives each arm
  std::array<TrackerSample, 2> tracker;                                       ///< in the robot's shoulder frame (have_tracker)
  std::array<bool, 2> have_tracker{false, false};
  /// The tracker pose each sample came from, in the torso reference C, the clutch's anchor
  /// applied (XrOperator::reanchor): what a disengaged arm holds (have_tracker).
  std::array<Pose, 2> X_CT;
  std::array<std::array<double, hand::kHumanJoints>, 2> hand{};  ///< the webxr-hand raw values (have_hand)
  std::array<bool, 2> have_hand{false, false};
  /// The headset's orientation in the torso reference C, in ulna's axes (X where the headset
  /// looks, Y to its left, Z up; identity: looking straight ahead, level), stamped t: a robot's
  /// neck aims its head by it (include/ulna/control/neck.hpp). Once calibrated (C's heading).
  HeadSample head;
  bool have_head = false;
};

class XrOperator {
 public:
  /// `robot_arms`: the robot's arms ([0] right, [1] left), what samples are retargeted onto.
  XrOperator(XrOperatorOptions options, std::array<ArmParams, 2> robot_arms);

  /// The mounting calibration from one frame of the calibration pose: each side's controller, or
  /// where it has none its tracked hand's wrist (a hand's mounting is the WebXR wrist joint's own
  /// frame; the pose gives its shoulder). Returns false with `why` (a side with neither, the
  /// result not a person's: op::validate) and keeps the previous calibration.
  /// The frame is checked first (check_pose(): forearms forward, say, are refused, saying why).
  /// A calibration clears the clutch's anchors.
  bool calibrate(const XrFrame& f, std::string* why);
  bool calibrated() const noexcept { return calibrated_; }
  /// Whether the frame shows the calibration pose, as one plausible operator (XrPoseCheck);
  /// nullopt when it does, else why not (naming the side and the numbers).
  std::optional<std::string> check_pose(const XrFrame& f) const;
  /// The points the last calibration took (after calibrated()).
  const XrCalibrationPoints& calibration_points() const noexcept { return points_; }

  /// The clutch (docs/xr.md, "The clutch"): re-anchors each side so that this frame's tracker
  /// maps to `held_C` (the tracker pose in C the disengaged arm holds: XrInputs::X_CT), and every
  /// later one moves the arm by the hand's motion from here. The `sides` asked for only; a side
  /// without a tracker in `f` keeps its anchor.
  void reanchor(const XrFrame& f, const std::array<Pose, 2>& held_C, std::array<bool, 2> sides = {true, true}) noexcept;
  /// The controllers' calibration (the shoulders are the same in hands_model()).
  const op::OperatorModel& model() const noexcept { return model_; }
  /// Whether a side's controller mounting was calibrated (a side calibrated from its hand alone
  /// has none: its controller, should one appear, is not used until a calibration with it).
  bool controller_calibrated(int side) const noexcept { return controller_cal_[static_cast<std::size_t>(side)]; }
  /// The tracked hands' mounting (the wrist joint's frame, hand_forearm to the elbow).
  const op::OperatorModel& hands_model() const noexcept { return hands_; }

  /// The torso reference of a frame, X_WC (the head's position with the offset, the heading
  /// fixed at calibration).
  Pose torso(const XrFrame& f) const noexcept;
  /// The headset's orientation in W in ulna's axes (X where it looks, Y left, Z up).
  static Eigen::Matrix3d head_axes(const XrPose& head) noexcept;

  /// What drives a side's arm in this frame: its controller (once its mounting is calibrated),
  /// else its tracked hand.
  XrArmSource arm_source(const XrFrame& f, int side) const noexcept;

  /// Everything a frame gives, each hand converted and its forearm estimated once: the tracker
  /// samples in the robot's shoulder frames, stamped `t` [s] (the receiver's clock; none where
  /// neither the controller nor the hand was tracked, or before calibration), and each tracked
  /// hand's angles (hand_angles()).
  XrInputs read(const XrFrame& f, double t) const noexcept;

  /// read()'s tracker samples alone.
  void samples(const XrFrame& f, double t, std::array<TrackerSample, 2>& out, std::array<bool, 2>& have) const noexcept;

  /// The tracker pose (in W) a tracked hand alone implies (options().hand_estimate): the wrist
  /// joint's frame, its forearm axis turned about the wrist to the shoulder-constrained elbow.
  /// Needs calibrated() for the shoulder (else the straight wrist).
  Pose hand_tracker(const hand::XrHandPoses& joints_W, int side, const Pose& X_WC) const noexcept;

  /// A side's tracked hand as the "webxr-hand" layout's raw values (kHumanJoints) [rad]: the wrist's
  /// angles in the forearm of its controller (calibrated) or of hand_tracker(). False: no hand.
  /// (read()'s, for one side.)
  bool hand_angles(const XrFrame& f, int side, std::span<double, hand::kHumanJoints> out) const noexcept;

  const XrOperatorOptions& options() const noexcept { return o_; }

 private:
  /// A side's tracker pose in W (its controller's, or its hand's estimate), before the anchor;
  /// false when neither is tracked. `controller`: it is the controller's.
  bool tracker_W(const XrFrame& f, int side, const Pose& C, Pose& T, bool& controller) const noexcept;

  XrOperatorOptions o_;
  XrPoseCheck check_;
  XrCalibrationPoints points_;
  std::array<Pose, 2> anchor_C_{};  ///< the clutch's: tracker poses in C are anchor * X_CT (identity: none)
  std::array<ArmParams, 2> arms_;
  op::OperatorModel model_, hands_;
  double yaw_ = 0.0;  ///< C's heading in W [rad]
  bool calibrated_ = false;
  std::array<bool, 2> controller_cal_{false, false};
};

/// A tracked hand's joints from the XR reference space to ulna's W (each joint's own axes kept).
hand::XrHandPoses xr_hand_to_world(const hand::XrHandPoses& x) noexcept;

}  // namespace ulna::io
