// Stage::kShaping: the targets become smooth commands (include/ulna/control/shaping.hpp).
#include "ulna/control/shaping.hpp"

#include <numbers>

namespace ulna::control {

void shape_side(const ShapingConfig& c, const SideJoints& J, std::span<const double> target, std::span<const double> tvel,
                double ramp, double arm_speed_cap, double period, CommandVectors cmd) noexcept {
  const double w = 2.0 * std::numbers::pi * c.shaping_hz;
  for (int k = 0; k < kSideJoints; ++k) {
    const int i = J[k];
    cmd.q_prev[i] = cmd.q[i];
    cmd.v_prev[i] = cmd.v[i];
    const bool arm = k < kArmDof;
    double vmax = ramp * (arm ? c.arm_max_velocity : c.hand_max_velocity);
    if (arm) vmax = std::min(vmax, arm_speed_cap);
    const double amax = arm ? c.arm_max_acceleration : c.hand_max_acceleration;
    shape_joint(target[i], tvel[i], cmd.q[i], cmd.v[i], cmd.a[i], w, std::max(vmax, 1e-6), amax, period);
  }
}

}  // namespace ulna::control
