// ulna — exact signed distances between the primitives the robot is made of.
//
// Spheres and capsules are a core (point or segment) grown by a radius; boxes are exact.
// The signed distance is negative when the shapes overlap:
//   core/core        (sphere, capsule):  |closest core points| - r_a - r_b
//   core/box         min over the core of the box's signed distance field, minus r
//   box/box          separation; when overlapping, minus the smallest overlap over the
//                    15 separating-axis candidates (the minimum translation distance)
// Witness points lie on the two surfaces. All routines are allocation-free and noexcept;
// tests/geometry/test_distance.cpp checks them against FCL 0.7.
#pragma once

#include <Eigen/Core>

namespace ulna::geometry {

enum class ShapeType : unsigned char { kSphere, kCapsule, kBox };

/// A primitive in the world: frame (R, p) and size.
///   sphere:  radius = size[0]
///   capsule: radius = size[0], half-length of the core segment along the frame's z = size[1]
///   box:     half-sizes size[0..2] along the frame's x, y, z
struct Shape {
  ShapeType type = ShapeType::kSphere;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

struct DistanceResult {
  double distance = 0.0;                          ///< signed [m]; < 0 overlapping
  Eigen::Vector3d p_a = Eigen::Vector3d::Zero();  ///< witness on shape a (world) [m]
  Eigen::Vector3d p_b = Eigen::Vector3d::Zero();  ///< witness on shape b (world) [m]
};

/// Signed distance and witness points between two shapes.
DistanceResult signed_distance(const Shape& a, const Shape& b) noexcept;

/// Radius of a sphere about the shape's origin that contains it [m].
double bounding_radius(const Shape& s) noexcept;

/// Closest points of segments [p0, p1] and [q0, q1]; returns the squared distance.
double closest_points_segments(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                               const Eigen::Vector3d& q1, Eigen::Vector3d& on_p, Eigen::Vector3d& on_q) noexcept;

}  // namespace ulna::geometry
