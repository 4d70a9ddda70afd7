// ulna — what the operator unit (02) sends: per arm, a forearm tracker pose and a glove.
#pragma once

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

/// One forearm tracker sample, in the shoulder frame of its arm (SPEC §3) [s, m].
struct TrackerSample {
  double t = 0.0;   ///< time stamp of the measurement [s]
  Pose X_ST;        ///< tracker pose; may hold NaN (a broken sample) — it is validated
};

/// One glove sample [s, rad]: the wrist bend and the hand's joint angles (already mapped to
/// the robot hand joints; the glove's raw sensor layout and its mapping are the hand
/// module's).
struct GloveSample {
  double t = 0.0;
  double wrist_pitch = 0.0;                 ///< q6 [rad]
  double wrist_yaw = 0.0;                   ///< radial (+) / ulnar deviation [rad]
  std::array<double, kHandJoints> hand{};   ///< kHandJoints order [rad]
};

/// A single-slot, lock-free "latest value" buffer between one writer (an I/O thread) and
/// one reader (the control cycle): a sequence lock. write() and read() never block and
/// never allocate; read() returns false only when nothing was ever written.
template <class T>
class LatestValue {
 public:
  void write(const T& v) noexcept {
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_release);  // odd: writing
    std::atomic_thread_fence(std::memory_order_release);
    value_ = v;
    std::atomic_thread_fence(std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);  // even: stable
  }

  /// Copies the latest value into `out`; `version` gets a number that changes with every
  /// write (so a reader can tell a new sample from the one it already has).
  bool read(T& out, std::uint64_t& version) const noexcept {
    for (;;) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
      if (s1 == 0) return false;
      if (s1 & 1u) continue;
      std::atomic_thread_fence(std::memory_order_acquire);
      out = value_;
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s1) {
        version = s1;
        return true;
      }
    }
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  T value_{};
};

/// The operator unit's slots: one tracker and one glove per arm in, force feedback out.
struct OperatorSlots {
  std::array<LatestValue<TrackerSample>, 2> tracker;  ///< [0] right, [1] left
  std::array<LatestValue<GloveSample>, 2> glove;
  std::array<LatestValue<hand::FeedbackCommand>, 2> feedback;  ///< written by the control cycle
};

}  // namespace ulna
