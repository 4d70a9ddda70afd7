// BVH motion capture: reading the skeleton and its motion, and turning the forearm bones
// into tracker samples (docs/operators.md).
#pragma once

#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ulna/operator.hpp"
#include "ulna/scenarios.hpp"

namespace ulna::io {

struct BvhJoint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< in the parent's frame [file units]
  std::vector<int> channels;  ///< 0..2 X/Y/Z position, 3..5 X/Y/Z rotation, in file order
  int first_channel = 0;      ///< index of this joint's first value in a motion row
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

/// Reads a BVH file. Throws std::runtime_error "{path}:{line}: why" for anything wrong: the
/// hierarchy's structure (OFFSET or CHANNELS outside a joint, a second CHANNELS line,
/// unbalanced braces), channel counts, non-finite numbers, a Frame Time outside (0, 10] s,
/// fewer than 1 frame, a frame line whose value count is not the hierarchy's channel count,
/// more or fewer frame lines than Frames: says, and the limits above.
Bvh read_bvh(const std::string& path);
/// The same from a stream of `size_bytes` bytes, named `name` in messages.
Bvh read_bvh(std::istream& in, const std::string& name, std::size_t size_bytes);

struct BvhImportOptions {
  double scale = 0.056444;    ///< file units to metres (CMU's BVH conversions)
  std::string chest = "Spine1";
  std::string right_arm = "RightArm", right_forearm = "RightForeArm", right_hand = "RightHand";
  std::string left_arm = "LeftArm", left_forearm = "LeftForeArm", left_hand = "LeftHand";
};

struct BvhImport {
  Session session;            ///< world-frame tracker samples and torso samples (ulna axes)
  op::OperatorModel op;       ///< the calibration the skeleton implies (torso reference)
};

/// BVH axes (Y up, the character facing +Z) to ulna's (X forward, Y left, Z up).
Eigen::Matrix3d bvh_to_ulna() noexcept;

/// The same for this skeleton: Y up, the character's left from its right to its left
/// shoulder in the rest pose, forward = left x up (a skeleton facing -Z works too).
Eigen::Matrix3d bvh_to_ulna(const Bvh& bvh, const std::string& right_arm, const std::string& left_arm);

/// The skeleton's forearm bones as trackers on the wrist (z toward the elbow), the chest bone
/// as the torso reference, and the operator calibration of this skeleton.
BvhImport import_bvh(const Bvh& bvh, const BvhImportOptions& options = {});

}  // namespace ulna::io
