// BVH motion capture: reading the skeleton and its motion, and turning the forearm bones
// into tracker samples (docs/operators.md).
#pragma once

#include <array>
#include <cstddef>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "ulna/operator.hpp"
#include "ulna/scenarios.hpp"

namespace ulna::io {

struct BvhJoint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();    ///< in the parent's frame [file units]
  std::vector<int> channels;                           ///< 0..2 X/Y/Z position, 3..5 X/Y/Z rotation, in file order
  int first_channel = 0;                               ///< index of this joint's first value in a motion row
  bool has_end_site = false;                           ///< the joint ends the chain: end_site is its tip
  Eigen::Vector3d end_site = Eigen::Vector3d::Zero();  ///< the End Site's offset in this joint's frame [file units]
};

struct Bvh {
  std::vector<BvhJoint> joints;  ///< parents before children (End Sites are not joints)
  double frame_time = 0.0;       ///< [s]
  std::vector<std::vector<double>> frames;
  int joint_index(const std::string& name) const noexcept;
  /// Global rotation and position of every joint in frame k, in the file's axes and units.
  void pose(std::size_t k, std::vector<Eigen::Matrix3d>& R, std::vector<Eigen::Vector3d>& p) const;
};

/// A BVH file's limits: its size, its joints and its frames (a frame count is also checked
/// against what the file's size can hold before anything is allocated).
inline constexpr std::size_t kMaxBvhBytes = std::size_t{256} << 20;  ///< 256 MiB
inline constexpr std::size_t kMaxBvhJoints = 1024;
inline constexpr long kMaxBvhFrames = 10'000'000;
inline constexpr double kMaxBvhCoordinate = 1e7;  ///< |offset| and |position channel| [file units]: 10 000 km in mm
inline constexpr double kMaxBvhAngle = 1e5;       ///< |rotation channel| [deg]: unwrapped angles of some 280 turns

/// Reads a BVH file. Throws std::runtime_error "{path}:{line}: why" for anything wrong: the
/// hierarchy's structure (OFFSET or CHANNELS outside a joint, a second CHANNELS line,
/// unbalanced braces), channel counts, non-finite numbers, a Frame Time outside (0, 10] s,
/// fewer than 1 frame, a frame line whose value count is not the hierarchy's channel count,
/// more or fewer frame lines than Frames: says, and the limits above. A ROOT or JOINT without
/// a name ("ROOT {") is named "(root)" or "(joint N)", N its place in the hierarchy.
Bvh read_bvh(const std::string& path);
/// The same from a stream of `size_bytes` bytes, named `name` in messages.
Bvh read_bvh(std::istream& in, const std::string& name, std::size_t size_bytes);

struct BvhImportOptions {
  double scale = 0.0;  ///< file units to metres; 0: from the skeleton's size (bvh_units)
  /// The bones, by name; empty: found in the hierarchy by their names' common schemes (find_bones).
  std::string chest, right_arm, right_forearm, right_hand, left_arm, left_forearm, left_hand;
  long reference_frame = 0;  ///< the frame whose pose defines the calibration (< 0: from the end)
  std::string up = "auto";   ///< the file's up axis: auto (from the spine), y, z, x, -y, -z, -x
  /// The torso reference: "joints" (the anatomical frame measured in every frame) or "bone"
  /// (measured at the reference frame, then carried by the chest bone's rotation).
  std::string chest_frame = "joints";
};

/// The file's up axis and what decided it.
struct BvhUp {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();  ///< in the file's coordinates
  std::string name = "+y";
  std::string from;
};

/// The skeleton's bones that the import uses (joint indices), and how each was found.
struct BvhBones {
  int root = 0;            ///< the file's root (a ground projection above the pelvis in some sets)
  int hips = -1;           ///< the pelvis: where the legs and the spine branch (find_bones)
  std::vector<int> spine;  ///< the pelvis's child down to the chest, on the way to the arms
  int chest = -1;          ///< where both arms meet (their lowest common ancestor)
  int neck = -1;           ///< toward the head, above the chest or the chest itself (-1: none)
  int head = -1;           ///< (-1: none)
  /// [0] right, [1] left; the upper arm is the shoulder joint (the centre the arm turns
  /// about), the collar the arm's own bone between the chest and it (-1: none)
  std::array<int, 2> collar{-1, -1}, upper_arm{-1, -1}, forearm{-1, -1}, hand{-1, -1};
  /// role -> bone name: root (when not the pelvis), pelvis, spine (names, space-separated),
  /// chest, neck, head, then per side collar, shoulder, elbow, wrist; then the same under the
  /// earlier names hips, right_upper_arm, right_forearm, right_hand, left_...
  std::vector<std::pair<std::string, std::string>> matched;
};

/// Finds the bones: names given in `o` are used as they are; the others are recognised in
/// common naming schemes (docs/operators.md lists them: CMU, Mixamo, LAFAN1, Bandai-Namco,
/// Unreal, DAZ/Poser, 3ds Max Biped, ...) with case and separators varying: each hand by its
/// name, then its forearm and its upper arm up the hierarchy (past twist and roll bones, the
/// upper-arm joint and not the collar); the chest where the arms meet; the pelvis where the
/// legs and the spine branch (not a ground-projection root above it); the neck and head by
/// name, else by structure. Throws std::runtime_error naming what was looked for and not found.
BvhBones find_bones(const Bvh& bvh, const BvhImportOptions& o);

/// How the import scales the file's units to metres.
struct BvhUnits {
  double scale = 0.0;  ///< [m per file unit]
  std::string unit;    ///< "m", "cm", "mm", "inch", "CMU" (0.056444 m), or "given"
  std::string
      from;  ///< what decided it: "bone lengths: height 1.74 m along the bones (...)", "bone lengths: arm 0.55 m ...", "--scale"
};
/// The file's unit: the first of metres, centimetres, millimetres, inches and CMU's units in
/// which the skeleton is a person — 1.4 to 2.1 m tall along its bones (the pelvis to the
/// farthest foot plus the pelvis to the head's top) when it has a head and legs, else (or when
/// that fits no unit) an arm (shoulder to wrist) of 0.4 to 0.8 m. Bone lengths are the OFFSETs
/// (or a joint's position channels at the reference frame), so no pose, rest or first frame,
/// and no bone above the pelvis changes them. Throws when no unit makes it a person (give --scale).
BvhUnits bvh_units(const Bvh& bvh, const BvhBones& bones, std::size_t reference_frame);

struct BvhImport {
  Session session;       ///< world-frame tracker samples and torso samples (ulna axes)
  op::OperatorModel op;  ///< the calibration the skeleton implies (torso reference)
  BvhBones bones;
  BvhUnits units;
  std::size_t reference_frame = 0;
  /// The anatomical chest frame at the reference frame, in ulna's world axes: forward, left,
  /// up as columns (up along the spine, pelvis to neck; left along the shoulder line).
  Eigen::Matrix3d R_WC_reference = Eigen::Matrix3d::Identity();
  /// How far the chest bone's own axes are from it there [rad] (the rest pose's convention).
  double chest_bone_offset = 0.0;
  /// The largest angle over the clip between the anatomical frame and that frame carried by
  /// the chest bone [rad]: how much the spine below the chest and the shoulders moved.
  double chest_drift = 0.0;
  BvhUp up;                 ///< the file's up axis
  std::string chest_frame;  ///< "joints" or "bone" (BvhImportOptions::chest_frame)
};

/// BVH axes (Y up, the character facing +Z) to ulna's (X forward, Y left, Z up).
Eigen::Matrix3d bvh_to_ulna() noexcept;

/// The same for this skeleton: `up` (the file's up axis, BVH's Y by default), the
/// character's left from its right to its left shoulder (upper-arm joint) in frame k's pose,
/// forward = left x up (so a skeleton facing -Z, or whose rest pose faces anywhere, imports
/// the same way).
Eigen::Matrix3d bvh_to_ulna(const Bvh& bvh, int right_arm, int left_arm, std::size_t k,
                            const Eigen::Vector3d& up = Eigen::Vector3d::UnitY());

/// The skeleton's forearms as trackers on the wrists (z toward the elbow), its anatomical
/// chest frame as the torso reference (measured where the joints are at the reference frame:
/// up along the spine, left along the shoulder line; then carried by the chest bone), and the
/// operator calibration of this skeleton. Whatever the rest pose and the bones' axis
/// conventions, the same motion imports to the same robot motion.
BvhImport import_bvh(const Bvh& bvh, const BvhImportOptions& options = {});

}  // namespace ulna::io
