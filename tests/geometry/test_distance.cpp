// ulna's exact primitive distances against FCL 0.7 (libccd GJK/EPA and FCL's own closed forms).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "peers/fcl_pairs.hpp"
#include "ulna/geometry/distance.hpp"

namespace ulna::geometry {
namespace {

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

Shape random_shape(std::mt19937_64& rng, ShapeType type) {
  std::uniform_real_distribution<double> r(0.005, 0.05), hl(0.0, 0.15), h(0.01, 0.12), pos(-0.15, 0.15);
  Shape s;
  s.type = type;
  if (type == ShapeType::kSphere) s.size = {r(rng), 0, 0};
  if (type == ShapeType::kCapsule) s.size = {r(rng), hl(rng), 0};
  if (type == ShapeType::kBox) s.size = {h(rng), h(rng), h(rng)};
  s.R = random_rotation(rng);
  s.p = {pos(rng), pos(rng), pos(rng)};
  return s;
}

/// Distance from a point to the surface of a shape (0 when the point is on it).
double surface_distance(const Shape& s, const Eigen::Vector3d& x) {
  const Eigen::Vector3d q = s.R.transpose() * (x - s.p);
  if (s.type == ShapeType::kBox) {
    const Eigen::Vector3d d = q.cwiseAbs() - s.size;
    const double outside = d.cwiseMax(0.0).norm(), inside = std::min(d.maxCoeff(), 0.0);
    return std::abs(outside + inside);
  }
  const double hl = s.type == ShapeType::kCapsule ? s.size[1] : 0.0;
  const Eigen::Vector3d c(0, 0, std::clamp(q.z(), -hl, hl));
  return std::abs((q - c).norm() - s.size[0]);
}

/// Independent reference for a sphere or capsule against a box: the point-box distance is
/// convex along the core segment, so a ternary search finds its minimum to ~1e-15.
double reference_core_box(const Shape& core, const Shape& box) {
  const double hl = core.type == ShapeType::kCapsule ? core.size[1] : 0.0;
  const Eigen::Vector3d a = core.p - hl * core.R.col(2), b = core.p + hl * core.R.col(2);
  auto point_box = [&](double t) {
    const Eigen::Vector3d q = box.R.transpose() * (a + t * (b - a) - box.p);
    return (q.cwiseAbs() - box.size).cwiseMax(0.0).norm();
  };
  double lo = 0, hi = 1;
  for (int i = 0; i < 200; ++i) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (point_box(m1) < point_box(m2))
      hi = m2;
    else
      lo = m1;
  }
  return std::min({point_box(0.5 * (lo + hi)), point_box(0.0), point_box(1.0)}) - core.size[0];
}

struct Combo {
  ShapeType a, b;
  const char* name;
};
const Combo kCombos[] = {{ShapeType::kSphere, ShapeType::kSphere, "sphere_sphere"},
                         {ShapeType::kSphere, ShapeType::kCapsule, "sphere_capsule"},
                         {ShapeType::kCapsule, ShapeType::kCapsule, "capsule_capsule"},
                         {ShapeType::kSphere, ShapeType::kBox, "sphere_box"},
                         {ShapeType::kCapsule, ShapeType::kBox, "capsule_box"},
                         {ShapeType::kBox, ShapeType::kCapsule, "box_capsule"},
                         {ShapeType::kBox, ShapeType::kBox, "box_box"}};

class Distance : public ::testing::TestWithParam<Combo> {};
INSTANTIATE_TEST_SUITE_P(Shapes, Distance, ::testing::ValuesIn(kCombos),
                         [](const auto& info) { return std::string(info.param.name); });

TEST_P(Distance, SeparatedShapesAgreeWithFclTo1e9) {
  const Combo c = GetParam();
  std::mt19937_64 rng(100 + 10 * static_cast<int>(c.a) + static_cast<int>(c.b));
  GeometryModel empty;
  peers::FclPairs fcl(empty);
  int separated = 0;
  double worst = 0;
  for (int n = 0; n < 4000; ++n) {
    const Shape a = random_shape(rng, c.a), b = random_shape(rng, c.b);
    const DistanceResult u = signed_distance(a, b);
    if (u.distance <= 1e-4) continue;  // this test: clearly separated pairs
    ++separated;
    const DistanceResult f = fcl.distance(a, b, /*signed_distance=*/false);
    worst = std::max(worst, std::abs(u.distance - f.distance));
    const bool curved_vs_box = (c.a == ShapeType::kBox) != (c.b == ShapeType::kBox);
    if (curved_vs_box) {
      // FCL runs GJK on a curved shape against a box: it stops about 1e-7 short. ulna is
      // never further than FCL, and matches an independent exact reference.
      ASSERT_NEAR(u.distance, f.distance, 2e-7) << c.name << " n = " << n;
      ASSERT_LE(u.distance, f.distance + 1e-12) << c.name << " n = " << n;
      const double ref = c.a == ShapeType::kBox ? reference_core_box(b, a) : reference_core_box(a, b);
      ASSERT_NEAR(u.distance, ref, 1e-10) << c.name << " n = " << n;
    } else {
      ASSERT_NEAR(u.distance, f.distance, 1e-9) << c.name << " n = " << n;
    }
    ASSERT_NEAR((u.p_b - u.p_a).norm(), u.distance, 1e-9);
    ASSERT_LE(surface_distance(a, u.p_a), 1e-9);
    ASSERT_LE(surface_distance(b, u.p_b), 1e-9);
  }
  EXPECT_GT(separated, 500);
  RecordProperty("worst_vs_fcl", testing::PrintToString(worst));
}

TEST_P(Distance, OverlapsAreNegativeWhereFclSaysSo) {
  const Combo c = GetParam();
  std::mt19937_64 rng(200 + 10 * static_cast<int>(c.a) + static_cast<int>(c.b));
  GeometryModel empty;
  peers::FclPairs fcl(empty);
  int overlapping = 0, agree = 0;
  (void)agree;
  for (int n = 0; n < 4000; ++n) {
    Shape a = random_shape(rng, c.a), b = random_shape(rng, c.b);
    b.p = a.p + 0.3 * (b.p - a.p);  // pull them together
    const DistanceResult u = signed_distance(a, b);
    if (std::abs(u.distance) < 1e-6) continue;  // grazing: either answer is right
    const bool fcl_overlap = fcl.collide(a, b);
    if (fcl_overlap) ++overlapping;
    if ((u.distance < 0) == fcl_overlap) ++agree;
    ASSERT_EQ(u.distance < 0, fcl_overlap) << c.name << " n = " << n << ": ulna " << u.distance;
    // witnesses lie on the surfaces in every case
    ASSERT_LE(surface_distance(a, u.p_a), 1e-9) << c.name;
    ASSERT_LE(surface_distance(b, u.p_b), 1e-9) << c.name;
    // the depth is never deeper than the shapes allow
    ASSERT_GE(u.distance, -2 * (bounding_radius(a) + bounding_radius(b)));
  }
  EXPECT_GT(overlapping, 200) << "the test should produce overlaps";
  RecordProperty("overlapping", overlapping);
}

TEST(Distance, CapsuleCapsulePenetrationDepthIsExact) {
  // two parallel capsules r = 0.02, cores 0.03 apart: they overlap by 0.01
  Shape a, b;
  a.type = b.type = ShapeType::kCapsule;
  a.size = b.size = {0.02, 0.1, 0};
  b.p = {0.03, 0, 0};
  const DistanceResult r = signed_distance(a, b);
  EXPECT_NEAR(r.distance, -0.01, 1e-15);
}

TEST(Distance, BoxBoxPenetrationIsTheMinimumTranslation) {
  Shape a, b;
  a.type = b.type = ShapeType::kBox;
  a.size = {0.1, 0.1, 0.1};
  b.size = {0.05, 0.05, 0.05};
  b.p = {0.13, 0.02, 0};  // overlaps 0.02 along x
  EXPECT_NEAR(signed_distance(a, b).distance, -0.02, 1e-15);
  b.p = {0.2, 0.0, 0.0};  // 0.05 apart along x
  EXPECT_NEAR(signed_distance(a, b).distance, 0.05, 1e-15);
}

TEST(Distance, CapsuleThroughABoxIsDeepestPointMinusRadius) {
  Shape c, box;
  c.type = ShapeType::kCapsule;
  c.size = {0.01, 0.2, 0};  // a long rod along z through the box centre
  box.type = ShapeType::kBox;
  box.size = {0.05, 0.08, 0.1};
  const DistanceResult r = signed_distance(c, box);
  EXPECT_NEAR(r.distance, -0.05 - 0.01, 1e-15);  // deepest core point 0.05 from the nearest face
}

}  // namespace
}  // namespace ulna::geometry
