// Exact signed distances between spheres, capsules and boxes (include/ulna/geometry/distance.hpp).
#include "ulna/geometry/distance.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace ulna::geometry {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kTiny = 1e-15;

inline double clamp01(double x) noexcept { return x < 0 ? 0 : (x > 1 ? 1 : x); }

// The core segment of a sphere (a point) or capsule, in the world.
inline void core_segment(const Shape& s, Vector3d& c0, Vector3d& c1) noexcept {
  const double hl = s.type == ShapeType::kCapsule ? s.size[1] : 0.0;
  c0 = s.p - hl * s.R.col(2);
  c1 = s.p + hl * s.R.col(2);
}

// Any unit vector perpendicular to v (|v| > 0), or x when v = 0.
inline Vector3d some_normal(const Vector3d& v) noexcept {
  if (v.squaredNorm() < kTiny) return Vector3d::UnitX();
  const Vector3d t = std::abs(v.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  return v.cross(t).normalized();
}

DistanceResult core_core(const Shape& a, const Shape& b) noexcept {
  Vector3d a0, a1, b0, b1, ca, cb;
  core_segment(a, a0, a1);
  core_segment(b, b0, b1);
  const double d2 = closest_points_segments(a0, a1, b0, b1, ca, cb);
  const double d = std::sqrt(d2);
  const Vector3d n = d > 1e-12 ? Vector3d((cb - ca) / d) : some_normal(a1 - a0);
  DistanceResult r;
  r.distance = d - a.size[0] - b.size[0];
  r.p_a = ca + a.size[0] * n;
  r.p_b = cb - b.size[0] * n;
  return r;
}

// The part t in [t_in, t_out] of the segment q(t) = a + t b inside the box |x_i| <= h_i (slab
// test); hits is false when the segment misses the box.
struct SlabSpan {
  double t_in = 0.0, t_out = 1.0;
  bool hits = true;
};

SlabSpan slab_span(const Vector3d& a, const Vector3d& b, const Vector3d& h) noexcept {
  SlabSpan s;
  for (int i = 0; i < 3 && s.hits; ++i) {
    if (std::abs(b[i]) < kTiny) {
      if (std::abs(a[i]) > h[i]) s.hits = false;
    } else {
      double t1 = (-h[i] - a[i]) / b[i], t2 = (h[i] - a[i]) / b[i];
      if (t1 > t2) std::swap(t1, t2);
      s.t_in = std::max(s.t_in, t1);
      s.t_out = std::min(s.t_out, t2);
      if (s.t_in > s.t_out) s.hits = false;
    }
  }
  return s;
}

// A parameter t of the segment and the value there of the function minimised.
struct SegmentMin {
  double t, value;
};

// The deepest point of the segment's span inside the box: the minimum of f(t) = max_i (|a_i + t b_i| - h_i),
// the box's signed distance field, a convex piecewise-linear function: its minimum is at an end or where
// two of the six lines sigma (a_i + t b_i) - h_i cross.
SegmentMin deepest_inside(const Vector3d& a, const Vector3d& b, const Vector3d& h, const SlabSpan& span) noexcept {
  auto f = [&](double t) {
    double m = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) m = std::max(m, std::abs(a[i] + t * b[i]) - h[i]);
    return m;
  };
  const double t_in = span.t_in, t_out = span.t_out;
  double best_t = t_in, best = f(t_in);
  const double fo = f(t_out);
  if (fo < best) best = fo, best_t = t_out;
  for (int i = 0; i < 6; ++i) {
    for (int j = i + 1; j < 6; ++j) {
      const int ai = i / 2, aj = j / 2;
      const double si = (i % 2) ? -1.0 : 1.0, sj = (j % 2) ? -1.0 : 1.0;
      const double den = si * b[ai] - sj * b[aj];
      if (std::abs(den) < kTiny) continue;
      const double t = (sj * a[aj] - h[aj] - si * a[ai] + h[ai]) / den;
      if (t <= t_in || t >= t_out) continue;
      const double v = f(t);
      if (v < best) best = v, best_t = t;
    }
  }
  return {best_t, best};
}

// The segment crosses the box: the witnesses at its deepest point (the box's witness on the nearest
// face) and the signed distance, negative.
double segment_box_inside(const Vector3d& a, const Vector3d& b, const Vector3d& h, double r, const SlabSpan& span,
                          Vector3d& seg_pt, Vector3d& box_pt) noexcept {
  const SegmentMin deepest = deepest_inside(a, b, h, span);
  const double best_t = deepest.t;
  seg_pt = a + best_t * b;
  int k = 0;
  double kv = std::abs(seg_pt[0]) - h[0];
  for (int i = 1; i < 3; ++i) {
    const double v = std::abs(seg_pt[i]) - h[i];
    if (v > kv) kv = v, k = i;
  }
  const double sign = seg_pt[k] >= 0 ? 1.0 : -1.0;
  box_pt = seg_pt;
  box_pt[k] = sign * h[k];
  // The capsule's witness: the surface point at the deepest core point, toward the inside
  // of the box (-n), kept on the surface (perpendicular to the core where the core
  // continues in that direction).
  Vector3d v = Vector3d::Zero();
  v[k] = -sign;
  const double len2 = b.squaredNorm();
  if (r > 0 && len2 > kTiny) {
    const Vector3d u = b / std::sqrt(len2);
    const double vu = v.dot(u);
    const bool cap = (best_t <= 0.0 && vu <= 0.0) || (best_t >= 1.0 && vu >= 0.0);
    if (!cap) {
      const Vector3d w = v - vu * u;
      v = w.squaredNorm() > 1e-24 ? Vector3d(w.normalized()) : some_normal(u);
    }
  }
  seg_pt += r * v;
  return deepest.value - r;
}

// The segment's nearest point to the box when it misses it: the minimum of the squared distance to
// the box, a convex piecewise quadratic in t whose pieces change where the segment crosses a slab
// plane x_i = +-h_i.
SegmentMin nearest_outside(const Vector3d& a, const Vector3d& b, const Vector3d& h) noexcept {
  double ts[8];
  int nt = 0;
  ts[nt++] = 0.0;
  ts[nt++] = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(b[i]) < kTiny) continue;
    for (double s : {-1.0, 1.0}) {
      const double t = (s * h[i] - a[i]) / b[i];
      if (t > 0.0 && t < 1.0) ts[nt++] = t;
    }
  }
  for (int i = 1; i < nt; ++i) {  // insertion sort of at most 8 values
    for (int j = i; j > 0 && ts[j - 1] > ts[j]; --j) std::swap(ts[j - 1], ts[j]);
  }
  auto g = [&](double t) {
    double s = 0;
    for (int i = 0; i < 3; ++i) {
      const double e = std::abs(a[i] + t * b[i]) - h[i];
      if (e > 0) s += e * e;
    }
    return s;
  };
  double best_t = 0.0, best = g(0.0);
  for (int k = 0; k < nt; ++k) {
    const double v = g(ts[k]);
    if (v < best) best = v, best_t = ts[k];
    if (k + 1 == nt) break;
    const double lo = ts[k], hi = ts[k + 1], mid = 0.5 * (lo + hi);
    double num = 0.0, den = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double q = a[i] + mid * b[i];
      if (std::abs(q) <= h[i]) continue;
      const double s = q > 0 ? 1.0 : -1.0;
      num -= b[i] * (a[i] - s * h[i]);
      den += b[i] * b[i];
    }
    if (den <= 0.0) continue;
    const double t = std::clamp(num / den, lo, hi);
    const double vt = g(t);
    if (vt < best) best = vt, best_t = t;
  }
  return {best_t, best};
}

// Segment q(t) = a + t b, t in [0, 1], against the box |x_i| <= h_i (all in the box frame),
// grown by radius r. Returns the signed distance; core_pt / box_pt are the witnesses before
// growing (the point of the segment and the point on the box surface).
double segment_box_local(const Vector3d& a, const Vector3d& b, const Vector3d& h, double r, Vector3d& seg_pt,
                         Vector3d& box_pt) noexcept {
  const SlabSpan span = slab_span(a, b, h);
  if (span.hits) return segment_box_inside(a, b, h, r, span, seg_pt, box_pt);
  const SegmentMin nearest = nearest_outside(a, b, h);
  seg_pt = a + nearest.t * b;
  box_pt = seg_pt.cwiseMax(-h).cwiseMin(h);
  const double d = std::sqrt(nearest.value);
  const Vector3d n = d > 0 ? Vector3d((box_pt - seg_pt) / d) : Vector3d::UnitX();
  seg_pt += r * n;
  return d - r;
}

DistanceResult core_box(const Shape& c, const Shape& box) noexcept {
  Vector3d c0, c1;
  core_segment(c, c0, c1);
  const Vector3d a = box.R.transpose() * (c0 - box.p);
  const Vector3d b = box.R.transpose() * (c1 - c0);
  Vector3d seg_pt, box_pt;
  DistanceResult r;
  r.distance = segment_box_local(a, b, box.size, c.size[0], seg_pt, box_pt);
  r.p_a = box.p + box.R * seg_pt;
  r.p_b = box.p + box.R * box_pt;
  return r;
}

DistanceResult box_box(const Shape& A, const Shape& B) noexcept {
  // Separating axis test in A's frame: C = R_A^T R_B, t = R_A^T (p_B - p_A).
  const Matrix3d C = A.R.transpose() * B.R;
  const Vector3d t = A.R.transpose() * (B.p - A.p);
  const Matrix3d absC = C.cwiseAbs().array() + 1e-14;
  const Vector3d& ha = A.size;
  const Vector3d& hb = B.size;
  double min_overlap = std::numeric_limits<double>::infinity();
  Vector3d min_axis = Vector3d::UnitX();  // in A's frame, unit
  bool separated = false;
  auto test = [&](const Vector3d& L) {
    const double n = L.norm();
    if (n < 1e-9) return;  // parallel edges: covered by the face axes
    const Vector3d u = L / n;
    const double ra = ha.dot(u.cwiseAbs());
    const double rb = hb.dot((C.transpose() * u).cwiseAbs());
    const double s = u.dot(t);
    const double overlap = ra + rb - std::abs(s);
    if (overlap < 0) separated = true;
    if (overlap < min_overlap) {
      min_overlap = overlap;
      min_axis = s >= 0 ? u : Vector3d(-u);
    }
  };
  for (int i = 0; i < 3; ++i) test(Vector3d::Unit(i));
  for (int j = 0; j < 3; ++j) test(C.col(j));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) test(Vector3d::Unit(i).cross(C.col(j)));
  }
  (void)absC;
  DistanceResult r;
  if (!separated) {
    // Overlapping: the minimum translation distance; witnesses are the supports along it.
    const Vector3d n = A.R * min_axis;  // world, from A toward B
    const Vector3d sa = (A.R.transpose() * n).cwiseSign().cwiseProduct(ha);
    const Vector3d sb = (B.R.transpose() * -n).cwiseSign().cwiseProduct(hb);
    r.distance = -min_overlap;
    r.p_a = A.p + A.R * sa;
    r.p_b = B.p + B.R * sb;
    return r;
  }
  // Separated: the closest points include a point on an edge of one box.
  r.distance = std::numeric_limits<double>::infinity();
  const Shape* boxes[2] = {&A, &B};
  for (int which = 0; which < 2; ++which) {
    const Shape& E = *boxes[which];      // edges of E ...
    const Shape& F = *boxes[1 - which];  // ... against box F
    for (int axis = 0; axis < 3; ++axis) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (double su : {-1.0, 1.0}) {
        for (double sv : {-1.0, 1.0}) {
          Vector3d e0 = Vector3d::Zero();
          e0[u] = su * E.size[u];
          e0[v] = sv * E.size[v];
          e0[axis] = -E.size[axis];
          Vector3d e1 = e0;
          e1[axis] = E.size[axis];
          const Vector3d w0 = E.p + E.R * e0, w1 = E.p + E.R * e1;
          const Vector3d a = F.R.transpose() * (w0 - F.p), b = F.R.transpose() * (w1 - w0);
          Vector3d seg_pt, box_pt;
          const double d = segment_box_local(a, b, F.size, 0.0, seg_pt, box_pt);
          if (d < r.distance) {
            r.distance = d;
            const Vector3d pe = F.p + F.R * seg_pt, pf = F.p + F.R * box_pt;
            r.p_a = which == 0 ? pe : pf;
            r.p_b = which == 0 ? pf : pe;
          }
        }
      }
    }
  }
  return r;
}

}  // namespace

double closest_points_segments(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0, const Vector3d& q1, Vector3d& on_p,
                               Vector3d& on_q) noexcept {
  // Ericson, Real-Time Collision Detection, 5.1.9.
  const Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s, t;
  if (a <= kTiny && e <= kTiny) {
    s = t = 0.0;
  } else if (a <= kTiny) {
    s = 0.0;
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      t = 0.0;
      s = clamp01(-c / a);
    } else {
      const double b = d1.dot(d2);
      const double den = std::max(0.0, a * e - b * b);
      s = den > kTiny ? clamp01((b * f - c * e) / den) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-c / a);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((b - c) / a);
      }
    }
  }
  on_p = p0 + s * d1;
  on_q = q0 + t * d2;
  return (on_p - on_q).squaredNorm();
}

DistanceResult signed_distance(const Shape& a, const Shape& b) noexcept {
  const bool box_a = a.type == ShapeType::kBox, box_b = b.type == ShapeType::kBox;
  if (!box_a && !box_b) return core_core(a, b);
  if (box_a && box_b) return box_box(a, b);
  if (box_b) return core_box(a, b);
  DistanceResult r = core_box(b, a);
  std::swap(r.p_a, r.p_b);
  return r;
}

double bounding_radius(const Shape& s) noexcept {
  switch (s.type) {
    case ShapeType::kSphere:
      return s.size[0];
    case ShapeType::kCapsule:
      return s.size[0] + s.size[1];
    case ShapeType::kBox:
      return s.size.norm();
  }
  return 0.0;
}

}  // namespace ulna::geometry
