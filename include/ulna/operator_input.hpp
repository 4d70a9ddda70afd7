// ulna — what the operator unit (02) sends: per arm, a forearm tracker pose and a glove.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <atomic>
#include <cstdint>

#include "ulna/arm_kinematics.hpp"
#include "ulna/hand/force_feedback.hpp"

namespace ulna {

/// Robot hand joints driven by the glove, per hand, in this order (kHandJoints):
/// thumb cmc_abduction, cmc_flexion, mcp, ip; then index, middle, ring, little, each
/// mcp_abduction, mcp_flexion, pip, dip. Names: "{side}_{finger}_{joint}".
inline constexpr int kHandJoints = 20;
inline constexpr std::array<const char*, 5> kFingerNames = {"thumb", "index", "middle", "ring", "little"};
inline constexpr std::array<const char*, 4> kThumbJointNames = {"cmc_abduction", "cmc_flexion", "mcp", "ip"};
inline constexpr std::array<const char*, 4> kFingerJointNames = {"mcp_abduction", "mcp_flexion", "pip", "dip"};

/// One forearm tracker sample, in the shoulder frame of its arm (docs/kinematics.md) [s, m].
struct TrackerSample {
  double t = 0.0;  ///< time stamp of the measurement [s]
  Pose X_ST;       ///< tracker pose; may hold NaN (a broken sample) — it is validated
};

/// One glove sample [s, rad]: the wrist bend and the hand's joint angles (already mapped to
/// the robot hand joints; the glove's raw sensor layout and its mapping are the hand
/// module's).
struct GloveSample {
  double t = 0.0;
  double wrist_pitch = 0.0;                ///< q6 [rad]
  double wrist_yaw = 0.0;                  ///< radial (+) / ulnar deviation [rad]
  std::array<double, kHandJoints> hand{};  ///< kHandJoints order [rad]
};

/// One head sample [s]: the operator's head orientation in the torso reference C (ulna's axes:
/// X forward, Y left, Z up; identity looking straight ahead, level), what the robot's neck
/// aims its head by (include/ulna/control/neck.hpp). A headset sends it; it is validated.
struct HeadSample {
  double t = 0.0;
  Eigen::Quaterniond q_CH = Eigen::Quaterniond::Identity();  ///< unit (x, y, z, w)
};

/// A lock-free "latest value" buffer between one writer (an I/O thread) and one reader (the
/// control cycle): a triple buffer. The writer fills its own slot and swaps it with the middle
/// one; the reader swaps the middle slot in when it is newer. The writer's slot, the middle
/// and the reader's slot are always three different slots, so no slot is ever written and
/// read at once (no data race, no torn value: TSan-clean, unlike a sequence lock whose reader
/// copies while the writer may write). write() and read() never block and never allocate;
/// read() returns false only when nothing was ever written. One writer thread and one reader
/// thread at a time.
template <class T>
class LatestValue {
 public:
  void write(const T& v) noexcept {
    Slot& slot = slots_[back_];
    slot.value = v;
    slot.version = ++written_;
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }

  /// Copies the latest value into `out`; `version` gets a number that changes with every
  /// write (so a reader can tell a new sample from the one it already has).
  bool read(T& out, std::uint64_t& version) noexcept {
    if (middle_.load(std::memory_order_acquire) & kFresh) {
      const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
      front_ = old & kIndex;
    }
    const Slot& slot = slots_[front_];
    if (slot.version == 0) return false;
    out = slot.value;
    version = slot.version;
    return true;
  }

 private:
  struct Slot {
    T value{};
    std::uint64_t version = 0;  ///< 0: never written
  };
  static constexpr std::uint8_t kIndex = 3, kFresh = 4;
  std::array<Slot, 3> slots_{};
  std::atomic<std::uint8_t> middle_{1};  ///< the middle slot's index, | kFresh when the writer put a newer value there
  std::uint8_t back_ = 0;                ///< the writer's slot
  std::uint8_t front_ = 2;               ///< the reader's slot
  std::uint64_t written_ = 0;            ///< writes so far (the writer's)
};

/// The operator unit's slots: one tracker and one glove per arm and the head in, force
/// feedback out.
struct OperatorSlots {
  std::array<LatestValue<TrackerSample>, 2> tracker;  ///< [0] right, [1] left
  std::array<LatestValue<GloveSample>, 2> glove;
  LatestValue<HeadSample> head;                                ///< for a robot with a neck (none: never read)
  std::array<LatestValue<hand::FeedbackCommand>, 2> feedback;  ///< written by the control cycle
};

}  // namespace ulna
