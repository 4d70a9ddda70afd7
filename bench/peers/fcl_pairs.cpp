#include "peers/fcl_pairs.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <limits>

namespace ulna::peers {

struct FclPairs::Impl {
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> shapes;
  fcl::DistanceRequestd request;
};

namespace {

std::shared_ptr<fcl::CollisionGeometryd> make_shape(const geometry::Shape& s) {
  switch (s.type) {
    case geometry::ShapeType::kSphere:
      return std::make_shared<fcl::Sphered>(s.size[0]);
    case geometry::ShapeType::kCapsule:
      return std::make_shared<fcl::Capsuled>(s.size[0], 2 * s.size[1]);
    case geometry::ShapeType::kBox:
      return std::make_shared<fcl::Boxd>(2 * s.size[0], 2 * s.size[1], 2 * s.size[2]);
  }
  return nullptr;
}

fcl::Transform3d transform(const geometry::Shape& s) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = s.R;
  t.translation() = s.p;
  return t;
}

}  // namespace

FclPairs::FclPairs(const geometry::GeometryModel& model) : impl_(std::make_unique<Impl>()), model_(model) {
  for (const auto& g : model.geoms) impl_->shapes.push_back(make_shape(g.shape));
  impl_->request.enable_nearest_points = true;
  impl_->request.enable_signed_distance = false;
  impl_->request.gjk_solver_type = fcl::GST_LIBCCD;
  impl_->request.distance_tolerance = 1e-12;
}

FclPairs::~FclPairs() = default;

geometry::DistanceResult FclPairs::distance(const geometry::Shape& a, const geometry::Shape& b, bool signed_distance) const {
  auto sa = make_shape(a), sb = make_shape(b);
  fcl::DistanceResultd res;
  fcl::DistanceRequestd request = impl_->request;
  request.enable_signed_distance = signed_distance;
  fcl::distance(sa.get(), transform(a), sb.get(), transform(b), request, res);
  geometry::DistanceResult r;
  r.distance = res.min_distance;
  r.p_a = res.nearest_points[0];
  r.p_b = res.nearest_points[1];
  return r;
}

bool FclPairs::collide(const geometry::Shape& a, const geometry::Shape& b) const {
  auto sa = make_shape(a), sb = make_shape(b);
  fcl::CollisionRequestd request;
  request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::CollisionResultd result;
  fcl::collide(sa.get(), transform(a), sb.get(), transform(b), request, result);
  return result.isCollision();
}

double FclPairs::all_pairs(const geometry::GeometryData& data, std::vector<geometry::DistanceResult>& out) const {
  out.resize(model_.pairs.size());
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < model_.pairs.size(); ++i) {
    const auto& p = model_.pairs[i];
    fcl::DistanceResultd res;
    fcl::distance(impl_->shapes[p.a].get(), transform(data.shapes[p.a]), impl_->shapes[p.b].get(), transform(data.shapes[p.b]),
                  impl_->request, res);
    out[i].distance = res.min_distance;
    out[i].p_a = res.nearest_points[0];
    out[i].p_b = res.nearest_points[1];
    best = std::min(best, res.min_distance);
  }
  return best;
}

}  // namespace ulna::peers
