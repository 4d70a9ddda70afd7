// ulna — one writer per command and state topic (docs/distributed.md, "One writer per
// topic"): which writers a reader took samples from, and whether two were active at once.
//
// A second controller on a command topic, or a second robot on a state topic, is never a
// valid configuration: their samples interleave and the receiver acts on both. DDS matches
// them silently (Fast DDS and Cyclone alike), so every reader of such a topic keeps a
// WriterWatch: a writer is active while its last sample is less than `window` old, and a
// sample taken while another writer is active is a conflict. A restarted node is not one: its
// old writer sends nothing any more, so it is no longer active when the new one starts.
//
// Plain code: writers by their 16-byte DDS GUID, the caller's clock, fixed storage (kSlots),
// no allocation; what a reader's take calls in its receive path.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace ulna::dds {

class WriterWatch {
 public:
  using Key = std::array<std::uint8_t, 16>;  ///< a writer's GUID (prefix 12 + entity 4 bytes)
  static constexpr int kSlots = 8;           ///< writers remembered; the oldest is forgotten

  explicit WriterWatch(double window_s = 0.1) noexcept : window_(window_s) {}
  void set_window(double window_s) noexcept { window_ = window_s; }
  /// This node's own writer on the topic (a watch of the topic it writes): its samples are
  /// never a conflict, and as it writes all along, any other writer's sample is one.
  void ignore(const Key& key) noexcept {
    own_ = key;
    have_own_ = true;
  }

  /// A sample from `key` at time `t_s` [s]; true when another writer was active then.
  bool observe(const Key& key, double t_s) noexcept;
  /// Writers whose last sample is less than the window old at `t_s`.
  int active(double t_s) const noexcept;

  std::uint64_t conflicts() const noexcept { return conflicts_; }     ///< samples taken while another writer was active
  int writers_seen() const noexcept { return seen_; }                 ///< distinct writers (own excluded)
  double first_conflict() const noexcept { return first_conflict_; }  ///< [s]; -1: none
  double window() const noexcept { return window_; }

 private:
  struct Slot {
    Key key{};
    double last = -1e300;
    bool used = false;
  };
  double window_;
  std::array<Slot, kSlots> slots_{};
  Key own_{};
  bool have_own_ = false;
  int seen_ = 0;
  std::uint64_t conflicts_ = 0;
  double first_conflict_ = -1.0;
};

/// The alarm's words for a watch that saw a conflict on `topic`: what was seen and what it
/// means (`who`: "controllers", "robots").
inline std::string conflict_text(const WriterWatch& w, const std::string& topic, const char* who) {
  return std::to_string(w.writers_seen()) + " writers on " + topic + " at once (two " + who +
         " on one DDS domain?): one writer per topic, the arms stop";
}

inline bool WriterWatch::observe(const Key& key, double t_s) noexcept {
  if (have_own_ && key == own_) return false;
  bool other_active = have_own_;
  Slot* mine = nullptr;
  Slot* oldest = &slots_[0];
  for (Slot& s : slots_) {
    if (s.used && s.key == key) {
      mine = &s;
    } else if (s.used && t_s - s.last < window_) {
      other_active = true;
    }
    if (!s.used || (oldest->used && s.last < oldest->last)) oldest = &s;
  }
  if (mine == nullptr) {
    mine = oldest;
    *mine = Slot{key, t_s, true};
    ++seen_;
  }
  mine->last = t_s > mine->last ? t_s : mine->last;
  if (other_active) {
    if (conflicts_ == 0) first_conflict_ = t_s;
    ++conflicts_;
  }
  return other_active;
}

inline int WriterWatch::active(double t_s) const noexcept {
  int n = 0;
  for (const Slot& s : slots_) n += s.used && t_s - s.last < window_ ? 1 : 0;
  return n;
}

}  // namespace ulna::dds
