// ulna — the safety of driving a real Unitree robot (docs/unitree.md), as plain code on plain
// data with the time passed in: UnitreeRobot runs it every control period, and
// tests/unitree/test_unitree_supervisor.cpp drives it on a fake clock.
//
//   waiting ─(first valid LowState)─▶ engaging ─(weight 1)─▶ active ─(release)─▶ releasing ─▶ released
//      any phase ─(LowState lost for state_timeout, a non-finite state or command, a motor's
//                  fault bit, a second writer)─▶ damping (latched)
//
// In the arm-only channel (rt/arm_sdk) the weight in an unused motor slot (G1: 29, H1: 9)
// blends ulna's command with the robot's own controller: ramped 0 → 1 at engagement and 1 → 0
// at release, never a leg motor commanded. In damping, every motor ulna drives gets kp = 0,
// kd = damping_kd, tau = 0 (the damper of Unitree's own examples); on arm_sdk, after
// damping_hold, the weight ramps from where it was to 0, handing the arms back to the robot's
// own controller. Damping is latched: a lost robot is not resumed without the operator. The
// board's held motors (the waist) are held where they were at engagement in every phase after.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "ulna/robot.hpp"
#include "unitree_go.h"
#include "unitree_hg.h"

namespace ulna::unitree {

/// rt/arm_sdk: the arms (and waist) only, blended with the robot's own balance controller by
/// the weight; rt/lowcmd: every motor, for a robot whose own controller is off (hanging, or a
/// simulator such as `ulna node robot --protocol unitree-hg`).
enum class Channel : std::uint8_t { kArmSdk, kLowCmd };
const char* topic(Channel c) noexcept;

enum class Phase : std::uint8_t { kWaiting, kEngaging, kActive, kReleasing, kReleased, kDamping };
const char* to_string(Phase p) noexcept;

/// Why the supervisor went to damping.
/// kSecondWriter: another writer on a topic ulna reads or writes (a second robot's states, a
/// second controller's commands): one writer per topic (docs/unitree.md).
enum class Fault : std::uint8_t { kNone, kStateLost, kStateNonFinite, kCommandNonFinite, kMotorFault, kSecondWriter };
const char* to_string(Fault f) noexcept;

/// Unitree's two families of low-level messages: hg (G1, H1-2: unitree_hg, 35 motor slots,
/// mode_machine) and go (H1, Go2: unitree_go, 20 slots, head and level_flag).
enum class Family : std::uint8_t { kHg, kGo };

/// One robot's motor board as Unitree publishes it (its JointIndex): which message family,
/// which motor each index is (as the joints are named in the robot's URDF), the slot whose q
/// carries the arm_sdk weight (kNotUsedJoint), the motors arm_sdk may command (the arms and
/// waist: a bit per motor index; every other one is a leg and is never commanded), the arm
/// motors a model must have all of, and the motors that take Unitree's "weak motor" mode.
struct Board {
  const char* robot;  ///< "G1", "H1"
  Family family;
  std::span<const char* const> motors;  ///< by motor index; "" unused
  int weight_slot;
  std::uint64_t arm_sdk_motors;  ///< bit i: arm_sdk may command motor i
  std::uint64_t arm_motors;      ///< bit i: an arm motor (all of them are driven, or none)
  std::uint64_t weak_motors;     ///< bit i: mode 0x01 (go family; every other one 0x0A)
  /// bit i: a body motor every command holds when ulna's model does not drive it (G1's waist
  /// 12-14, H1's torso 6): arm_sdk at full weight takes these from the robot's own controller
  /// too, and a slot left at kp = kd = 0 there is a limp waist under a standing robot
  std::uint64_t held_motors;
  bool has_dex3;  ///< Unitree's Dex3-1 hands on rt/dex3/{left,right}
  bool arm_sdk_may(int motor) const noexcept { return motor >= 0 && motor < 64 && ((arm_sdk_motors >> motor) & 1u); }
};
/// G1 (29 DoF) over unitree_hg: legs 0-11, waist 12-14, left arm 15-21, right arm 22-28, weight in 29.
const Board& g1_board() noexcept;
/// H1 over unitree_go: legs 0-5, 7, 8, 10, 11, torso 6, right arm 12-15, left arm 16-19, weight in 9.
const Board& h1_board() noexcept;
/// The board of a family: hg → G1, go → H1 (the robots whose index maps ulna has).
const Board& board_for(Family f) noexcept;

/// G1's: the weight's slot and the first motor arm_sdk may command (kept for G1's callers).
inline constexpr int kArmSdkWeightSlot = 29;
inline constexpr int kFirstArmSdkMotor = 12;

/// Unitree's documented motor status bits that are faults (docs/unitree.md, "Motor state
/// bits"): 0x1-0x10000 (over-current, over/under-voltage, overheating, temperature anomalies,
/// encoders, calibration/BOOT data, abnormal reset, motor locked, chip validation), 0x40000
/// (communication verification), 0x80000 (driver version too low), 0x40000000 and 0x80000000
/// (the motor's and the PC's connection timeouts). Not faults: 0x20000, which Unitree documents
/// as a warning (calibration mode), and the bits Unitree does not document.
inline constexpr std::uint32_t kMotorFaultBits = 0xC00DFFFFu;

struct SupervisorConfig {
  Channel channel = Channel::kArmSdk;
  double state_timeout = 0.008;  ///< [s] without a valid LowState (4 of the robot's 2 ms): damping (lost)
  double weight_ramp = 2.0;      ///< [s] the arm_sdk weight from 0 to 1 and back
  double damping_kd = 2.0;       ///< [N m s/rad] the body motors' damping
  double hand_damping_kd = 0.1;  ///< [N m s/rad] the hand motors'
  /// [N m/rad], [N m s/rad] no gain above (a scheduled gain is clamped, counted): within what
  /// Unitree's own arm clients send (kp 40-80, kd 1.5-3; docs/unitree.md, "Gains")
  double kp_max = 100.0;
  double kd_max = 5.0;
  /// The held motors' gains [N m/rad], [N m s/rad]: Unitree's g1_arm7_sdk_dds_example holds
  /// every motor it commands on arm_sdk, the waist among them, at kp 60, kd 1.5
  double hold_kp = 60.0;
  double hold_kd = 1.5;
  double damping_hold = 1.0;  ///< [s] arm_sdk: damping at the weight it had, then the weight ramps to 0
  /// The bits of a driven motor's MotorState_.motorstate (hg: G1's motors and Dex3's) that are
  /// faults (damping); the others are counted as warnings. Default: kMotorFaultBits.
  std::uint32_t motor_fault_mask = kMotorFaultBits;
};

struct SupervisorCounts {
  long states = 0;              ///< valid LowStates
  long state_crc_bad = 0;       ///< dropped for their CRC
  long state_non_finite = 0;    ///< with a NaN or infinite value in a motor ulna drives (a fault)
  long state_lost = 0;          ///< alarms: no valid state for state_timeout
  long commands = 0;            ///< commands built (published unless a dry run)
  long command_non_finite = 0;  ///< commands with a non-finite value (a fault; never sent)
  long clamped = 0;             ///< values clamped to a joint, effort or gain limit
  long motor_faults = 0;        ///< states in which a driven motor reported a fault bit
  long motor_warnings = 0;      ///< states in which a driven motor reported only bits that are not faults
  double max_state_gap = 0.0;   ///< [s] the longest time between valid states while engaged (the lost state's gap included)
};

/// A robot joint driven through a motor: a body motor (index in LowCmd_) or a hand's.
struct JointMotor {
  int joint = -1;                                 ///< the robot joint (RobotInfo order)
  int motor = -1;                                 ///< body motor index, or the hand motor index (0-6)
  int hand = -1;                                  ///< -1 body; 0 left Dex3, 1 right Dex3
  double lower = 0.0, upper = 0.0, effort = 0.0;  ///< the model's limits [rad], [N m]
};

class Supervisor {
 public:
  explicit Supervisor(SupervisorConfig config) : config_(config) {}

  /// A LowState arrived at time t [s] (its CRC and finiteness as checked by the caller).
  void on_state(double t, bool crc_ok, bool finite) noexcept;
  /// A valid state in which a driven motor (`motor`: its index in the caller's JointMotor
  /// list) reported `code` (its motorstate, masked by motor_fault_mask and non-zero): counted;
  /// once engaged, update() goes to damping. The first one is kept (first_motor_fault).
  void on_motor_fault(int motor, std::uint32_t code) noexcept;
  /// The engagement starts (the controller starts from the measured state): the weight ramps in.
  void engage(double t) noexcept;
  /// The end: the weight ramps out (arm_sdk), then released.
  void release(double t) noexcept;
  /// A command with a non-finite value was computed: damping.
  void command_fault() noexcept;
  /// Another writer on a state or command topic at time t: damping.
  void second_writer(double t) noexcept {
    if (phase_ != Phase::kDamping) to_damping(t, Fault::kSecondWriter);
  }
  /// The phase at time t (checks the state's age first: lost → damping).
  Phase update(double t) noexcept;

  Phase phase() const noexcept { return phase_; }
  Fault fault() const noexcept { return fault_; }
  /// The arm_sdk weight at time t (after update(t)), 0..1: in damping, the weight it had for
  /// damping_hold, then ramping to 0 over weight_ramp.
  double weight(double t) const noexcept;
  /// Nothing left to hand back at time t: released, or damping with the weight at 0 (arm_sdk);
  /// lowcmd in damping never is (there is no robot controller to hand the arms to).
  bool handed_back(double t) const noexcept;
  /// When damping started [s] (-1: never), the last valid state [s].
  double damping_since() const noexcept { return damping_since_; }
  double last_state() const noexcept { return t_state_; }
  bool have_state() const noexcept { return have_state_; }
  /// The first motor fault: {the JointMotor index, its code}; {-1, 0} for none.
  std::pair<int, std::uint32_t> first_motor_fault() const noexcept { return {fault_motor_, fault_code_}; }
  SupervisorCounts& counts() noexcept { return counts_; }
  const SupervisorCounts& counts() const noexcept { return counts_; }
  const SupervisorConfig& config() const noexcept { return config_; }

 private:
  void to_damping(double t, Fault f) noexcept;

  SupervisorConfig config_;
  Phase phase_ = Phase::kWaiting;
  Fault fault_ = Fault::kNone;
  bool have_state_ = false;
  double t_state_ = 0.0, t_engage_ = 0.0, t_release_ = 0.0, weight_at_release_ = 0.0, damping_since_ = -1.0;
  double weight_frozen_ = 0.0;
  bool pending_state_fault_ = false, pending_motor_fault_ = false, lost_gap_closed_ = false;
  int fault_motor_ = -1;
  std::uint32_t fault_code_ = 0;
  SupervisorCounts counts_;
};

/// One motor's command fields.
struct MotorFields {
  double q = 0, dq = 0, kp = 0, kd = 0, tau = 0;
};

/// The command for every motor ulna drives, in the phase: ulna's MotorCommands within the
/// joint, effort and gain limits (engaging, active, releasing: the last command held), damping,
/// or nothing sent yet (waiting: every field 0). A target or gain clamped moves its difference
/// into the feed-forward, so that the torque at the measured state `q_meas`, `qd_meas` (robot
/// order) stays the controller's, itself within the effort limit. Non-finite input: returns
/// false (the caller faults), `out` untouched. `clamped` counts the values clamped.
bool motor_fields(const Supervisor& s, std::span<const JointMotor> motors, const MotorCommands& c, std::span<const double> q_meas,
                  std::span<const double> qd_meas, std::span<MotorFields> out, long& clamped) noexcept;

/// One motor's fields into its MotorCmd_ (hg or go, body or hand), with its mode byte.
template <class MotorCmd>
void write_motor_cmd(std::uint8_t mode, const MotorFields& f, MotorCmd& d) noexcept {
  d.mode(mode);
  d.q(static_cast<float>(f.q));
  d.dq(static_cast<float>(f.dq));
  d.kp(static_cast<float>(f.kp));
  d.kd(static_cast<float>(f.kd));
  d.tau(static_cast<float>(f.tau));
}

/// A body motor held where it was at engagement: one of the board's held motors that the
/// model does not drive (G1's waist).
struct HeldMotor {
  int motor = -1;  ///< body motor index
  double q = 0.0;  ///< [rad] its measured position at engagement
};

/// The body's held motors: the board's held_motors that no JointMotor drives (positions 0
/// until the caller sets them from the robot's state).
std::vector<HeldMotor> held_motors(const Board& board, std::span<const JointMotor> motors);

/// What a command carries besides the driven motors: the held motors at the hold gains
/// (kp, kd [N m/rad], [N m s/rad]; none while waiting), and the arm_sdk weight.
struct BodyExtras {
  std::span<const HeldMotor> held;
  double hold_kp = 0.0, hold_kd = 0.0;
  double weight = 0.0;
};

/// The body motors' LowCmd_ (every slot zero first, so a leg is never commanded through
/// arm_sdk): the mode and the fields for each body motor in `motors`, the held motors at
/// their engagement position, the weight in the board's slot (arm_sdk), the CRC sealed.
/// hg (G1): mode 1, mode_machine echoed from the robot.
void fill_low_cmd(Channel channel, std::span<const JointMotor> motors, std::span<const MotorFields> fields,
                  const BodyExtras& extras, std::uint8_t mode_machine, unitree_hg::msg::dds_::LowCmd_& out) noexcept;
/// go (H1): head 0xFE 0xEF, level_flag 0xFF (low level), mode 0x01 for the board's weak
/// motors and 0x0A for the others, as Unitree's H1 examples set them.
void fill_low_cmd(const Board& board, Channel channel, std::span<const JointMotor> motors, std::span<const MotorFields> fields,
                  const BodyExtras& extras, unitree_go::msg::dds_::LowCmd_& out) noexcept;

/// The Dex3 hand motor's mode byte: its id (bits 0-3), status 1 (enabled, bits 4-6), no
/// timeout (bit 7), as Unitree's hand examples set it.
constexpr std::uint8_t dex3_mode(int id) noexcept { return static_cast<std::uint8_t>((id & 0x0F) | (0x01 << 4)); }

/// Unitree G1's Dex3-1 hand motors, as the joints are named in G1's MJCF ({side} left/right).
extern const std::array<const char*, 7> kDex3Motors;  // "hand_thumb_0_joint", ...

/// The joints of `info` driven through the board's motors (and, on G1, the Dex3 hands), with
/// the model's limits; throws std::invalid_argument, saying why, when the arm-only channel
/// would need a leg motor, when the model has only some of the board's arm motors (another
/// robot's arms under the same names), or when no joint is one of the board's motors.
std::vector<JointMotor> joint_motors(const RobotInfo& info, Channel channel, const Board& board);
inline std::vector<JointMotor> g1_joint_motors(const RobotInfo& info, Channel channel) {
  return joint_motors(info, channel, g1_board());
}

}  // namespace ulna::unitree
