// Stage 6: interference avoidance on the commanded configuration (include/ulna/control/avoidance.hpp).
#include "ulna/control/avoidance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ulna::control {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

Avoidance::Avoidance(const geometry::GeometryModel& model, int neck_body)
    : model_(model), next_(geometry::make_data(model)), prev_distance_(model.pairs.size(), kInf),
      prev_exact_(model.pairs.size(), 0), mounted_(model.pairs.size(), 0), group_(model.bodies.size(), -1) {
  predicted_min_.fill(kInf);
  for (std::size_t b = 0; b < model.bodies.size(); ++b) group_[b] = model.bodies[b].side;
  if (neck_body >= 0 && neck_body < static_cast<int>(model.bodies.size())) {
    for (int b = neck_body; b < model.bodies[static_cast<std::size_t>(neck_body)].subtree_end; ++b) {
      if (group_[static_cast<std::size_t>(b)] < 0) group_[static_cast<std::size_t>(b)] = 2;
    }
  }
  for (std::size_t p = 0; p < model.pairs.size(); ++p) {
    const int a = model.geoms[model.pairs[p].a].body, b = model.geoms[model.pairs[p].b].body;
    mounted_[p] = model.bodies[a].parent == b || model.bodies[b].parent == a ? 1 : 0;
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
                                   double period, CommandVectors cmd) noexcept {
  const auto& G = model_;
  const geometry::InterferenceOptions opt{c.d_slow + 0.01};
  geometry::write_robot_joints(robot_to_config, cmd.q, config);
  geometry::forward_kinematics(G, next_, config);
  geometry::check_interference(G, next_, opt);
  std::array<double, kAvoidanceGroups> scale = {1.0, 1.0, 1.0};
  for (std::size_t p = 0; p < G.pairs.size(); ++p) {
    const auto& r = next_.pairs[p];
    if (!r.exact || r.distance >= c.d_slow || mounted_[p]) continue;
    const double before = prev_exact_[p] ? prev_distance_[p] : kInf;
    if (r.distance >= before) continue;  // moving away (or still): always allowed
    double s = std::clamp((r.distance - c.d_stop) / (c.d_slow - c.d_stop), 0.0, 1.0);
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
