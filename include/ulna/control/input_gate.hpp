// ulna — the control cycle's input gate: one set of verdicts, counts and staleness for every
// operator channel, the trackers, the gloves and the head (docs/hardening.md). What makes a
// sample of a channel valid is the channel's own (input_check.hpp: trackers and gloves;
// neck.hpp: the head); how a sample is judged, counted, confirmed after a jump and found
// stale is this file's, the same for all.
#pragma once

#include <cstdint>

namespace ulna::control {

/// One sample's verdict on any channel. kReanchored: the jump_confirm-th consistent sample after
/// a jump, accepted (counted as a jump too).
enum class InputVerdict : std::uint8_t { kAccepted, kReanchored, kInvalid, kOutside, kFrozen, kJump };
constexpr bool accepted(InputVerdict v) noexcept { return v == InputVerdict::kAccepted || v == InputVerdict::kReanchored; }

/// One channel's counts, both sides together, since the controller's reset.
struct InputCounts {
  long samples = 0;    ///< received (a new sample in the slot)
  long rejected = 0;   ///< invalid + outside + jumps (a re-anchoring sample among the jumps)
  long invalid = 0;    ///< not finite, not a rotation or a unit quaternion
  long outside = 0;    ///< outside the arm's workspace, a joint's range, or the head's gaze
  long jumps = 0;      ///< moved faster than an operator can
  long reanchors = 0;  ///< jumps confirmed by consistent samples (the track re-anchored)
  long frozen = 0;     ///< time stamps that did not advance: a stalled device (nothing new, not rejected)
  long dropouts = 0;   ///< episodes of the input going stale
  /// Counts a sample's verdict (received, and why it was rejected); returns it.
  InputVerdict count(InputVerdict v) noexcept {
    ++samples;
    switch (v) {
      case InputVerdict::kInvalid:
        ++invalid, ++rejected;
        break;
      case InputVerdict::kOutside:
        ++outside, ++rejected;
        break;
      case InputVerdict::kFrozen:
        ++frozen;
        break;
      case InputVerdict::kJump:
        ++jumps, ++rejected;
        break;
      case InputVerdict::kReanchored:
        ++jumps, ++rejected, ++reanchors;
        break;
      case InputVerdict::kAccepted:
        break;
    }
    return v;
  }
};

/// A jump's confirmation: a lone spike is rejected; a jump that `jump_confirm` consistent
/// samples confirm (the device really is there now) re-anchors the track, and the command
/// limits make the catch-up smooth.
struct JumpConfirm {
  int count = 0;  ///< consistent jumped samples so far (0: no jump pending)
  bool pending() const noexcept { return count > 0; }
  /// A sample jumped; `near_candidate`: it lies near the previous jumped one (a jump pending).
  /// True when it confirms the jump.
  bool confirmed(bool near_candidate, int jump_confirm) noexcept {
    count = near_candidate ? count + 1 : 1;
    return count >= jump_confirm;
  }
  void clear() noexcept { count = 0; }
};

/// A channel goes stale `after` [s] without an accepted sample, once it has had one (`have`;
/// `age` [s] since the last); the edge into stale is counted as a dropout. Returns the new
/// staleness, also kept in `stale`.
inline bool update_stale(bool& stale, bool have, double age, double after, InputCounts& c) noexcept {
  const bool now = have && age > after;
  if (now && !stale) ++c.dropouts;
  stale = now;
  return now;
}

}  // namespace ulna::control
