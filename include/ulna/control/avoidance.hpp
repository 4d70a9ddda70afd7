// ulna — the control cycle's stage 6: interference avoidance on the commanded next
// configuration. The geometric simulator poses the commands and measures every arm and hand
// pair; an approaching pair closer than d_slow scales its sides' motion down smoothly, to a
// stop at d_stop; motion away is always allowed, and the scale returns gradually (no
// stop-go chatter at the boundary). The groups it scales: each arm with its hand, and a
// neck with the head it carries (a head approaching an arm stops as an arm does).
#pragma once

#include <array>
#include <span>
#include <vector>

#include "ulna/control/shaping.hpp"
#include "ulna/control/side.hpp"
#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::control {

struct AvoidanceConfig {
  bool enabled = true;
  double d_stop = 0.01;        ///< approaching motion stops below this distance [m]
  double d_slow = 0.05;        ///< ... is scaled down smoothly below this [m]
  double release_time = 0.05;  ///< the scale returns from 0 to 1 over at least this [s]
};

/// What avoidance scales: [0] the right side, [1] the left, [2] the neck.
inline constexpr int kAvoidanceGroups = 3;

/// The neck's joints (robot order indices; empty: none) and their acceleration limit [rad/s^2].
struct AvoidanceNeck {
  std::span<const int> joints;
  double max_acceleration = 0.0;
};

/// The robot at rest and its joints' ranges, per entry of the geometric configuration (the
/// model's qpos; entries of no robot joint keep their rest value): what each pair's band is
/// measured against. Empty: rest at 0, every joint within [-pi, pi].
struct AvoidanceRest {
  std::vector<double> config, lower, upper;
};

/// The avoidance state (its own geometric workspace) and what it did, per group.
///
/// Each pair slows its groups within [d_stop, d_slow] as it approaches, except
///  - a pair that sits closer than d_slow at rest (an upper arm beside the torso, a thumb
///    beside its own forearm): it slows only once it comes closer than it is at rest, within
///    [min(d_stop, r/2), r] for its rest distance r, and so never in motion that keeps it
///    as far apart as at rest;
///  - a body and the one it is mounted on (its joints between them) that cannot touch over
///    those joints' ranges (sampled), or a pair within 1 mm at rest: measured and reported,
///    never slowed.
class Avoidance {
 public:
  /// `neck_body`: the body the neck's first joint moves (its subtree, the head, is the neck's
  /// group), or -1.
  explicit Avoidance(const geometry::GeometryModel& model, int neck_body = -1, const AvoidanceRest& rest = {});
  void reset() noexcept;

  /// Scales each side's commands (robot order) where an approaching pair is too close, within
  /// the arm acceleration limit; `config` is the geometric configuration with everything but
  /// the robot's joints (overwritten with the commands); arm joints under the interlock follow
  /// their braking reference and are left alone. `measured`: the geometry of the measured
  /// configuration, interference checked with margin d_slow + 0.01 m (null: commands only):
  /// an arm or hand within d_stop of the robot's own body in the measured configuration
  /// (lagging, overshooting, pushed) counts as that close, so an approaching command stops
  /// there as one that brought it there (pairs close by construction aside: a lagging
  /// measurement of a pair that sits within d_slow at rest would stop what the command keeps
  /// apart). Returns whether anything was scaled.
  struct Result {
    std::array<bool, kAvoidanceGroups> slowed{}, stopped{}, newly_stopped{};
  };
  Result apply(const AvoidanceConfig& c, const ShapingConfig& shaping, const std::array<SideJoints, 2>& J,
               const AvoidanceNeck& neck, std::span<const int> robot_to_config, std::vector<double>& config, bool interlock, double period,
               CommandVectors cmd, const geometry::GeometryData* measured = nullptr) noexcept;

  double scale(int group) const noexcept { return scale_[group]; }
  const std::array<double, geometry::kCategories>& predicted_min_distance() const noexcept { return predicted_min_; }
  /// The geometry of the commanded configuration (also a scratch workspace for the hold's gravity).
  geometry::GeometryData& predicted() noexcept { return next_; }
  const geometry::GeometryData& predicted() const noexcept { return next_; }

 private:
  const geometry::GeometryModel& model_;
  geometry::GeometryData next_;
  std::vector<double> prev_distance_;
  std::vector<char> prev_exact_;
  /// Pairs that are measured and reported but slow nothing: a body and the one it is mounted
  /// on that cannot touch over the joints between them, or a pair touching at rest.
  std::vector<char> measured_only_;
  std::vector<double> rest_distance_;  ///< each pair's distance at rest [m]
  std::vector<int> group_;  ///< each body's group (kAvoidanceGroups order), -1: none
  std::array<double, geometry::kCategories> predicted_min_{};
  std::array<double, kAvoidanceGroups> scale_{1.0, 1.0, 1.0};
  std::array<bool, kAvoidanceGroups> stopped_{false, false, false};
};

}  // namespace ulna::control
