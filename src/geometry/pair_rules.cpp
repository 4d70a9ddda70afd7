// How avoidance treats each pair, decided from the model (include/ulna/geometry/pair_rules.hpp).
#include "ulna/geometry/pair_rules.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace ulna::geometry {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The bodies from the one below `ancestor` down to `descendant`, or empty when `ancestor` is
/// not an ancestor of `descendant`.
std::vector<int> path_below(const GeometryModel& G, int ancestor, int descendant) {
  std::vector<int> path;
  for (int b = descendant; b >= 0 && b != ancestor; b = G.bodies[static_cast<std::size_t>(b)].parent) path.push_back(b);
  if (path.empty() || G.bodies[static_cast<std::size_t>(path.back())].parent != ancestor) return {};
  std::reverse(path.begin(), path.end());
  return path;
}

/// The distance between a geom of `ancestor` and one of the last body of `path` for the
/// angles of the path's joints (in order), in the ancestor's frame: nothing else matters.
struct PathPair {
  const GeometryModel* model = nullptr;
  std::vector<int> path;
  int geom_a = -1, geom_d = -1;  ///< on the ancestor, on the descendant
  std::vector<double> lo, hi;    ///< each path joint's range [rad]

  double distance(std::span<const double> angles) const {
    const GeometryModel& G = *model;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    std::size_t k = 0;
    for (int b : path) {
      const auto& body = G.bodies[static_cast<std::size_t>(b)];
      p += R * body.pos;
      R = R * body.R;
      for (int j = 0; j < body.joint_count; ++j, ++k) {
        const auto& joint = G.joints[static_cast<std::size_t>(body.first_joint + j)];
        const Eigen::Vector3d anchor = p + R * joint.anchor;
        R = R * Eigen::AngleAxisd(angles[k], joint.axis).toRotationMatrix();
        p = anchor - R * joint.anchor;
      }
    }
    const auto& gd = G.geoms[static_cast<std::size_t>(geom_d)];
    Shape d = gd.shape;
    d.R = R * gd.shape.R;
    d.p = p + R * gd.shape.p;
    return signed_distance(G.geoms[static_cast<std::size_t>(geom_a)].shape, d).distance;
  }
};

/// Coordinate descent from `q` (halving the steps), a sampled minimum made local.
double refine(const PathPair& pp, std::vector<double>& q, double best, double touch) {
  std::vector<double> step(q.size());
  for (std::size_t k = 0; k < q.size(); ++k) step[k] = (pp.hi[k] - pp.lo[k]) / 16.0;
  for (int round = 0; round < 10 && best > touch; ++round) {
    bool improved = true;
    while (improved && best > touch) {
      improved = false;
      for (std::size_t k = 0; k < q.size(); ++k) {
        for (double dir : {-1.0, 1.0}) {
          const double keep = q[k];
          q[k] = std::clamp(keep + dir * step[k], pp.lo[k], pp.hi[k]);
          const double d = pp.distance(q);
          if (d < best)
            best = d, improved = true;
          else
            q[k] = keep;
        }
      }
    }
    for (double& s : step) s *= 0.5;
  }
  return best;
}

/// The smallest distance over the path's joints: a grid for one or two joints, seeded
/// uniform samples for more, then refined; stops once touching.
double min_over_path(const PathPair& pp, int samples, unsigned seed, double touch) {
  const std::size_t n = pp.lo.size();
  std::vector<double> q(n), best_q(n);
  if (n == 0) return pp.distance(q);
  const int per = n == 1 ? samples : n == 2 ? static_cast<int>(std::sqrt(samples)) : 0;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double best = kInf;
  for (int s = 0; s < samples && best > touch; ++s) {
    for (std::size_t k = 0, r = static_cast<std::size_t>(s); k < n; ++k) {
      const double f = per > 1 ? static_cast<double>(r % static_cast<std::size_t>(per)) / (per - 1) : u(rng);
      if (per > 1) r /= static_cast<std::size_t>(per);
      q[k] = pp.lo[k] + (pp.hi[k] - pp.lo[k]) * f;
    }
    const double d = pp.distance(q);
    if (d < best) best = d, best_q = q;
    if (per > 1 && s + 1 >= static_cast<int>(std::pow(per, static_cast<double>(n)))) break;
  }
  return best > touch ? refine(pp, best_q, best, touch) : best;
}

/// The pair's bodies one the other's ancestor: the minimum over the joints between (and how
/// many); +inf (and 0) otherwise.
std::pair<double, int> closest_between(const GeometryModel& G, const GeometryModel::Pair& pair, std::span<const double> lower,
                                       std::span<const double> upper, const PairRuleOptions& o, unsigned seed) {
  const int ba = G.geoms[static_cast<std::size_t>(pair.a)].body, bb = G.geoms[static_cast<std::size_t>(pair.b)].body;
  PathPair pp{&G, path_below(G, ba, bb), pair.a, pair.b, {}, {}};
  if (pp.path.empty()) pp = PathPair{&G, path_below(G, bb, ba), pair.b, pair.a, {}, {}};
  if (pp.path.empty()) return {kInf, 0};
  for (int b : pp.path) {
    const auto& body = G.bodies[static_cast<std::size_t>(b)];
    for (int j = 0; j < body.joint_count; ++j) {
      const auto a = static_cast<std::size_t>(G.joints[static_cast<std::size_t>(body.first_joint + j)].qpos);
      pp.lo.push_back(std::max(lower[a], -std::numbers::pi));
      pp.hi.push_back(std::min(upper[a], std::numbers::pi));
    }
  }
  return {min_over_path(pp, o.samples, seed, o.touch_distance), static_cast<int>(pp.lo.size())};
}

}  // namespace

std::string_view to_string(PairRule r) noexcept {
  switch (r) {
    case PairRule::kScaled:
      return "scaled";
    case PairRule::kGuarded:
      return "guarded";
    case PairRule::kExcluded:
      return "excluded";
  }
  return "unknown";
}

std::string_view to_string(PairReason r) noexcept {
  switch (r) {
    case PairReason::kSeedPair:
      return "the seed's pair: slowed within the band";
    case PairReason::kCanTouch:
      return "the robot against itself: held at its limit, retreats inside it";
    case PairReason::kCannotTouch:
      return "cannot touch over the joints between its bodies";
    case PairReason::kTouchingAtRest:
      return "touching at rest";
    case PairReason::kNeckGroup:
      return "a head on a neck: the neck slowed within the band, as an arm";
  }
  return "unknown";
}

bool is_seed_pair(const GeometryModel& G, const GeometryModel::Pair& pair) noexcept {
  const auto& A = G.bodies[static_cast<std::size_t>(G.geoms[static_cast<std::size_t>(pair.a)].body)];
  const auto& B = G.bodies[static_cast<std::size_t>(G.geoms[static_cast<std::size_t>(pair.b)].body)];
  switch (pair.category) {
    case Category::kArmArm:
    case Category::kHandHand:
      return true;
    case Category::kArmHand:
      return A.side != B.side;
    case Category::kBody:
      return false;
  }
  return false;
}

std::vector<PairDecision> decide_pairs(const GeometryModel& G, std::span<const double> rest, std::span<const double> lower,
                                       std::span<const double> upper, const PairRuleOptions& o) {
  GeometryData d = make_data(G);
  forward_kinematics(G, d, rest);
  std::vector<PairDecision> out(G.pairs.size());
  for (std::size_t p = 0; p < G.pairs.size(); ++p) {
    const auto& pair = G.pairs[p];
    PairDecision& r = out[p];
    r.rest_distance =
        signed_distance(d.shapes[static_cast<std::size_t>(pair.a)], d.shapes[static_cast<std::size_t>(pair.b)]).distance;
    r.min_over_joints = kInf;
    if (is_seed_pair(G, pair)) continue;  // scaled, as the seed's
    const auto [closest, between] = closest_between(G, pair, lower, upper, o, static_cast<unsigned>(p + 1));
    r.min_over_joints = closest;
    r.joints_between = between;
    if (r.rest_distance <= o.touch_distance) {
      r.rule = PairRule::kExcluded, r.reason = PairReason::kTouchingAtRest;
    } else if (std::isfinite(closest) && closest > o.touch_distance) {  // one the other's ancestor, apart
      r.rule = PairRule::kExcluded, r.reason = PairReason::kCannotTouch;
    } else {
      r.rule = PairRule::kGuarded, r.reason = PairReason::kCanTouch;
      r.limit = std::min(o.d_stop, 0.5 * r.rest_distance);
    }
  }
  return out;
}

}  // namespace ulna::geometry
