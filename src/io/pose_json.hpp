// JSON forms of poses and joint angles used by the CLI and session files (docs/formats.md).
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

#include "io/json_input.hpp"
#include "ulna/arm_kinematics.hpp"

namespace ulna::io {

/// A quaternion's norm must be 1 within this, in every pose reader (poses, sessions).
inline constexpr double kUnitQuaternionTolerance = 1e-3;

/// One tracker pose: {"t": s, "p": [x, y, z], "R": [[3x3] row-major]} or
/// {"t": s, "p": [...], "quat": [w, x, y, z]}; "t" is optional.
struct PoseSample {
  std::optional<double> t;  ///< time [s]
  Pose X;                   ///< pose of the tracker in the shoulder frame
};

/// Parses a pose sample. Returns an empty string on success, else why it failed.
/// Checks shapes, finiteness and that R is a rotation; a quaternion must have unit norm
/// within 1e-3 (it is then normalised).
std::string parse_pose_sample(const nlohmann::json& j, PoseSample& out);

/// Parses {"q": [q1, ..., q5]} or [q1, ..., q6] into `q` (missing q6 = 0).
std::string parse_arm_angles(const nlohmann::json& j, ArmAngles& q);

/// Reads a fixed-size array of finite numbers; returns an error message or "".
std::string read_vector(const nlohmann::json& j, const char* name, double* out, std::size_t n);

nlohmann::json to_json(const Eigen::Vector3d& v);
nlohmann::json to_json(const Eigen::Matrix3d& R);  ///< row-major [[r00, r01, r02], ...]

/// Parses a side name ("right" / "left").
std::optional<Side> parse_side(const std::string& s);

}  // namespace ulna::io
