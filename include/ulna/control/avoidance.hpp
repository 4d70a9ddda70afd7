// ulna — the control cycle's avoidance stage (Stage::kAvoidance, stages.hpp): interference avoidance on the commanded next
// configuration. The geometric simulator poses the commands and measures every arm and hand
// pair; each pair is treated by its rule, decided once from the model
// (include/ulna/geometry/pair_rules.hpp, docs/geometry.md "Pair decisions"):
//  - the seed's pairs (arm-arm, an arm vs the other hand, hand-hand): an approaching pair
//    closer than d_slow scales its sides' motion down smoothly, to a stop at d_stop; motion
//    away is always allowed, and the scale returns gradually (no stop-go chatter);
//  - the robot against itself (an arm or hand vs the torso or head, a hand vs its own arm):
//    the commanded step is projected so the pair's distance (its gradient from the witness
//    points through the joints) approaches the pair's limit no faster than a damper allows,
//    and along the measured gradient the cycle's whole step does the same, retreating when
//    the robot is inside the limit (pushed by the table, overshooting);
//  - pairs that cannot touch over the joints between their bodies: measured, never acted on;
//  - a head its neck moves, against an arm or hand: scaled, the neck's group as an arm's.
// The groups it acts on: each arm with its hand, and a neck with the head it carries.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "ulna/control/shaping.hpp"
#include "ulna/control/side.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/geometry/pair_rules.hpp"

namespace ulna::control {

struct AvoidanceConfig {
  bool enabled = true;
  double d_stop = 0.01;        ///< approaching motion stops below this distance [m]
  double d_slow = 0.05;        ///< ... is scaled down smoothly below this [m]
  double release_time = 0.05;  ///< the scale returns from 0 to 1 over at least this [s]
  /// A guarded pair approaches its limit at most (distance - limit) / guard_time, and retreats
  /// from inside it as fast [s] (the deceleration v / guard_time stays within the arm's
  /// acceleration limit up to about 3 rad/s of joint speed).
  double guard_time = 0.05;
  /// ... and measured: the whole step approaches at most (distance - limit') / retreat_time
  /// along the measured gradient, and retreats as fast from inside limit' [s], where limit'
  /// is the limit plus what the measured robot closes in within guard_time at its speed.
  double retreat_time = 0.01;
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

/// The avoidance state (its own geometric workspace) and what it did, per group. Each pair's
/// rule (scaled, guarded, excluded) is decided when it is built, from the model and `rest`
/// (decisions()).
class Avoidance {
 public:
  /// `neck_body`: the body the neck's first joint moves (its subtree, the head, is the neck's
  /// group), or -1.
  explicit Avoidance(const geometry::GeometryModel& model, int neck_body = -1, const AvoidanceRest& rest = {});
  void reset() noexcept;

  /// Scales each side's commands (robot order) where an approaching seed pair is too close,
  /// and projects them where a guarded pair would come closer than its limit, within the
  /// acceleration limits; `config` is the geometric configuration with everything but the
  /// robot's joints (overwritten with the commands); arm joints under the interlock follow
  /// their braking reference and are left alone. `measured`: the geometry of the measured
  /// configuration, interference checked with margin d_slow + 0.01 m (null: commands only):
  /// along each guarded pair's measured gradient the cycle's whole step approaches the limit
  /// no faster than retreat_time allows and retreats from inside it, so a robot pushed inside
  /// (lagging, overshooting, pressed along the table) is pulled out. Returns what it did
  /// (slowed: the command changed; stopped: scaled to 0, or held at a guarded pair's limit).
  struct Result {
    std::array<bool, kAvoidanceGroups> slowed{}, stopped{}, newly_stopped{};
  };
  Result apply(const AvoidanceConfig& c, const ShapingConfig& shaping, const std::array<SideJoints, 2>& J,
               const AvoidanceNeck& neck, std::span<const int> robot_to_config, std::vector<double>& config, bool interlock,
               double period, CommandVectors cmd, const geometry::GeometryData* measured = nullptr) noexcept;

  double scale(int group) const noexcept { return scale_[group]; }
  const std::array<double, geometry::kCategories>& predicted_min_distance() const noexcept { return predicted_min_; }
  /// The geometry of the commanded configuration (also a scratch workspace for the hold's gravity).
  geometry::GeometryData& predicted() noexcept { return next_; }
  const geometry::GeometryData& predicted() const noexcept { return next_; }
  /// Each pair's rule and why (model.pairs order).
  const std::vector<geometry::PairDecision>& decisions() const noexcept { return decisions_; }

 private:
  /// Rows projected at once (two a guarded pair: its command and its measured configuration),
  /// the first found in the pairs' order; further pairs wait for a later cycle.
  static constexpr int kMaxRows = 16;
  void scale_pairs(const AvoidanceConfig& c, std::array<double, kAvoidanceGroups>& scale) const noexcept;
  bool guard_pairs(const AvoidanceConfig& c, const ShapingConfig& shaping, const AvoidanceNeck& neck,
                   std::span<const int> robot_to_config, bool interlock, double period, CommandVectors cmd,
                   const geometry::GeometryData* measured, Result& out) noexcept;
  int add_row(const geometry::GeometryData& d, std::size_t p, double rhs, bool stop, int rows, bool interlock, CommandVectors cmd,
              std::span<const double> from) noexcept;
  void project(int rows) noexcept;
  void pose(std::span<const int> robot_to_config, std::vector<double>& config, std::span<const double> q, double margin) noexcept;

  const geometry::GeometryModel& model_;
  geometry::GeometryData next_;
  std::vector<geometry::PairDecision> decisions_;
  std::vector<double> prev_distance_;
  std::vector<char> prev_exact_;
  std::vector<double> prev_measured_;  ///< each pair's measured distance last cycle [m] (inf: not exact)
  std::vector<double> lower_, upper_;  ///< each configuration entry's range [rad]
  std::vector<int> group_;             ///< each body's group (kAvoidanceGroups order), -1: none
  std::vector<int> config_to_robot_;   ///< (nq) the robot joint of each entry, -1: none
  // the projection's workspace: kMaxRows gradients over the geometry joints, their bounds
  std::vector<double> rows_, delta_;
  std::array<double, kMaxRows> rhs_{};
  std::array<int, kMaxRows> row_groups_{};  ///< bit g: the row moves group g
  std::array<char, kMaxRows> row_stop_{};   ///< the row holds its pair at (or pulls it out to) its limit
  std::array<double, geometry::kCategories> predicted_min_{};
  std::array<double, kAvoidanceGroups> scale_{1.0, 1.0, 1.0};
  std::array<bool, kAvoidanceGroups> stopped_{false, false, false};
};

}  // namespace ulna::control
