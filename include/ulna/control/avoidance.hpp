// ulna — the control cycle's stage 6: interference avoidance on the commanded next
// configuration. The geometric simulator poses the commands and measures every arm and hand
// pair; an approaching pair closer than d_slow scales its sides' motion down smoothly, to a
// stop at d_stop; motion away is always allowed, and the scale returns gradually (no
// stop-go chatter at the boundary).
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

/// The avoidance state (its own geometric workspace) and what it did, per side.
class Avoidance {
 public:
  explicit Avoidance(const geometry::GeometryModel& model);
  void reset() noexcept;

  /// Scales each side's commands (robot order) where an approaching pair is too close, within
  /// the arm acceleration limit; `config` is the geometric configuration with everything but
  /// the robot's joints (overwritten with the commands); arm joints under the interlock follow
  /// their braking reference and are left alone. Returns whether anything was scaled.
  struct Result {
    std::array<bool, 2> slowed{}, stopped{}, newly_stopped{};
  };
  Result apply(const AvoidanceConfig& c, const ShapingConfig& shaping, const std::array<SideJoints, 2>& J,
               std::span<const int> robot_to_config, std::vector<double>& config, bool interlock, double period,
               CommandVectors cmd) noexcept;

  double scale(int side) const noexcept { return scale_[side]; }
  const std::array<double, geometry::kCategories>& predicted_min_distance() const noexcept { return predicted_min_; }
  /// The geometry of the commanded configuration (also a scratch workspace for the hold's gravity).
  geometry::GeometryData& predicted() noexcept { return next_; }
  const geometry::GeometryData& predicted() const noexcept { return next_; }

 private:
  const geometry::GeometryModel& model_;
  geometry::GeometryData next_;
  std::vector<double> prev_distance_;
  std::vector<char> prev_exact_;
  /// Pairs of a body and the one it is mounted on (one joint between them, e.g. a shoulder link
  /// and the torso): one joint sets their distance and they may sit within d_slow wherever it
  /// is; they are checked and reported, and slow nothing.
  std::vector<char> mounted_;
  std::array<double, geometry::kCategories> predicted_min_{};
  std::array<double, 2> scale_{1.0, 1.0};
  std::array<bool, 2> stopped_{false, false};
};

}  // namespace ulna::control
