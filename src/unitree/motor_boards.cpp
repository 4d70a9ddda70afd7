#include "unitree/motor_boards.hpp"

#include <algorithm>
#include <cmath>

#include "unitree/crc.hpp"

namespace ulna::unitree {

const std::array<const char*, 29> kG1Motors = {
    "left_hip_pitch_joint",     "left_hip_roll_joint",     "left_hip_yaw_joint",         "left_knee_joint",
    "left_ankle_pitch_joint",   "left_ankle_roll_joint",   "right_hip_pitch_joint",      "right_hip_roll_joint",
    "right_hip_yaw_joint",      "right_knee_joint",        "right_ankle_pitch_joint",    "right_ankle_roll_joint",
    "waist_yaw_joint",          "waist_roll_joint",        "waist_pitch_joint",          "left_shoulder_pitch_joint",
    "left_shoulder_roll_joint", "left_shoulder_yaw_joint", "left_elbow_joint",           "left_wrist_roll_joint",
    "left_wrist_pitch_joint",   "left_wrist_yaw_joint",    "right_shoulder_pitch_joint", "right_shoulder_roll_joint",
    "right_shoulder_yaw_joint", "right_elbow_joint",       "right_wrist_roll_joint",     "right_wrist_pitch_joint",
    "right_wrist_yaw_joint"};

const std::array<const char*, 20> kH1Motors = {"right_hip_roll_joint",
                                               "right_hip_pitch_joint",
                                               "right_knee_joint",
                                               "left_hip_roll_joint",
                                               "left_hip_pitch_joint",
                                               "left_knee_joint",
                                               "torso_joint",
                                               "left_hip_yaw_joint",
                                               "right_hip_yaw_joint",
                                               "",
                                               "left_ankle_joint",
                                               "right_ankle_joint",
                                               "right_shoulder_pitch_joint",
                                               "right_shoulder_roll_joint",
                                               "right_shoulder_yaw_joint",
                                               "right_elbow_joint",
                                               "left_shoulder_pitch_joint",
                                               "left_shoulder_roll_joint",
                                               "left_shoulder_yaw_joint",
                                               "left_elbow_joint"};

bool is_motor_joint(std::string_view motor, std::string_view joint) noexcept {
  if (motor.empty()) return false;
  if (joint == motor) return true;
  // MuJoCo Menagerie's MJCF drops URDF's "_joint" suffix (H1: "left_elbow")
  constexpr std::string_view suffix = "_joint";
  return motor.size() == joint.size() + suffix.size() && motor.substr(0, joint.size()) == joint &&
         motor.substr(joint.size()) == suffix;
}

std::vector<int> motor_map(std::span<const char* const> motors, std::span<const std::string> joint_names) {
  std::vector<int> map;
  for (const char* m : motors) {
    const auto it =
        std::find_if(joint_names.begin(), joint_names.end(), [&](const std::string& j) { return is_motor_joint(m, j); });
    map.push_back(it == joint_names.end() ? -1 : static_cast<int>(it - joint_names.begin()));
  }
  return map;
}

MotorBoards::MotorBoards(std::vector<int> motor_to_joint, std::vector<double> effort_limit, MotorBoardConfig config)
    : map_(std::move(motor_to_joint)), limit_(std::move(effort_limit)), config_(config) {}

namespace {

template <class Cmd>
LowCommand to_low_command(const Cmd& m) noexcept {
  LowCommand out;
  out.slots = std::min(out.motor.size(), m.motor_cmd().size());
  for (std::size_t i = 0; i < out.slots; ++i) {
    const auto& c = m.motor_cmd()[i];
    out.motor[i] = {c.mode(), c.q(), c.dq(), c.tau(), c.kp(), c.kd()};
  }
  out.crc_ok = crc_ok(m);
  return out;
}

}  // namespace

LowCommand low_command(const unitree_hg::msg::dds_::LowCmd_& m) noexcept {
  LowCommand out = to_low_command(m);
  out.mode_machine = m.mode_machine();
  return out;
}

LowCommand low_command(const unitree_go::msg::dds_::LowCmd_& m) noexcept { return to_low_command(m); }

bool finite(const MotorCommand& c) noexcept {
  return std::isfinite(c.q) && std::isfinite(c.dq) && std::isfinite(c.tau) && std::isfinite(c.kp) && std::isfinite(c.kd);
}

bool MotorBoards::on_command(double t, const LowCommand& m) noexcept {
  ++counts_.received;
  if (!m.crc_ok) {
    ++counts_.crc_bad;
    return false;
  }
  for (std::size_t i = 0; i < map_.size() && i < m.slots; ++i) {
    if (m.motor[i].mode != 0 && !finite(m.motor[i])) {
      ++counts_.non_finite;
      return false;
    }
  }
  last_ = m;
  have_ = true;
  in_timeout_ = false;
  t_last_ = t;
  ++counts_.applied;
  return true;
}

void MotorBoards::torques(double t, std::span<const double> q, std::span<const double> dq, std::span<double> tau) noexcept {
  std::fill(tau.begin(), tau.end(), 0.0);
  const bool damp = damping(t);
  if (damp && have_ && !in_timeout_) {
    in_timeout_ = true;
    ++counts_.timeouts;
  }
  for (std::size_t i = 0; i < map_.size(); ++i) {
    const int j = map_[i];
    if (j < 0 || static_cast<std::size_t>(j) >= tau.size()) continue;
    const MotorCommand& c = last_.motor[i];
    double u;
    if (damp || c.mode == 0 || i >= last_.slots) {
      u = -config_.damping_kd * dq[static_cast<std::size_t>(j)];
    } else {
      u = c.tau + c.kp * (c.q - q[static_cast<std::size_t>(j)]) + c.kd * (c.dq - dq[static_cast<std::size_t>(j)]);
    }
    const double lim = static_cast<std::size_t>(j) < limit_.size() ? limit_[static_cast<std::size_t>(j)] : 0.0;
    tau[static_cast<std::size_t>(j)] = std::clamp(u, -lim, lim);
  }
}

namespace {

// The measured motors into a LowState_'s motor_state; before any lowcmd the on-board
// controller has every motor enabled (mode 1).
template <class State>
void fill_motors(const std::vector<int>& map, const LowCommand* last, std::span<const double> q, std::span<const double> dq,
                 std::span<const double> tau, State& out) noexcept {
  for (std::size_t i = 0; i < map.size() && i < out.motor_state().size(); ++i) {
    const int j = map[i];
    if (j < 0) continue;
    auto& s = out.motor_state()[i];
    const auto k = static_cast<std::size_t>(j);
    s.mode(last ? last->motor[i].mode : 1);
    s.q(static_cast<float>(q[k]));
    s.dq(static_cast<float>(dq[k]));
    s.tau_est(static_cast<float>(k < tau.size() ? tau[k] : 0.0));
  }
  out.imu_state().quaternion({1.0f, 0.0f, 0.0f, 0.0f});  // the simulated robot's base is fixed
  seal(out);
}

}  // namespace

void MotorBoards::state(std::uint32_t tick, std::span<const double> q, std::span<const double> dq, std::span<const double> tau,
                        unitree_hg::msg::dds_::LowState_& out) const noexcept {
  out = unitree_hg::msg::dds_::LowState_();
  out.tick(tick);
  out.mode_machine(have_ ? last_.mode_machine : 0);
  fill_motors(map_, have_ ? &last_ : nullptr, q, dq, tau, out);
}

void MotorBoards::state(std::uint32_t tick, std::span<const double> q, std::span<const double> dq, std::span<const double> tau,
                        unitree_go::msg::dds_::LowState_& out) const noexcept {
  out = unitree_go::msg::dds_::LowState_();
  out.head({0xFE, 0xEF});  // as an H1's: Unitree's head and level_flag (docs/unitree.md)
  out.level_flag(0xFF);
  out.tick(tick);
  fill_motors(map_, have_ ? &last_ : nullptr, q, dq, tau, out);
}

}  // namespace ulna::unitree
