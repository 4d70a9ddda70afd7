// ulna — what a Unitree robot's motor boards do with the low-level command (docs/unitree.md),
// as plain code: ulna's simulated G1 serving Unitree's interface (`ulna node robot --protocol
// unitree-hg`) runs it, and a test drives it on a fake clock.
//
//   rt/lowcmd (LowCmd_, hg or go) ─▶ CRC checked (a bad one dropped, counted) ─▶ per motor,
//   enabled (mode non-zero: hg 1, go 0x01 or 0x0A): tau + kp (q - q_m) + kd (dq - dq_m), within
//   the joint's effort limit; disabled or no valid command for `command_timeout`: damping,
//   -damping_kd dq_m (counted once per episode) — never a held stale torque.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "unitree_go.h"
#include "unitree_hg.h"

namespace ulna::unitree {

/// Unitree G1's 29 motors by their index in LowCmd_/LowState_ (Unitree's G1 JointIndex: the
/// legs 0-11, the waist 12-14, the left arm 15-21, the right arm 22-28), as the joints are
/// named in G1's MJCF and URDF.
extern const std::array<const char*, 29> kG1Motors;

/// Unitree H1's 20 motors by their index in unitree_go's LowCmd_/LowState_ (Unitree's H1
/// JointIndex: the legs and torso 0-11 with slot 9 unused (""), the right arm 12-15, the left
/// arm 16-19: right before left, unlike G1), as the joints are named in H1's URDF.
extern const std::array<const char*, 20> kH1Motors;

/// Whether a model's joint is the motor's: the same name, or the name without URDF's "_joint"
/// suffix (MuJoCo Menagerie's MJCF names, e.g. H1's "left_elbow").
bool is_motor_joint(std::string_view motor, std::string_view joint) noexcept;

/// For each of `motors`, the index of the robot joint of that name (-1: the robot has none).
std::vector<int> motor_map(std::span<const char* const> motors, std::span<const std::string> joint_names);

/// One motor's fields of a LowCmd_, of either family.
struct MotorCommand {
  std::uint8_t mode = 0;
  float q = 0, dq = 0, tau = 0, kp = 0, kd = 0;
};

/// A LowCmd_'s motors, of either family (hg: 35 slots, go: 20), and whether its CRC was right.
struct LowCommand {
  std::array<MotorCommand, 35> motor{};
  std::size_t slots = 0;
  std::uint8_t mode_machine = 0;  ///< hg only
  bool crc_ok = false;
};
LowCommand low_command(const unitree_hg::msg::dds_::LowCmd_& m) noexcept;
LowCommand low_command(const unitree_go::msg::dds_::LowCmd_& m) noexcept;

/// Whether every field of the motor is finite.
bool finite(const MotorCommand& c) noexcept;

struct MotorBoardConfig {
  double command_timeout = 0.1;  ///< [s] without a valid command: damping
  double damping_kd = 2.0;       ///< [N m s/rad] the damping mode's
};

struct MotorBoardCounts {
  long received = 0;  ///< commands
  long crc_bad = 0;   ///< dropped for their CRC
  long applied = 0;
  long non_finite = 0;  ///< dropped for a NaN or infinite value in an enabled motor
  long timeouts = 0;    ///< episodes of no valid command for command_timeout
};

class MotorBoards {
 public:
  /// `motor_to_joint`: robot joint per motor (-1 none); `effort_limit`: per robot joint [N m].
  MotorBoards(std::vector<int> motor_to_joint, std::vector<double> effort_limit, MotorBoardConfig config = {});

  /// A command arrived at time t [s]; returns whether it was applied (CRC and values valid).
  bool on_command(double t, const LowCommand& m) noexcept;
  bool on_command(double t, const unitree_hg::msg::dds_::LowCmd_& m) noexcept { return on_command(t, low_command(m)); }
  bool on_command(double t, const unitree_go::msg::dds_::LowCmd_& m) noexcept { return on_command(t, low_command(m)); }
  /// Whether a valid command has arrived (the robot is in low-level mode from then on).
  bool commanded() const noexcept { return have_; }
  /// The robot joints' torques at time t for the measured q, dq (robot order); joints no motor
  /// drives get 0.
  void torques(double t, std::span<const double> q, std::span<const double> dq, std::span<double> tau) noexcept;
  /// Whether the boards are damping (no valid command lately, or latched).
  bool damping(double t) const noexcept { return latched_ || !have_ || t - t_last_ > config_.command_timeout; }
  /// Damping from now until the end, whatever commands arrive (an alarm: a second writer).
  void latch_damping() noexcept { latched_ = true; }

  /// A LowState_ of the measured state (q, dq, the torques applied as tau_est), its CRC set.
  void state(std::uint32_t tick, std::span<const double> q, std::span<const double> dq, std::span<const double> tau,
             unitree_hg::msg::dds_::LowState_& out) const noexcept;
  void state(std::uint32_t tick, std::span<const double> q, std::span<const double> dq, std::span<const double> tau,
             unitree_go::msg::dds_::LowState_& out) const noexcept;

  const MotorBoardCounts& counts() const noexcept { return counts_; }

 private:
  std::vector<int> map_;
  std::vector<double> limit_;
  MotorBoardConfig config_;
  LowCommand last_;
  bool have_ = false, in_timeout_ = false, latched_ = false;
  double t_last_ = 0.0;
  MotorBoardCounts counts_;
};

}  // namespace ulna::unitree
