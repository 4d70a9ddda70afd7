// ulna — the headset as a live operator source for a run (docs/xr.md): the viewer's I/O thread
// hands each XR message from a control session (/ws?token=...) to on_message(); the control
// loop takes the tracker samples it made with due(), without locks or allocation.
//
//   I/O thread: parse (bounded) → one control session holds control (docs/xr.md, "One operator
//   at a time": the first that sends; others refused, counted and named in the state, until the
//   holder releases it, closes, or is silent for kTakeoverAfter) → the buttons: "calibrate"
//   (the pose checked first; a second press within kConfirmWindow re-calibrates), "clutch"
//   (each press disengages or engages; disengaged, the last samples are repeated, so the arms
//   hold; engaging re-anchors the mapping), "stop" (no tracker samples until engaged again;
//   held kEndHold, the session's end) → each controller's grip pose (or, with none, the tracked hand's wrist)
//   retargeted onto the robot's arm; each tracked hand's joint angles through the glove mapper
//   (the "webxr-hand" layout, calibrated or not, onto the robot's hand), and the headset's
//   orientation in the torso reference (a robot's neck aims its head by it) → a bounded
//   single-producer single-consumer queue (full: counted, dropped)
//   control loop: due(t) pops every sample, stamped t (received now, on the run's clock); the
//   controller validates them as any tracker's, glove's or head's (finite, range, rate; stale:
//   hold, then stop).
#pragma once

#include <algorithm>
#include <nlohmann/json.hpp>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "io/xr_input.hpp"
#include "ulna/hand/glove.hpp"
#include "ulna/operator_input.hpp"

namespace ulna::teleop {

/// An XR input-to-command latency [ms] a report may carry: finite, non-negative and at most a
/// minute; a page time stamp further from this machine's clock is another clock's (docs/xr.md).
inline bool is_xr_latency_ms(double ms) noexcept { return std::isfinite(ms) && ms >= 0.0 && ms <= 60e3; }

/// A due() callback that does nothing (the hand-pose records of a run that does not record them).
struct IgnoreHandPoses {
  void operator()(int, std::string_view, const std::array<double, hand::kHumanJoints>&) const noexcept {}
};

class XrSource {
 public:
  /// `glove`: a tracked hand's angles (the "webxr-hand" layout's raw values) onto the robot's hand.
  XrSource(io::XrOperatorOptions options, std::array<ArmParams, 2> robot_arms, hand::GloveMapper glove)
      : op_(std::move(options), robot_arms), glove_(std::move(glove)) {
    if (glove_.layout().sensors.size() != static_cast<std::size_t>(hand::kHumanJoints)) {
      throw std::invalid_argument("the headset's hands need a glove layout of the 22 hand joint angles (webxr-hand), not " +
                                  glove_.layout().name);
    }
    for (const auto& p : glove_.layout().poses) pose_names_.push_back(p.first);
  }

  /// Records the tracked hands' raw values while the page labels a frame with the glove
  /// calibration pose it asks for ("hand_pose": one of the layout's poses; docs/xr.md), for
  /// due()'s hand-pose callback: `ulna run --xr --record-hands FILE`. Before any message.
  void record_hand_poses(bool on) noexcept { record_poses_ = on; }
  bool recording_hand_poses() const noexcept { return record_poses_; }
  /// The poses the page asks for, in order (the layout's).
  const std::vector<std::string>& hand_pose_names() const noexcept { return pose_names_; }

  /// How long the session holding control may be silent before another page with the token
  /// may take it; a re-calibration's second press within kConfirmWindow of the first; the stop
  /// held kEndHold ends the session (docs/xr.md) [s].
  static constexpr double kTakeoverAfter = 5.0, kConfirmWindow = 3.0, kEndHold = 2.0;

  /// One text message of a WebSocket session (the viewer's I/O thread; either of two).
  void on_message(std::uint64_t session, bool control, std::string_view text) {
    const auto now = std::chrono::steady_clock::now();
    if (!control) {
      ++read_only_;  // a viewer without the token: never input
      return;
    }
    std::lock_guard<std::mutex> lock(io_);  // the I/O threads among themselves; never the loop
    std::string error;
    const auto f = io::parse_xr_frame(text, &error);
    if (!may_hold(session, now)) {  // another page holds control: refused, and named in the state
      ++other_sessions_;
      refused_page_ = f ? f->page : std::string();
      refused_at_ = epoch_now();
      return;
    }
    if (!f) {
      ++rejected_;
      last_error_ = error;
      return;
    }
    // the page's time must advance within its session (a new owner brings its own clock): a
    // frame at or before the last is rejected, as every source's sample whose time does not
    // advance, and never gives a latency
    if (session == owner_ && !(f->t_page > last_t_page_)) {
      ++rejected_;
      ++not_advancing_;
      last_error_ = "\"t\" = " + std::to_string(f->t_page) +
                    " s does not advance (the last frame's: " + std::to_string(last_t_page_) + " s)";
      return;
    }
    if (f->cmd == io::XrCommand::kRelease && session != owner_) return;  // nothing of its own to release
    last_t_page_ = f->t_page;
    if (session != owner_) take_control(session, f->page, now);
    owner_seen_ = now;
    if (f->cmd != io::XrCommand::kNone) {
      on_command(f->cmd);
      return;
    }
    ++frames_;
    buttons(*f);
    deliver(*f, now);
  }

  /// How long a silent holder keeps control (kTakeoverAfter unless set; before any message) [s].
  void set_takeover_after(double seconds) noexcept { takeover_after_ = seconds; }

  /// A control session closed (the viewer's I/O thread): the control it held is free.
  void on_closed(std::uint64_t session) {
    std::lock_guard<std::mutex> lock(io_);
    if (session != owner_ || owner_ == 0) return;
    owner_ = 0;
    engaged_ = false;
    ++releases_;
  }

  /// The control loop: every sample waiting, stamped `t` [s] (the run's clock), in order;
  /// `tracker(side, sample, received, t_page)`, `glove(side, sample)`, `head(sample)`,
  /// `hand_pose(side, pose, raw)` (record_hand_poses: a hand's raw values in a labelled frame).
  template <class Tracker, class Glove, class Head, class HandPose = IgnoreHandPoses>
  void due(double t, Tracker&& tracker, Glove&& glove, Head&& head, HandPose&& hand_pose = HandPose{}) noexcept {
    std::size_t tail = tail_.load(std::memory_order_relaxed);
    while (tail != head_.load(std::memory_order_acquire)) {
      Item item = ring_[tail % ring_.size()];
      tail_.store(++tail, std::memory_order_release);
      switch (item.kind) {
        case Kind::kGlove:
          item.glove.t = t;
          glove(item.side, item.glove);
          break;
        case Kind::kTracker:
          item.sample.t = t;
          tracker(item.side, item.sample, item.received, item.t_page);
          break;
        case Kind::kHead:
          item.head.t = t;
          head(item.head);
          break;
        case Kind::kHandPose:
          hand_pose(item.side, std::string_view(pose_names_[static_cast<std::size_t>(item.pose)]), item.raw);
          break;
      }
    }
  }

  bool calibrated() const noexcept { return calibrated_; }
  long frames() const noexcept { return frames_; }
  long rejected() const noexcept { return rejected_; }
  /// ... of them, frames whose "t" did not advance past the session's last.
  long not_advancing() const noexcept { return not_advancing_; }
  long dropped() const noexcept { return dropped_; }
  long read_only_messages() const noexcept { return read_only_; }
  long other_sessions() const noexcept { return other_sessions_; }
  long calibrations() const noexcept { return calibrations_; }
  /// Calibration presses refused (the pose check, a side missing, a look not level).
  long calibration_refusals() const noexcept { return calibration_refusals_; }
  /// Control taken from a silent holder, and given up (released or closed).
  long takeovers() const noexcept { return takeovers_; }
  long releases() const noexcept { return releases_; }
  /// Stop presses, clutch presses (both: the control holder's).
  long stops() const noexcept { return stops_; }
  long clutch_presses() const noexcept { return clutch_presses_; }
  /// The operator ended the session (the stop held kEndHold, or the page's "end session").
  bool end_requested() const noexcept { return end_requested_.load(); }
  /// Whether the arms follow the operator (calibrated, engaged, not stopped).
  bool engaged() const noexcept { return engaged_.load(); }
  /// Frames with a side's hand tracked (its glove samples), and the arm samples a hand alone drove.
  long hand_frames(int side) const noexcept { return hand_frames_[static_cast<std::size_t>(side)]; }
  long hand_arm_samples(int side) const noexcept { return hand_arm_samples_[static_cast<std::size_t>(side)]; }
  /// Frames whose head orientation was delivered (from calibration on).
  long head_frames() const noexcept { return head_frames_; }
  /// Hands recorded in a labelled frame (record_hand_poses), and frames labelled with a pose the
  /// layout does not have.
  long hand_pose_samples() const noexcept { return hand_pose_samples_; }
  long hand_pose_unknown() const noexcept { return hand_pose_unknown_; }
  const hand::GloveLayout& glove_layout() const noexcept { return glove_.layout(); }
  /// The last parse or calibration error ("" none): not from the control loop (a lock).
  std::string last_error() const {
    std::lock_guard<std::mutex> lock(io_);
    return last_error_;
  }
  /// The calibration (after calibrated()): not from the control loop.
  op::OperatorModel model() const {
    std::lock_guard<std::mutex> lock(io_);
    return op_.model();
  }

  /// The headset's part of the viewer's state (docs/xr.md, "The state"): the calibration and
  /// what it took or why it was refused, who holds control and since when, the clutch and the
  /// stop, the buttons. Takes the I/O threads' lock: for the viewer's publishing (outside the
  /// cycle's timing), never inside a control cycle.
  nlohmann::json status() const {
    using nlohmann::json;
    std::lock_guard<std::mutex> lock(io_);
    const double now = epoch_now();
    json cal{{"calibrated", calibrated_.load()},
             {"refused", refusal_.empty() ? json(nullptr) : json(refusal_)},
             {"refusals", calibration_refusals_.load()},
             {"confirm", confirm_since_ >= 0 && last_t_page_ - confirm_since_ <= kConfirmWindow},
             {"confirm_within_s", kConfirmWindow}};
    if (calibrated_) {
      const auto& pts = op_.calibration_points();
      json arms = json::object();
      for (int s = 0; s < 2; ++s) {
        json a = json::object();
        const char* names[3] = {"shoulder", "elbow", "tracker"};
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector3d& p = pts.shoulder_elbow_tracker[static_cast<std::size_t>(s)][static_cast<std::size_t>(k)];
          a[names[k]] = {p.x(), p.y(), p.z()};
        }
        arms[s == 0 ? "right" : "left"] = a;
      }
      cal["arms_xr"] = arms;  // in the page's reference space, to overlay
      cal["t_page"] = pts.t_page;
    }
    json holder =
        owner_ == 0 ? json(nullptr) : json{{"page", owner_page_}, {"since", owner_since_}, {"held_s", now - owner_since_}};
    json refused =
        refused_at_ < 0 ? json(nullptr) : json{{"page", refused_page_}, {"at", refused_at_}, {"ago_s", now - refused_at_}};
    return {{"calibration", cal},
            {"control",
             {{"holder", holder},
              {"refused", refused},
              {"refused_messages", other_sessions_.load()},
              {"takeover_after_s", takeover_after_}}},
            {"clutch",
             {{"engaged", engaged_.load()}, {"stopped", stopped_}, {"end_hold_s", kEndHold}, {"ending", end_requested_.load()}}},
            {"buttons",
             {{"calibrate", "A or X"}, {"clutch", "B or Y"}, {"stop", "a thumbstick pressed (held 2 s: end the session)"}}}};
  }

 private:
  enum class Kind : std::uint8_t { kTracker, kGlove, kHead, kHandPose };
  struct Item {
    int side = 0;
    Kind kind = Kind::kTracker;
    TrackerSample sample;
    GloveSample glove;
    HeadSample head;
    std::array<double, hand::kHumanJoints> raw{};  ///< kHandPose: the webxr-hand raw values
    int pose = -1;                                 ///< ... and the pose (pose_names_)
    std::chrono::steady_clock::time_point received;
    double t_page = 0.0;
  };
  static double epoch_now() noexcept {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  }
  /// Whether `session` may hold control now: it does, none does, or the holder is silent (io_ held).
  bool may_hold(std::uint64_t session, std::chrono::steady_clock::time_point now) const noexcept {
    return session == owner_ || owner_ == 0 || now - owner_seen_ >= std::chrono::duration<double>(takeover_after_);
  }
  /// `session` holds control from now; a page taking over finds the arms disengaged (io_ held).
  void take_control(std::uint64_t session, const std::string& page, std::chrono::steady_clock::time_point now) {
    if (owner_ != 0) ++takeovers_;
    engaged_ = false;  // a page taking control: the arms hold until it calibrates or engages (B/Y)
    owner_ = session;
    owner_page_ = page;
    owner_since_ = epoch_now();
    owner_seen_ = now;
    calibrating_ = clutch_down_ = stop_down_ = false;
    stop_since_ = confirm_since_ = -1.0;  // the presses were the other page's (and on its clock)
  }
  void on_command(io::XrCommand c) {
    if (c == io::XrCommand::kEndSession) {
      end_requested_ = true;
      return;
    }
    owner_ = 0;  // kRelease: control is free, the arms hold, then stop
    engaged_ = false;
    ++releases_;
  }
  /// The buttons' presses (each on its press, not while held; io_ held).
  void buttons(const io::XrFrame& f) {
    if (f.calibrate && !calibrating_) calibrate_pressed(f);
    calibrating_ = f.calibrate;   // one calibration per press
    if (f.stop && !stop_down_) {  // a stop: no tracker samples (hold, then the safe stop) until engaged again
      ++stops_;
      stopped_ = true;
      engaged_ = false;
      stop_since_ = f.t_page;
    }
    if (f.stop && stop_since_ >= 0 && f.t_page - stop_since_ >= kEndHold) end_requested_ = true;
    if (!f.stop) stop_since_ = -1.0;
    stop_down_ = f.stop;
    if (f.clutch && !clutch_down_ && op_.calibrated()) {
      ++clutch_presses_;
      if (engaged_) {
        engaged_ = false;  // the arms hold the last samples
      } else {
        op_.reanchor(f, held_X_CT_, have_held_);  // no jump to where the hand went meanwhile
        engaged_ = true;
        stopped_ = false;
      }
    }
    clutch_down_ = f.clutch;
  }
  void calibrate_pressed(const io::XrFrame& f) {
    // once calibrated, a press asks to confirm: a second one within kConfirmWindow re-calibrates
    if (op_.calibrated() && !(confirm_since_ >= 0 && f.t_page - confirm_since_ <= kConfirmWindow)) {
      confirm_since_ = f.t_page;
      return;
    }
    confirm_since_ = -1.0;
    std::string why;
    if (op_.calibrate(f, &why)) {
      ++calibrations_;
      calibrated_ = true;
      engaged_ = true;
      stopped_ = false;
      have_held_ = {false, false};
      refusal_.clear();
      last_error_.clear();
    } else {
      ++calibration_refusals_;
      refusal_ = why;
      last_error_ = "calibration: " + why;
    }
  }
  /// A frame's samples into the queue: engaged, the operator's; disengaged, the held ones (io_ held).
  void deliver(const io::XrFrame& f, std::chrono::steady_clock::time_point now);

  mutable std::mutex io_;
  io::XrOperator op_;
  hand::GloveMapper glove_;  // its scratch is the I/O thread's (under io_)
  std::uint64_t owner_ = 0;
  double last_t_page_ = 0.0;  ///< the owner's last frame's "t" [s, the page's clock]
  std::chrono::steady_clock::time_point owner_seen_{};
  std::string owner_page_, refused_page_;                               ///< the pages' names for themselves ("" none)
  double owner_since_ = 0.0, refused_at_ = -1.0;                        ///< when control was taken, last refused [s, epoch]
  bool calibrating_ = false, clutch_down_ = false, stop_down_ = false;  ///< the buttons in the last frame
  bool stopped_ = false;
  double takeover_after_ = kTakeoverAfter;           ///< [s]
  double confirm_since_ = -1.0, stop_since_ = -1.0;  ///< a re-calibration's first press, the stop's press [s, the page's clock]
  std::string refusal_;                              ///< why the last calibration press was refused ("" it was not)
  std::array<Pose, 2> held_X_CT_{};                  ///< the last tracker poses delivered, in C (the clutch's anchor)
  std::array<TrackerSample, 2> held_sample_{};
  std::array<GloveSample, 2> held_glove_{};
  std::array<bool, 2> have_held_{false, false}, have_held_glove_{false, false};
  std::string last_error_;
  std::array<Item, 256> ring_{};  // 256 samples: 0.56 s of both arms, both hands and the head at 90 Hz (taken every cycle)
  std::atomic<std::size_t> head_{0}, tail_{0};
  std::atomic<bool> calibrated_{false}, engaged_{false}, end_requested_{false};
  std::atomic<long> frames_{0}, rejected_{0}, dropped_{0}, read_only_{0}, other_sessions_{0}, calibrations_{0}, head_frames_{0};
  std::atomic<long> hand_pose_samples_{0}, hand_pose_unknown_{0}, not_advancing_{0};
  std::atomic<long> calibration_refusals_{0}, takeovers_{0}, releases_{0}, stops_{0}, clutch_presses_{0};
  std::vector<std::string> pose_names_;  // fixed at construction
  bool record_poses_ = false;
  std::array<std::atomic<long>, 2> hand_frames_{}, hand_arm_samples_{};
};

inline void XrSource::deliver(const io::XrFrame& f, std::chrono::steady_clock::time_point now) {
  const io::XrInputs in = op_.read(f, 0.0);
  int pose = -1;  // the calibration pose this frame is labelled with, when recording them
  if (record_poses_ && !f.hand_pose.empty()) {
    const auto it = std::find(pose_names_.begin(), pose_names_.end(), f.hand_pose);
    if (it == pose_names_.end()) {
      ++hand_pose_unknown_;
      last_error_ = "\"hand_pose\": " + f.hand_pose + " is not one of the " + glove_.layout().name + " layout's poses";
    } else {
      pose = static_cast<int>(it - pose_names_.begin());
    }
  }
  auto push = [&](int side, Kind kind) -> Item* {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) >= ring_.size()) {
      ++dropped_;
      return nullptr;
    }
    Item& item = ring_[h % ring_.size()];
    item.side = side;
    item.kind = kind;
    item.received = now;
    item.t_page = f.t_page;
    return &item;
  };
  auto commit = [&] { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); };
  const bool engaged = engaged_.load();
  if (in.have_head && engaged) {  // disengaged or stopped, the neck holds too
    ++head_frames_;
    if (Item* item = push(0, Kind::kHead)) {
      item->head = in.head;
      commit();
    }
  }
  for (int side = 0; side < 2; ++side) {
    const auto s = static_cast<std::size_t>(side);
    if (pose >= 0 && op_.calibrated() && in.have_hand[s]) {
      ++hand_pose_samples_;
      if (Item* item = push(side, Kind::kHandPose)) {
        item->raw = in.hand[s];
        item->pose = pose;
        commit();
      }
    }
    if (in.have_tracker[s] && engaged) {
      if (in.source[s] == io::XrArmSource::kHand) ++hand_arm_samples_[s];
      held_sample_[s] = in.tracker[s];
      held_X_CT_[s] = in.X_CT[s];
      have_held_[s] = true;
    }
    // disengaged: the held sample again (the arm holds where it is); stopped: none
    if (have_held_[s] && (engaged ? in.have_tracker[s] : !stopped_)) {
      if (Item* item = push(side, Kind::kTracker)) {
        item->sample = held_sample_[s];
        commit();
      }
    }
    // the hands as gloves once calibrated, as the arms: nothing moves before (and the pinch
    // that calibrates with hands alone does not close the robot's hand); disengaged or
    // stopped, the hand holds its grip
    if (op_.calibrated() && in.have_hand[s] && engaged) {
      ++hand_frames_[s];
      held_glove_[s] = glove_.map(0.0, in.hand[s], side == 1);
      have_held_glove_[s] = true;
    }
    if (have_held_glove_[s] && (!engaged || in.have_hand[s])) {
      if (Item* item = push(side, Kind::kGlove)) {
        item->glove = held_glove_[s];
        commit();
      }
    }
  }
}

}  // namespace ulna::teleop
