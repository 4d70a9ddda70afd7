// The interlock brake (include/ulna/control/interlock_brake.hpp).
#include "ulna/control/interlock_brake.hpp"

#include <limits>

namespace ulna::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The reference starts at the measured state: positions, velocities; the wrist yaw where it is.
void start_braking(BrakeState& b, const SideJoints& J, const BrakeInputs& in, CommandVectors& cmd) noexcept {
  b.braking = true;
  b.cycle = 0;
  for (int k = 0; k < kArmDof; ++k) {
    cmd.q[J[k]] = cmd.q_prev[J[k]] = in.q[J[k]];
    cmd.v[J[k]] = in.qd[J[k]];
  }
  const int yaw = J[kArmDof];  // the wrist yaw's offset: the torque it had beyond holding
  cmd.q[yaw] = cmd.q_prev[yaw] = in.q[yaw];
  b.yaw_offset = in.tau_prev[yaw] - in.yaw_hold0;
}

}  // namespace

void brake_commands(const InterlockConfig& c, const SideJoints& J, double period, CommandVectors& cmd) noexcept {
  // the commanded velocity goes to zero at the interlock deceleration, from where it was
  const double dv = c.deceleration * period;
  for (int k = 0; k < kArmDof; ++k) {  // the arm's braking reference advances in brake_arm()
    cmd.q[J[k]] = cmd.q_prev[J[k]];
    cmd.v[J[k]] = cmd.v_prev[J[k]];
  }
  for (int k = kArmDof; k < kSideJoints; ++k) {
    const int i = J[k];
    const double v = std::clamp(0.0, cmd.v_prev[i] - dv, cmd.v_prev[i] + dv);
    cmd.q[i] = cmd.q_prev[i] + v * period;
    cmd.a[i] = (v - cmd.v_prev[i]) / period;
    cmd.v[i] = v;
  }
}

Vec6 brake_arm(const InterlockConfig& c, BrakeState& b, const ArmDynamics& d, const SideJoints& J, const BrakeInputs& in,
               double period, CommandVectors& cmd) noexcept {
  // Stopping along the path: the command becomes a braking reference that starts at the
  // measured state and decelerates without turning (a = -alpha v / |v|_inf), alpha as large
  // as the effort limits allow with the tracking law's own torque included (at most
  // `deceleration`); a stiff, critically damped computed-torque law follows it and holds
  // where it ends. Model errors show as a position error, not as a drift.
  if (!b.braking) start_braking(b, J, in, cmd);
  const auto& M = d.mp.M;
  Vec6 v_ref, e, ed;
  for (int k = 0; k < kArmDof; ++k) {
    v_ref[k] = cmd.v[J[k]];
    e[k] = cmd.q[J[k]] - in.q[J[k]];
    ed[k] = v_ref[k] - in.qd[J[k]];
  }
  Vec6 f = M * (in.kp * e + in.kd * ed) + d.h + d.mp.gravity;
  // bumpless: the torque the arm had when braking began fades out over the rise time
  const int rise_cycles = std::max(1, static_cast<int>(std::lround(c.torque_rise / period)));
  if (b.cycle == 0) {
    for (int k = 0; k < kArmDof; ++k) b.offset[k] = in.tau_prev[J[k]] - f[k];
  }
  const double fade = std::max(0.0, 1.0 - static_cast<double>(b.cycle) / rise_cycles);
  b.fade = fade;
  for (int k = 0; k < kArmDof; ++k) f[k] += fade * b.offset[k];
  ++b.cycle;
  // each joint's torque window: the derated effort limit, and a bounded rise per cycle
  Vec6 t_lo, t_hi;
  for (int k = 0; k < kArmDof; ++k) {
    const double rise = in.limit[k] * period / std::max(c.torque_rise, period);
    t_lo[k] = std::max(-in.limit[k], in.tau_prev[J[k]] - rise);
    t_hi[k] = std::min(in.limit[k], in.tau_prev[J[k]] + rise);
  }
  const double speed = v_ref.cwiseAbs().maxCoeff();
  Vec6 a = Vec6::Zero();
  if (speed > 0) {
    // tau(alpha) = f - alpha m within each joint's torque window: alpha in [lo, hi]
    const Vec6 u = v_ref / speed;
    const Vec6 m = M * u;
    double dalpha = kInf;  // alpha's largest change per cycle (the torque's rise)
    for (int k = 0; k < kArmDof; ++k) {
      if (std::abs(m[k]) > 1e-12) dalpha = std::min(dalpha, 0.5 * (t_hi[k] - t_lo[k]) / std::abs(m[k]));
    }
    // it eases off before the end as it eased in (v = alpha^2 / 2 j left)
    const double ease = std::sqrt(2.0 * speed * dalpha / period);
    const double alpha = std::min({path_deceleration(m, f, t_lo, t_hi, c.deceleration).best(), speed / period, ease});
    a = -alpha * u;
  }
  const Vec6 t_arm = (f + M * a).cwiseMax(t_lo).cwiseMin(t_hi);
  b.a_brake = a;
  for (int k = 0; k < kArmDof; ++k) {  // the reference, one cycle on
    const int i = J[k];
    cmd.a[i] = a[k];
    cmd.v[i] = std::abs(v_ref[k] + a[k] * period) < 1e-12 ? 0.0 : v_ref[k] + a[k] * period;
    cmd.q[i] += cmd.v[i] * period;
  }
  return t_arm;
}

double stop_deceleration(const InterlockConfig& c, const ArmDynamics& d, const Vec6& u, const Vec6& limit) noexcept {
  const double speed = u.cwiseAbs().maxCoeff();
  if (!(speed > 1e-6)) return c.deceleration;
  return path_deceleration(Vec6(d.mp.M * (u / speed)), Vec6(d.h + d.mp.gravity), Vec6(-limit), limit, c.deceleration).best();
}

}  // namespace ulna::control
