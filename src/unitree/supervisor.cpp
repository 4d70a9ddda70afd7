// ulna — the safety of driving a real Unitree robot: supervisor.hpp.
#include "unitree/supervisor.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>

#include "unitree/crc.hpp"
#include "unitree/motor_boards.hpp"

namespace ulna::unitree {

const char* topic(Channel c) noexcept { return c == Channel::kArmSdk ? "rt/arm_sdk" : "rt/lowcmd"; }

const char* to_string(Phase p) noexcept {
  switch (p) {
    case Phase::kWaiting:
      return "waiting";
    case Phase::kEngaging:
      return "engaging";
    case Phase::kActive:
      return "active";
    case Phase::kReleasing:
      return "releasing";
    case Phase::kReleased:
      return "released";
    case Phase::kDamping:
      return "damping";
  }
  return "?";
}

const char* to_string(Fault f) noexcept {
  switch (f) {
    case Fault::kNone:
      return "none";
    case Fault::kStateLost:
      return "state_lost";
    case Fault::kStateNonFinite:
      return "state_non_finite";
    case Fault::kCommandNonFinite:
      return "command_non_finite";
    case Fault::kMotorFault:
      return "motor_fault";
    case Fault::kSecondWriter:
      return "second_writer";
  }
  return "?";
}

void Supervisor::on_state(double t, bool crc_ok, bool finite) noexcept {
  if (!crc_ok) {
    ++counts_.state_crc_bad;  // dropped: a corrupted state is no state (its age goes on growing)
    return;
  }
  if (!finite) {
    ++counts_.state_non_finite;
    pending_state_fault_ = true;  // update() goes to damping
    return;
  }
  ++counts_.states;
  // the gaps while engaged, and the one that raised a lost-state alarm until the state returned
  const bool lost_gap = phase_ == Phase::kDamping && fault_ == Fault::kStateLost && !lost_gap_closed_;
  if (have_state_ && (phase_ == Phase::kEngaging || phase_ == Phase::kActive || phase_ == Phase::kReleasing || lost_gap)) {
    counts_.max_state_gap = std::max(counts_.max_state_gap, t - t_state_);
  }
  lost_gap_closed_ = lost_gap_closed_ || lost_gap;
  have_state_ = true;
  t_state_ = t;
}

void Supervisor::on_motor_fault(int motor, std::uint32_t code) noexcept {
  ++counts_.motor_faults;
  if (fault_motor_ < 0) {
    fault_motor_ = motor;
    fault_code_ = code;
  }
  pending_motor_fault_ = true;
}

void Supervisor::engage(double t) noexcept {
  if (phase_ != Phase::kWaiting || !have_state_) return;
  phase_ = Phase::kEngaging;
  t_engage_ = t;
}

void Supervisor::release(double t) noexcept {
  if (phase_ != Phase::kEngaging && phase_ != Phase::kActive) return;
  weight_at_release_ = weight(t);
  phase_ = Phase::kReleasing;
  t_release_ = t;
}

void Supervisor::command_fault() noexcept {
  ++counts_.command_non_finite;
  if (phase_ != Phase::kDamping) to_damping(t_state_, Fault::kCommandNonFinite);
}

void Supervisor::to_damping(double t, Fault f) noexcept {
  weight_frozen_ = weight(t);  // arm_sdk: the damping command at the weight it had
  phase_ = Phase::kDamping;
  fault_ = f;
  damping_since_ = t;
}

Phase Supervisor::update(double t) noexcept {
  if (phase_ == Phase::kDamping || phase_ == Phase::kReleased) return phase_;
  if (pending_state_fault_) {
    pending_state_fault_ = false;
    if (phase_ != Phase::kWaiting) {
      to_damping(t, Fault::kStateNonFinite);
      return phase_;
    }
  }
  if (pending_motor_fault_) {
    pending_motor_fault_ = false;
    if (phase_ != Phase::kWaiting) {
      to_damping(t, Fault::kMotorFault);
      return phase_;
    }
  }
  if (phase_ == Phase::kWaiting) return phase_;
  if (t - t_state_ > config_.state_timeout) {
    ++counts_.state_lost;
    counts_.max_state_gap = std::max(counts_.max_state_gap, t - t_state_);  // at least this long
    to_damping(t, Fault::kStateLost);
    return phase_;
  }
  const bool ramps = config_.channel == Channel::kArmSdk && config_.weight_ramp > 0.0;
  if (phase_ == Phase::kEngaging && (!ramps || t - t_engage_ >= config_.weight_ramp)) phase_ = Phase::kActive;
  if (phase_ == Phase::kReleasing && (!ramps || t - t_release_ >= config_.weight_ramp * weight_at_release_)) {
    phase_ = Phase::kReleased;
  }
  return phase_;
}

double Supervisor::weight(double t) const noexcept {
  if (config_.channel != Channel::kArmSdk) return 1.0;  // lowcmd: no blending
  const double ramp = std::max(config_.weight_ramp, 1e-9);
  switch (phase_) {
    case Phase::kWaiting:
      return 0.0;
    case Phase::kEngaging:
      return std::clamp((t - t_engage_) / ramp, 0.0, 1.0);
    case Phase::kActive:
      return 1.0;
    case Phase::kReleasing:
      return std::clamp(weight_at_release_ - (t - t_release_) / ramp, 0.0, 1.0);
    case Phase::kReleased:
      return 0.0;
    case Phase::kDamping: {
      const double out = std::max(0.0, t - damping_since_ - config_.damping_hold);  // ramping out since
      return std::clamp(weight_frozen_ - out / ramp, 0.0, weight_frozen_);
    }
  }
  return 0.0;
}

bool Supervisor::handed_back(double t) const noexcept {
  if (phase_ == Phase::kReleased) return true;
  return phase_ == Phase::kDamping && config_.channel == Channel::kArmSdk && weight(t) <= 0.0;
}

namespace {
double clamp_count(double v, double lo, double hi, long& clamped) noexcept {
  if (v < lo) {
    ++clamped;
    return lo;
  }
  if (v > hi) {
    ++clamped;
    return hi;
  }
  return v;
}
}  // namespace

bool motor_fields(const Supervisor& s, std::span<const JointMotor> motors, const MotorCommands& c, std::span<const double> q_meas,
                  std::span<const double> qd_meas, std::span<MotorFields> out, long& clamped) noexcept {
  const Phase p = s.phase();
  const SupervisorConfig& cfg = s.config();
  if (p == Phase::kWaiting) {
    for (auto& f : out) f = MotorFields{};
    return true;
  }
  if (p == Phase::kDamping) {
    for (std::size_t k = 0; k < motors.size() && k < out.size(); ++k) {
      const int j = motors[k].joint;
      const double qm = j >= 0 && static_cast<std::size_t>(j) < q_meas.size() && std::isfinite(q_meas[j]) ? q_meas[j] : 0.0;
      out[k] = MotorFields{qm, 0.0, 0.0, motors[k].hand >= 0 ? cfg.hand_damping_kd : cfg.damping_kd, 0.0};
    }
    return true;
  }
  // engaging, active, releasing, released: ulna's commands within the limits
  long local_clamped = 0;
  for (std::size_t k = 0; k < motors.size() && k < out.size(); ++k) {
    const JointMotor& m = motors[k];
    const auto j = static_cast<std::size_t>(m.joint);
    if (j >= c.q.size() || j >= c.qd.size() || j >= c.kp.size() || j >= c.kd.size() || j >= c.tau_ff.size()) return false;
    const double v[5] = {c.q[j], c.qd[j], c.kp[j], c.kd[j], c.tau_ff[j]};
    for (double x : v) {
      if (!std::isfinite(x)) return false;
    }
    MotorFields f;
    f.q = clamp_count(v[0], m.lower, m.upper, local_clamped);
    f.dq = v[1];
    f.kp = clamp_count(v[2], 0.0, cfg.kp_max, local_clamped);
    f.kd = clamp_count(v[3], 0.0, cfg.kd_max, local_clamped);
    // a clamped target or gain: the feed-forward keeps the torque at the measured state what
    // the controller computed (the law is not changed by the clamp, only its stiffness after)
    const double qm = j < q_meas.size() && std::isfinite(q_meas[j]) ? q_meas[j] : f.q;
    const double dqm = j < qd_meas.size() && std::isfinite(qd_meas[j]) ? qd_meas[j] : f.dq;
    const double ff = v[4] + v[2] * (v[0] - qm) + v[3] * (v[1] - dqm) - f.kp * (f.q - qm) - f.kd * (f.dq - dqm);
    f.tau = clamp_count(std::isfinite(ff) ? ff : v[4], -m.effort, m.effort, local_clamped);
    out[k] = f;
  }
  clamped += local_clamped;
  return true;
}

namespace {
/// The held motors into a LowCmd_'s motor slots (mode byte `mode(motor)`).
template <class Slots, class Mode>
void write_held(const BodyExtras& x, Slots& mc, Mode mode) noexcept {
  for (const HeldMotor& h : x.held) {
    if (h.motor < 0 || h.motor >= static_cast<int>(mc.size())) continue;
    write_motor_cmd(mode(h.motor), MotorFields{h.q, 0.0, x.hold_kp, x.hold_kd, 0.0}, mc[static_cast<std::size_t>(h.motor)]);
  }
}
}  // namespace

std::vector<HeldMotor> held_motors(const Board& board, std::span<const JointMotor> motors) {
  std::vector<HeldMotor> out;
  for (int i = 0; i < 64; ++i) {
    if (!((board.held_motors >> i) & 1u)) continue;
    const bool driven =
        std::any_of(motors.begin(), motors.end(), [&](const JointMotor& m) { return m.hand < 0 && m.motor == i; });
    if (!driven) out.push_back(HeldMotor{i, 0.0});
  }
  return out;
}

void fill_low_cmd(Channel channel, std::span<const JointMotor> motors, std::span<const MotorFields> fields,
                  const BodyExtras& extras, std::uint8_t mode_machine, unitree_hg::msg::dds_::LowCmd_& out) noexcept {
  const double weight = extras.weight;
  out = unitree_hg::msg::dds_::LowCmd_{};
  out.mode_pr(0);  // PR: the ankles' pitch and roll
  out.mode_machine(mode_machine);
  auto& mc = out.motor_cmd();
  for (std::size_t k = 0; k < motors.size() && k < fields.size(); ++k) {
    const JointMotor& m = motors[k];
    if (m.hand >= 0 || m.motor < 0 || m.motor >= static_cast<int>(mc.size())) continue;
    if (channel == Channel::kArmSdk && !g1_board().arm_sdk_may(m.motor)) continue;  // never a leg (joint_motors refuses it too)
    write_motor_cmd(1, fields[k], mc[static_cast<std::size_t>(m.motor)]);
  }
  write_held(extras, mc, [](int) { return std::uint8_t{1}; });
  if (channel == Channel::kArmSdk) mc[kArmSdkWeightSlot].q(static_cast<float>(std::clamp(weight, 0.0, 1.0)));
  seal(out);
}

void fill_low_cmd(const Board& board, Channel channel, std::span<const JointMotor> motors, std::span<const MotorFields> fields,
                  const BodyExtras& extras, unitree_go::msg::dds_::LowCmd_& out) noexcept {
  const double weight = extras.weight;
  out = unitree_go::msg::dds_::LowCmd_{};
  out.head({0xFE, 0xEF});
  out.level_flag(0xFF);  // low level
  out.gpio(0);
  auto& mc = out.motor_cmd();
  for (std::size_t k = 0; k < motors.size() && k < fields.size(); ++k) {
    const JointMotor& m = motors[k];
    if (m.hand >= 0 || m.motor < 0 || m.motor >= static_cast<int>(mc.size())) continue;
    if (channel == Channel::kArmSdk && !board.arm_sdk_may(m.motor)) continue;  // never a leg
    const bool weak = (board.weak_motors >> m.motor) & 1u;
    write_motor_cmd(weak ? 0x01 : 0x0A, fields[k], mc[static_cast<std::size_t>(m.motor)]);
  }
  write_held(extras, mc, [&](int i) { return ((board.weak_motors >> i) & 1u) ? std::uint8_t{0x01} : std::uint8_t{0x0A}; });
  if (channel == Channel::kArmSdk && board.weight_slot >= 0 && board.weight_slot < static_cast<int>(mc.size())) {
    mc[static_cast<std::size_t>(board.weight_slot)].q(static_cast<float>(std::clamp(weight, 0.0, 1.0)));
  }
  seal(out);
}

namespace {
constexpr std::uint64_t bits(int from, int to) noexcept {  // motors from..to
  std::uint64_t b = 0;
  for (int i = from; i <= to; ++i) b |= std::uint64_t{1} << i;
  return b;
}
}  // namespace

const Board& g1_board() noexcept {
  static const Board b{"G1", Family::kHg, kG1Motors, kArmSdkWeightSlot, bits(12, 28), bits(15, 28), 0, bits(12, 14), true};
  return b;
}

const Board& h1_board() noexcept {
  // Unitree's H1 examples: the ankles (10, 11) and the arms are the weak motors
  static const Board b{"H1", Family::kGo, kH1Motors, 9, bits(6, 6) | bits(12, 19), bits(12, 19), bits(10, 19), bits(6, 6), false};
  return b;
}

const Board& board_for(Family f) noexcept { return f == Family::kGo ? h1_board() : g1_board(); }

const std::array<const char*, 7> kDex3Motors = {"hand_thumb_0_joint",  "hand_thumb_1_joint",  "hand_thumb_2_joint",
                                                "hand_middle_0_joint", "hand_middle_1_joint", "hand_index_0_joint",
                                                "hand_index_1_joint"};

std::vector<JointMotor> joint_motors(const RobotInfo& info, Channel channel, const Board& board) {
  std::vector<JointMotor> out;
  for (int j = 0; j < static_cast<int>(info.joints.size()); ++j) {
    const JointInfo& ji = info.joints[static_cast<std::size_t>(j)];
    JointMotor m;
    m.joint = j;
    m.lower = ji.lower;
    m.upper = ji.upper;
    m.effort = ji.effort_limit;
    for (int k = 0; k < static_cast<int>(board.motors.size()); ++k) {
      if (is_motor_joint(board.motors[static_cast<std::size_t>(k)], ji.name)) m.motor = k;
    }
    for (int side = 0; side < 2 && m.motor < 0 && board.has_dex3; ++side) {
      for (int k = 0; k < static_cast<int>(kDex3Motors.size()); ++k) {
        if (ji.name == std::string(side == 0 ? "left_" : "right_") + kDex3Motors[static_cast<std::size_t>(k)]) {
          m.motor = k;
          m.hand = side;
        }
      }
    }
    if (m.motor < 0) {
      // a motor of another Unitree robot that this board lacks (G1's wrists on H1's board):
      // the model is not this robot, and a joint of it would go undriven
      for (const Board* other : {&g1_board(), &h1_board()}) {
        if (other == &board) continue;
        for (const char* name : other->motors) {
          if (is_motor_joint(name, ji.name)) {
            throw std::invalid_argument("the model's joint " + ji.name + " is one of " + other->robot + "'s motors but none of " +
                                        board.robot + "'s: the model is not a " + board.robot + " (docs/unitree.md)");
          }
        }
      }
      continue;
    }
    if (channel == Channel::kArmSdk && m.hand < 0 && !board.arm_sdk_may(m.motor)) {
      throw std::invalid_argument("the arm-only channel (rt/arm_sdk) never commands a leg: joint " + ji.name + " is " +
                                  board.robot + "'s motor " + std::to_string(m.motor) +
                                  " (use --unitree-channel lowcmd only with the robot hanging)");
    }
    out.push_back(m);
  }
  if (out.empty()) {
    throw std::invalid_argument(std::string("none of the model's joints is one of Unitree ") + board.robot +
                                "'s motors (docs/unitree.md)");
  }
  // every arm motor of the board, or the model is another robot's under the same joint names
  // (H1's 4-joint arms are not G1's 7-joint ones; H1-2's arms sit at other indices)
  const int want = std::popcount(board.arm_motors);
  const long arm = std::count_if(out.begin(), out.end(),
                                 [&](const JointMotor& m) { return m.hand < 0 && ((board.arm_motors >> m.motor) & 1u); });
  if (arm != want) {
    throw std::invalid_argument("the model has " + std::to_string(arm) + " of " + board.robot + "'s " + std::to_string(want) +
                                " arm motors: it is not a " + board.robot +
                                " (ulna has the index maps of G1 over unitree_hg "
                                "and H1 over unitree_go; H1-2's is not built; docs/unitree.md)");
  }
  return out;
}

}  // namespace ulna::unitree
