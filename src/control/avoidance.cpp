// Stage 6: interference avoidance on the commanded configuration (include/ulna/control/avoidance.hpp).
#include "ulna/control/avoidance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace ulna::control {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The closest the pair's geoms come over the joints of the child body (at most three, on a
/// grid over their ranges), everything else at rest: a body and the one it is mounted on.
double closest_over_joints(const geometry::GeometryModel& G, geometry::GeometryData& d, const geometry::GeometryModel::Pair& pair,
                           int child, const AvoidanceRest& rest) {
  const auto& body = G.bodies[static_cast<std::size_t>(child)];
  if (body.joint_count > 3) return -kInf;  // not sampled: taken as able to touch
  const int steps = body.joint_count == 1 ? 256 : body.joint_count == 2 ? 32 : 12;
  std::vector<double> q = rest.config;
  double closest = kInf;
  const int total = body.joint_count == 0 ? 1 : static_cast<int>(std::pow(steps, body.joint_count));
  for (int k = 0; k < total; ++k) {
    for (int j = 0, r = k; j < body.joint_count; ++j, r /= steps) {
      const auto a = static_cast<std::size_t>(G.joints[static_cast<std::size_t>(body.first_joint + j)].qpos);
      q[a] = rest.lower[a] + (rest.upper[a] - rest.lower[a]) * (r % steps) / (steps - 1);
    }
    geometry::forward_kinematics(G, d, q);
    closest = std::min(closest, geometry::signed_distance(d.shapes[static_cast<std::size_t>(pair.a)],
                                                          d.shapes[static_cast<std::size_t>(pair.b)]).distance);
  }
  return closest;
}

AvoidanceRest complete(const geometry::GeometryModel& G, AvoidanceRest r) {
  const auto n = static_cast<std::size_t>(G.nq);
  if (r.config.size() != n) r.config.assign(n, 0.0);
  if (r.lower.size() != n) r.lower.assign(n, -std::numbers::pi);
  if (r.upper.size() != n) r.upper.assign(n, std::numbers::pi);
  for (std::size_t i = 0; i < n; ++i) {  // unlimited joints: one turn
    r.lower[i] = std::max(r.lower[i], -std::numbers::pi);
    r.upper[i] = std::min(r.upper[i], std::numbers::pi);
  }
  return r;
}

}  // namespace

Avoidance::Avoidance(const geometry::GeometryModel& model, int neck_body, const AvoidanceRest& rest_in)
    : model_(model), next_(geometry::make_data(model)), prev_distance_(model.pairs.size(), kInf),
      prev_exact_(model.pairs.size(), 0), measured_only_(model.pairs.size(), 0), rest_distance_(model.pairs.size(), kInf),
      group_(model.bodies.size(), -1) {
  predicted_min_.fill(kInf);
  for (std::size_t b = 0; b < model.bodies.size(); ++b) group_[b] = model.bodies[b].side;
  if (neck_body >= 0 && neck_body < static_cast<int>(model.bodies.size())) {
    for (int b = neck_body; b < model.bodies[static_cast<std::size_t>(neck_body)].subtree_end; ++b) {
      if (group_[static_cast<std::size_t>(b)] < 0) group_[static_cast<std::size_t>(b)] = 2;
    }
  }
  const AvoidanceRest rest = complete(model, rest_in);
  geometry::forward_kinematics(model, next_, rest.config);
  for (std::size_t p = 0; p < model.pairs.size(); ++p) {
    rest_distance_[p] = geometry::signed_distance(next_.shapes[static_cast<std::size_t>(model.pairs[p].a)],
                                                  next_.shapes[static_cast<std::size_t>(model.pairs[p].b)]).distance;
  }
  for (std::size_t p = 0; p < model.pairs.size(); ++p) {
    const int a = model.geoms[model.pairs[p].a].body, b = model.geoms[model.pairs[p].b].body;
    const int child = model.bodies[a].parent == b ? a : model.bodies[b].parent == a ? b : -1;
    const bool apart = child >= 0 && closest_over_joints(model, next_, model.pairs[p], child, rest) > 1e-3;
    measured_only_[p] = apart || rest_distance_[p] <= 1e-3 ? 1 : 0;
  }
}

void Avoidance::reset() noexcept {
  std::fill(prev_distance_.begin(), prev_distance_.end(), kInf);
  std::fill(prev_exact_.begin(), prev_exact_.end(), 0);
  scale_ = {1.0, 1.0, 1.0};
  stopped_ = {false, false, false};
}

Avoidance::Result Avoidance::apply(const AvoidanceConfig& c, const ShapingConfig& shaping, const std::array<SideJoints, 2>& J,
                                   const AvoidanceNeck& neck, std::span<const int> robot_to_config, std::vector<double>& config, bool interlock,
                                   double period, CommandVectors cmd, const geometry::GeometryData* measured) noexcept {
  const auto& G = model_;
  const geometry::InterferenceOptions opt{c.d_slow + 0.01};
  geometry::write_robot_joints(robot_to_config, cmd.q, config);
  geometry::forward_kinematics(G, next_, config);
  geometry::check_interference(G, next_, opt);
  std::array<double, kAvoidanceGroups> scale = {1.0, 1.0, 1.0};
  for (std::size_t p = 0; p < G.pairs.size(); ++p) {
    const auto& r = next_.pairs[p];
    // a pair closer than d_slow at rest: its band ends at its rest distance (the class comment)
    const double slow = std::min(c.d_slow, rest_distance_[p]);
    // the measured configuration for the robot against its own body (arm-body, hand-body); the
    // seed's pairs (arm-arm, arm-hand, hand-hand) on the commands alone, as the seed's simulator
    // (and not for pairs close by construction: a lagging measurement of a pair that sits within
    // d_slow at rest would stop what the command keeps apart)
    const bool body = G.pairs[p].category == geometry::Category::kBody && rest_distance_[p] >= c.d_slow;
    const auto* m = measured != nullptr && body ? &measured->pairs[p] : nullptr;
    const double dm = m != nullptr && m->exact ? m->distance : kInf;
    const double stop_p = std::min(c.d_stop, 0.5 * slow);
    const double d = dm < stop_p ? std::min(r.distance, dm) : r.distance;  // the measured robot within d_stop: stop
    if (!r.exact || d >= slow || measured_only_[p]) continue;
    const double before = prev_exact_[p] ? prev_distance_[p] : kInf;
    if (r.distance >= before) continue;  // the command moving away (or still): always allowed
    double s = std::clamp((d - stop_p) / (slow - stop_p), 0.0, 1.0);
    if (s < 0.02) s = 0.0;  // within 0.8 mm of d_stop: stop
    for (int g : {G.pairs[p].a, G.pairs[p].b}) {
      const int group = group_[static_cast<std::size_t>(G.geoms[g].body)];
      if (group >= 0) scale[group] = std::min(scale[group], s);
    }
  }
  Result out;
  bool rescaled = false;
  // the scaled velocity, reached within the acceleration limit (a stop from speed takes
  // v^2 / 2 a_max: about 0.3 degrees from 1 rad/s at the arm's limit, well inside d_stop)
  auto rescale = [&](int i, double s, double amax) {
    const double v_prop = (cmd.q[i] - cmd.q_prev[i]) / period;
    double v_new = std::clamp(s * v_prop, cmd.v_prev[i] - amax * period, cmd.v_prev[i] + amax * period);
    if (std::abs(v_new) > std::abs(v_prop)) v_new = v_prop;
    cmd.q[i] = cmd.q_prev[i] + v_new * period;
    cmd.a[i] = (v_new - cmd.v_prev[i]) / period;
    cmd.v[i] = v_new;
  };
  for (int s = 0; s < kAvoidanceGroups; ++s) {
    // slow down at once, speed up again gradually (no stop-go chatter at the boundary)
    scale[s] = std::min(scale[s], scale_[s] + period / std::max(c.release_time, 1e-9));
    scale_[s] = scale[s];
    if (scale[s] < 1.0) {
      rescaled = true;
      if (s == 2) {
        for (int i : neck.joints) rescale(i, scale[s], neck.max_acceleration);
      } else {
        for (int k = 0; k < kSideJoints; ++k) {
          if (interlock && k < kArmDof) continue;  // braking: the arm follows its own reference
          rescale(J[s][k], scale[s], shaping.arm_max_acceleration);
        }
      }
      (scale[s] <= 0.0 ? out.stopped : out.slowed)[s] = true;
    }
    const bool stopped = scale[s] <= 0.0;
    out.newly_stopped[s] = stopped && !stopped_[s];
    stopped_[s] = stopped;
  }
  if (rescaled) {  // the distances of what is actually commanded, for the next cycle
    geometry::write_robot_joints(robot_to_config, cmd.q, config);
    geometry::forward_kinematics(G, next_, config);
    geometry::check_interference(G, next_, opt);
  }
  for (std::size_t p = 0; p < G.pairs.size(); ++p) {
    prev_distance_[p] = next_.pairs[p].distance;
    prev_exact_[p] = next_.pairs[p].exact ? 1 : 0;
  }
  predicted_min_ = next_.min_distance;
  return out;
}

}  // namespace ulna::control
