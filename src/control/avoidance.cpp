// Stage::kAvoidance: interference avoidance on the commanded configuration (include/ulna/control/avoidance.hpp).
#include "ulna/control/avoidance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

namespace ulna::control {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

AvoidanceRest complete(const geometry::GeometryModel& G, AvoidanceRest r) {
  const auto n = static_cast<std::size_t>(G.nq);
  if (r.config.size() != n) r.config.assign(n, 0.0);
  if (r.lower.size() != n) r.lower.assign(n, -std::numbers::pi);
  if (r.upper.size() != n) r.upper.assign(n, std::numbers::pi);
  return r;
}

/// The direction in which the pair's distance grows, at b's witness (unit; from a's witness to
/// b's, reversed when they overlap; the geoms' centres where the witnesses coincide).
Eigen::Vector3d separating_direction(const geometry::GeometryData& d, const geometry::GeometryModel::Pair& pair,
                                     const geometry::PairDistance& r) noexcept {
  Eigen::Vector3d n = r.p_b - r.p_a;
  if (r.distance < 0.0) n = -n;
  if (n.norm() < 1e-9) n = d.shapes[static_cast<std::size_t>(pair.b)].p - d.shapes[static_cast<std::size_t>(pair.a)].p;
  const double len = n.norm();
  return len > 1e-12 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

}  // namespace

Avoidance::Avoidance(const geometry::GeometryModel& model, int neck_body, const AvoidanceRest& rest_in)
    : model_(model),
      next_(geometry::make_data(model)),
      prev_distance_(model.pairs.size(), kInf),
      prev_exact_(model.pairs.size(), 0),
      prev_measured_(model.pairs.size(), kInf),
      group_(model.bodies.size(), -1),
      config_to_robot_(static_cast<std::size_t>(model.nq), -1),
      rows_(static_cast<std::size_t>(kMaxRows) * model.joints.size(), 0.0),
      delta_(model.joints.size(), 0.0) {
  predicted_min_.fill(kInf);
  for (std::size_t b = 0; b < model.bodies.size(); ++b) group_[b] = model.bodies[b].side;
  if (neck_body >= 0 && neck_body < static_cast<int>(model.bodies.size())) {
    for (int b = neck_body; b < model.bodies[static_cast<std::size_t>(neck_body)].subtree_end; ++b) {
      if (group_[static_cast<std::size_t>(b)] < 0) group_[static_cast<std::size_t>(b)] = 2;
    }
  }
  const AvoidanceRest rest = complete(model, rest_in);
  lower_ = rest.lower;
  upper_ = rest.upper;
  decisions_ = geometry::decide_pairs(model, rest.config, rest.lower, rest.upper);
  for (std::size_t p = 0; p < model.pairs.size(); ++p) {  // a head its neck moves: scaled, as an arm
    const int ga = group_[static_cast<std::size_t>(model.geoms[static_cast<std::size_t>(model.pairs[p].a)].body)];
    const int gb = group_[static_cast<std::size_t>(model.geoms[static_cast<std::size_t>(model.pairs[p].b)].body)];
    if (decisions_[p].rule == geometry::PairRule::kGuarded && (ga == 2 || gb == 2)) {
      decisions_[p].rule = geometry::PairRule::kScaled;
      decisions_[p].reason = geometry::PairReason::kNeckGroup;
    }
  }
}

void Avoidance::reset() noexcept {
  std::fill(prev_distance_.begin(), prev_distance_.end(), kInf);
  std::fill(prev_exact_.begin(), prev_exact_.end(), 0);
  std::fill(prev_measured_.begin(), prev_measured_.end(), kInf);
  scale_ = {1.0, 1.0, 1.0};
  stopped_ = {false, false, false};
}

void Avoidance::pose(std::span<const int> robot_to_config, std::vector<double>& config, std::span<const double> q,
                     double margin) noexcept {
  geometry::write_robot_joints(robot_to_config, q, config);
  geometry::forward_kinematics(model_, next_, config);
  geometry::check_interference(model_, next_, geometry::InterferenceOptions{margin});
}

/// The seed's pairs: each approaching one within its band scales its groups' motion.
void Avoidance::scale_pairs(const AvoidanceConfig& c, std::array<double, kAvoidanceGroups>& scale) const noexcept {
  const auto& G = model_;
  for (std::size_t p = 0; p < G.pairs.size(); ++p) {
    const auto& r = next_.pairs[p];
    const geometry::PairDecision& rule = decisions_[p];
    if (rule.rule != geometry::PairRule::kScaled || rule.rest_distance <= 1e-3) continue;
    // a pair closer than d_slow at rest: its band ends at its rest distance
    const double slow = std::min(c.d_slow, rule.rest_distance);
    const double stop_p = std::min(c.d_stop, 0.5 * slow);
    if (!r.exact || r.distance >= slow) continue;
    const double before = prev_exact_[p] ? prev_distance_[p] : kInf;
    if (r.distance >= before) continue;  // the command moving away (or still): always allowed
    double s = std::clamp((r.distance - stop_p) / (slow - stop_p), 0.0, 1.0);
    if (s < 0.02) s = 0.0;  // within 0.8 mm of d_stop: stop
    for (int g : {G.pairs[p].a, G.pairs[p].b}) {
      const int group = group_[static_cast<std::size_t>(G.geoms[static_cast<std::size_t>(g)].body)];
      if (group >= 0) scale[group] = std::min(scale[group], s);
    }
  }
}

/// Row `row` := the gradient of pair p's distance over the geometry joints the projection may
/// move (d(distance) / d(angle) [m/rad]), at the configuration `d` is posed in; returns the
/// rows in use (row + 1, or row when the pair's distance does not depend on those joints).
int Avoidance::add_row(const geometry::GeometryData& d, std::size_t p, double rhs, bool stop, int row, bool interlock,
                       CommandVectors cmd, std::span<const double> from) noexcept {
  const auto& G = model_;
  const std::size_t nj = G.joints.size();
  double* g = rows_.data() + static_cast<std::size_t>(row) * nj;
  std::fill(g, g + nj, 0.0);
  const auto& pair = G.pairs[p];
  const auto& r = d.pairs[p];
  const Eigen::Vector3d n = separating_direction(d, pair, r);
  int groups = 0;
  for (const auto& [geom, sign, point] : {std::tuple{pair.a, -1.0, r.p_a}, std::tuple{pair.b, 1.0, r.p_b}}) {
    for (int b = G.geoms[static_cast<std::size_t>(geom)].body; b >= 0; b = G.bodies[static_cast<std::size_t>(b)].parent) {
      const auto& body = G.bodies[static_cast<std::size_t>(b)];
      const int group = group_[static_cast<std::size_t>(b)];
      for (int k = 0; k < body.joint_count; ++k) {
        const auto j = static_cast<std::size_t>(body.first_joint + k);
        // under the interlock every joint of a side follows its braking (docs/distributed.md)
        const bool movable =
            group >= 0 && config_to_robot_[static_cast<std::size_t>(G.joints[j].qpos)] >= 0 && !(interlock && group < 2);
        if (!movable) continue;
        g[j] += sign * n.dot(d.axis_B[j].cross(point - d.anchor_B[j]));
        groups |= 1 << group;
      }
    }
  }
  double norm2 = 0.0;
  for (std::size_t j = 0; j < nj; ++j) norm2 += g[j] * g[j];
  if (norm2 < 1e-12) return row;
  if (!from.empty()) {  // the bound is on the command's offset from `from`, not on delta alone
    for (std::size_t j = 0; j < nj; ++j) {
      const int i = config_to_robot_[static_cast<std::size_t>(G.joints[j].qpos)];
      if (g[j] != 0.0) rhs -= g[j] * (cmd.q[static_cast<std::size_t>(i)] - from[static_cast<std::size_t>(i)]);
    }
  }
  if (rhs <= 0.0) return row;
  rhs_[static_cast<std::size_t>(row)] = rhs;
  row_groups_[static_cast<std::size_t>(row)] = groups;
  row_stop_[static_cast<std::size_t>(row)] = stop ? 1 : 0;
  return row + 1;
}

/// delta := a joint step meeting every row (g . delta >= rhs) by cyclic projection onto the
/// half-spaces (the rows of one cycle are few and nearly independent: it converges in a few
/// sweeps).
void Avoidance::project(int rows) noexcept {
  const std::size_t nj = model_.joints.size();
  std::fill(delta_.begin(), delta_.end(), 0.0);
  for (int sweep = 0; sweep < 30; ++sweep) {
    double worst = 0.0;
    for (int k = 0; k < rows; ++k) {
      const double* g = rows_.data() + static_cast<std::size_t>(k) * nj;
      double gd = 0.0, gg = 0.0;
      for (std::size_t j = 0; j < nj; ++j) gd += g[j] * delta_[j], gg += g[j] * g[j];
      const double short_by = rhs_[static_cast<std::size_t>(k)] - gd;
      if (short_by <= 0.0) continue;
      worst = std::max(worst, short_by);
      for (std::size_t j = 0; j < nj; ++j) delta_[j] += short_by / gg * g[j];
    }
    if (worst < 1e-7) break;
  }
}

/// The guarded pairs: the commanded step is projected so that none comes closer than the
/// damper allows, on the commands and along the measured gradient (and each measured inside
/// its limit retreats), within the acceleration limits.
bool Avoidance::guard_pairs(const AvoidanceConfig& c, const ShapingConfig& shaping, const AvoidanceNeck& neck,
                            std::span<const int> robot_to_config, bool interlock, double period, CommandVectors cmd,
                            const geometry::GeometryData* measured, Result& out) noexcept {
  const auto& G = model_;
  std::fill(config_to_robot_.begin(), config_to_robot_.end(), -1);
  for (std::size_t i = 0; i < robot_to_config.size(); ++i) {
    const auto k = static_cast<std::size_t>(robot_to_config[i]);
    if (k < config_to_robot_.size() && i < cmd.q.size()) config_to_robot_[k] = static_cast<int>(i);
  }
  const double rate = std::min(1.0, period / std::max(c.guard_time, 1e-9));
  const double retreat = std::min(1.0, period / std::max(c.retreat_time, 1e-9));
  int rows = 0;
  for (std::size_t p = 0; p < G.pairs.size() && rows < kMaxRows; ++p) {
    if (decisions_[p].rule != geometry::PairRule::kGuarded) continue;
    const double limit = std::min(c.d_stop, 0.5 * decisions_[p].rest_distance);
    const auto& r = next_.pairs[p];
    if (r.exact) {  // the command approaches its limit no faster than the damper allows
      const double before = prev_exact_[p] ? prev_distance_[p] : r.distance;
      const double target = before + (limit - before) * rate;
      if (r.distance < target) rows = add_row(next_, p, target - r.distance, before <= limit + 5e-4, rows, interlock, cmd, {});
    }
    // the measured robot (pushed by the table, overshooting): the cycle's whole step, along
    // the measured gradient, approaches no faster than retreat_time allows and retreats from
    // inside the limit, until the robot is out; the limit grows by what the robot would close
    // in within guard_time at its measured speed, so a forearm the table drives in is pulled
    // back before it arrives
    const auto& m = measured != nullptr ? measured->pairs[p] : r;
    if (measured != nullptr && rows < kMaxRows && m.exact) {
      // how far it closed in since the last cycle [m] (none the first cycle it is measured)
      const double closing = std::isfinite(prev_measured_[p]) ? std::max(0.0, prev_measured_[p] - m.distance) : 0.0;
      const double limit_m = limit + closing / period * c.guard_time;
      rows = add_row(*measured, p, (limit_m - m.distance) * retreat, m.distance <= limit, rows, interlock, cmd, cmd.q_prev);
    }
  }
  if (rows == 0) return false;
  project(rows);
  bool changed = false;
  for (std::size_t j = 0; j < G.joints.size(); ++j) {
    const auto cfg = static_cast<std::size_t>(G.joints[j].qpos);
    const int i = config_to_robot_[cfg];
    if (delta_[j] == 0.0 || i < 0) continue;
    const int group = group_[static_cast<std::size_t>(G.joints[j].body)];
    const double amax = group == 2 ? neck.max_acceleration : shaping.arm_max_acceleration;
    const double q = std::clamp(cmd.q[i] + delta_[j], lower_[cfg], upper_[cfg]);
    double v = std::clamp((q - cmd.q_prev[i]) / period, cmd.v_prev[i] - amax * period, cmd.v_prev[i] + amax * period);
    if (group != 2) v = std::clamp(v, -shaping.arm_max_velocity, shaping.arm_max_velocity);
    cmd.q[i] = cmd.q_prev[i] + v * period;
    cmd.a[i] = (v - cmd.v_prev[i]) / period;
    cmd.v[i] = v;
    out.slowed[static_cast<std::size_t>(group)] = true;
    changed = true;
  }
  for (int k = 0; k < rows; ++k) {
    for (int s = 0; s < kAvoidanceGroups; ++s) {
      if (row_stop_[static_cast<std::size_t>(k)] && (row_groups_[static_cast<std::size_t>(k)] >> s & 1)) out.stopped[s] = true;
    }
  }
  return changed;
}

Avoidance::Result Avoidance::apply(const AvoidanceConfig& c, const ShapingConfig& shaping, const std::array<SideJoints, 2>& J,
                                   const AvoidanceNeck& neck, std::span<const int> robot_to_config, std::vector<double>& config,
                                   bool interlock, double period, CommandVectors cmd,
                                   const geometry::GeometryData* measured) noexcept {
  const double margin = c.d_slow + 0.01;
  pose(robot_to_config, config, cmd.q, margin);
  std::array<double, kAvoidanceGroups> scale = {1.0, 1.0, 1.0};
  scale_pairs(c, scale);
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
    if (scale[s] >= 1.0) continue;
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
  if (rescaled) pose(robot_to_config, config, cmd.q, margin);  // the distances of what is now commanded
  if (guard_pairs(c, shaping, neck, robot_to_config, interlock, period, cmd, measured, out)) {
    pose(robot_to_config, config, cmd.q, margin);
  }
  for (int s = 0; s < kAvoidanceGroups; ++s) {
    if (out.stopped[s]) out.slowed[s] = false;
    out.newly_stopped[s] = out.stopped[s] && !stopped_[s];
    stopped_[s] = out.stopped[s];
  }
  for (std::size_t p = 0; p < model_.pairs.size(); ++p) {
    prev_measured_[p] = measured != nullptr && measured->pairs[p].exact ? measured->pairs[p].distance : kInf;
    prev_distance_[p] = next_.pairs[p].distance;
    prev_exact_[p] = next_.pairs[p].exact ? 1 : 0;
  }
  predicted_min_ = next_.min_distance;
  return out;
}

}  // namespace ulna::control
