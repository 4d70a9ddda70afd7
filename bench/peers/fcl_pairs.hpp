// FCL 0.7 as the peer of ulna's narrowphase: brute force over every pair, libccd GJK/EPA.
#pragma once

#include <memory>
#include <vector>

#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::peers {

class FclPairs {
 public:
  explicit FclPairs(const geometry::GeometryModel& model);
  ~FclPairs();

  /// FCL's distance of two posed shapes (nearest points in the world). `signed_distance`
  /// selects FCL's signed path (libccd GJK/EPA for every shape pair, tolerance about 1e-8);
  /// otherwise FCL's closed forms (sphere, capsule) or GJK at distance_tolerance 1e-12,
  /// which gives 0 for overlapping shapes.
  geometry::DistanceResult distance(const geometry::Shape& a, const geometry::Shape& b, bool signed_distance = true) const;

  /// FCL's boolean collision test (GJK on the shapes): true when they overlap. FCL's signed
  /// distance (EPA) asserts on some degenerate overlaps, so overlaps are checked with this.
  bool collide(const geometry::Shape& a, const geometry::Shape& b) const;

  /// Every pair of the model, brute force, into `out` (model.pairs.size()). Returns the
  /// minimum distance.
  double all_pairs(const geometry::GeometryData& data, std::vector<geometry::DistanceResult>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const geometry::GeometryModel& model_;
};

}  // namespace ulna::peers
