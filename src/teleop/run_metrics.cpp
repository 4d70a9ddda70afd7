#include "teleop/run_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <limits>
#include <string>

#include "ulna/robot_poses.hpp"

namespace ulna::teleop {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Nullable<double> finite_or_null(double v) { return std::isfinite(v) ? Nullable<double>(v) : Nullable<double>(); }
}  // namespace

Percentiles percentiles(const std::vector<double>& v) {
  return {finite_or_null(quantile(v, 0.5)), finite_or_null(quantile(v, 0.99)), finite_or_null(quantile(v, 1.0))};
}

Percentiles percentiles(const LogHistogram& h) {
  return {finite_or_null(h.quantile(0.5)), finite_or_null(h.quantile(0.99)), finite_or_null(h.max())};
}

void RunMetrics::Series::halve() {
  // neighbouring windows merged: the later time, the worst values (the largest cycle time, the
  // smallest scale and distances) and the RMS of the two errors
  const std::size_t n = size() / 2;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = 2 * i, b = 2 * i + 1;
    t[i] = t[b];
    joint_error[i] = std::sqrt(0.5 * (joint_error[a] * joint_error[a] + joint_error[b] * joint_error[b]));
    cycle[i] = std::max(cycle[a], cycle[b]);
    scale_right[i] = std::min(scale_right[a], scale_right[b]);
    scale_left[i] = std::min(scale_left[a], scale_left[b]);
    for (auto& m : min) m[i] = std::min(m[a], m[b]);
  }
  for (auto* v : {&t, &joint_error, &cycle, &scale_right, &scale_left}) v->resize(n);
  for (auto& m : min) m.resize(n);
}

double RunMetrics::Rms::value() const { return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0; }

RunMetrics::RunMetrics(const geometry::GeometryModel& geometry, std::vector<double> config0, const control::ControlSetup& setup,
                       std::size_t max_series_points)
    : geo_(geometry),
      arms_(setup.arms),
      chains_(setup.chains),
      seed_maps_(setup.seed_maps),
      robot_to_config_(setup.robot_to_config),
      config_(std::move(config0)),
      geo_actual_(geometry::make_data(geometry)),
      max_series_points_(std::max<std::size_t>(2, max_series_points)) {
  const int none = static_cast<int>(setup.joint_info.size());  // a joint the arm lacks (ControlSetup)
  for (int s = 0; s < 2; ++s) {
    for (int k = 0; k < kArmDof; ++k) arm_index_[s][k] = setup.joints[s][k] < none ? setup.joints[s][k] : -1;
  }
  min_dist_.fill(kInf);
  window_min_.fill(kInf);
  // allocated up front: add() runs on the loop's thread every cycle (src/teleop/loop.hpp)
  for (auto* v : {&series_.t, &series_.joint_error, &series_.cycle, &series_.scale_right, &series_.scale_left}) {
    v->reserve(max_series_points_);
  }
  for (auto& m : series_.min) m.reserve(max_series_points_);
  if (setup.neck.chain.n > 0) neck_rows_.reserve(kMaxNeckRows);
}

void RunMetrics::operator_sample(int side, const TrackerSample& sample) {
  if (!sample.X_ST.p.allFinite()) return;
  operator_wrist_S_[side] = sample.X_ST.p;
  have_wrist_[side] = true;
}

void RunMetrics::add(const CycleObservation& obs, const control::Controller& ctl) {
  t_ = obs.t;
  cycle_us_.add(obs.cycle_us);
  self_contact_steps_ += obs.self_contact_steps;
  table_contact_steps_ += obs.table_contact_steps;
  const auto q = obs.q;
  geometry::write_robot_joints(robot_to_config_, q, config_);
  geometry::forward_kinematics(geo_, geo_actual_, config_);
  geometry::check_interference(geo_, geo_actual_, geometry::InterferenceOptions{0.0});
  for (int c = 0; c < geometry::kCategories; ++c) min_dist_[c] = std::min(min_dist_[c], geo_actual_.min_distance[c]);
  const auto targets = ctl.targets();
  const auto commands = ctl.commands();
  const control::NeckSetup& neck = ctl.neck();
  if (neck.chain.n > 0 && ctl.neck_following()) {  // the head's target against the measured neck
    for (int k = 0; k < neck.chain.n; ++k) neck_rms_.add(q[neck.joints[k]] - targets[neck.joints[k]]);
    if (neck_cycle_++ % 100 == 0 && neck_rows_.size() < kMaxNeckRows) {
      auto& row = neck_rows_.emplace_back();
      row.fill(0.0);
      row[0] = obs.t;
      for (int k = 0; k < neck.chain.n; ++k) {
        row[1 + k] = targets[neck.joints[k]];
        row[1 + control::kMaxNeckJoints + k] = q[neck.joints[k]];
      }
    }
  }
  const bool free = ctl.avoidance_scale(0) >= 1.0 && ctl.avoidance_scale(1) >= 1.0;
  double e2 = 0;
  int ne = 0;
  for (int s = 0; s < 2; ++s) {
    if (ctl.mode(s) != control::SideMode::kTracking) continue;
    ArmAngles qa{};
    for (int kj = 0; kj < kArmDof; ++kj) {
      const int i = arm_index_[s][kj];
      if (i < 0) continue;
      const double e = q[i] - targets[i];
      joint_rms_.add(e);
      command_rms_.add(q[i] - commands[i]);
      if (free) joint_rms_free_.add(e);
      e2 += e * e;
      ++ne;
      qa[kj] = q[i];
    }
    if (have_wrist_[s] && chains_[s]) {
      ChainAngles qc = zero_configuration(*chains_[s]);
      for (int k = 0; k < kTrackedDof; ++k) {
        if (seed_maps_[s].slot[k] >= 0) qc[seed_maps_[s].slot[k]] = qa[k];
      }
      wrist_rms_.add((seed_wrist(*chains_[s], seed_maps_[s], qc) - operator_wrist_S_[s]).norm());
    } else if (have_wrist_[s]) {
      wrist_rms_.add((tracker_pose(arms_[s], qa).p - operator_wrist_S_[s]).norm());
    }
    window_scale_[s] = std::min(window_scale_[s], ctl.avoidance_scale(s));
  }
  for (int s = 0; s < 2; ++s) {
    for (int f = 0; f < hand::kFingers; ++f) feedback_max_[s][f] = std::max(feedback_max_[s][f], ctl.feedback(s).force[f]);
  }
  // time series for plots (ulna report --html): every window_cycles_ cycles (50 Hz at 1 kHz)
  window_err2_ += e2;
  window_err_n_ += ne;
  window_cycle_ = std::max(window_cycle_, obs.cycle_us);
  for (int c = 0; c < geometry::kCategories; ++c) window_min_[c] = std::min(window_min_[c], geo_actual_.min_distance[c]);
  if (++window_n_ == window_cycles_) {
    if (series_.size() >= max_series_points_) {  // a long run: half as many points, windows twice as long
      series_.halve();
      window_cycles_ *= 2;
    }
    series_.t.push_back(obs.t);
    series_.joint_error.push_back(window_err_n_ ? std::sqrt(window_err2_ / static_cast<double>(window_err_n_)) : 0.0);
    series_.cycle.push_back(window_cycle_);
    series_.scale_right.push_back(window_scale_[0]);
    series_.scale_left.push_back(window_scale_[1]);
    for (int c = 0; c < geometry::kCategories; ++c) series_.min[c].push_back(window_min_[c]);
    window_err2_ = window_cycle_ = 0;
    window_n_ = window_err_n_ = 0;
    window_scale_ = {1, 1};
    window_min_.fill(kInf);
  }
}

namespace {
/// The scheduled law per unit inertia, as run (lowered where the motors' gains are capped).
LawReport law_report(const control::Controller& ctl) {
  return {std::sqrt(ctl.scheduled_kp()) / (2.0 * std::numbers::pi), ctl.scheduled_kd() / (2.0 * std::sqrt(ctl.scheduled_kp()))};
}

/// The operator input's counters: samples taken and rejected, and why.
InputReport input_report(const control::ControlCounters& c) {
  InputReport in;
  in.samples = c.tracker.samples, in.rejected = c.tracker.rejected, in.invalid = c.tracker.invalid;
  in.outside_workspace = c.tracker.outside, in.jumps = c.tracker.jumps, in.reanchors = c.tracker.reanchors;
  in.frozen = c.tracker.frozen, in.stale_holds = c.stale_holds;
  in.glove_rejected = c.glove.rejected, in.glove_invalid = c.glove.invalid, in.glove_outside = c.glove.outside;
  in.glove_jumps = c.glove.jumps, in.glove_frozen = c.glove.frozen, in.glove_dropouts = c.glove.dropouts;
  in.robot_state_invalid = c.state_invalid;
  return in;
}
}  // namespace

NeckReport RunMetrics::neck_report(const control::Controller& ctl, const control::NeckSetup& neck) const {
  const auto& c = ctl.counters();
  NeckReport n;
  n.joints.emplace();
  for (int k = 0; k < neck.chain.n; ++k) n.joints->push_back(ctl.joint_name(neck.joints[k]));
  n.t_target_actual.emplace();
  for (const auto& r : neck_rows_) {
    std::vector<double> target, actual;
    for (int k = 0; k < neck.chain.n; ++k) {
      target.push_back(r[1 + k]);
      actual.push_back(r[1 + control::kMaxNeckJoints + k]);
    }
    n.t_target_actual->emplace_back(r[0], std::move(target), std::move(actual));
  }
  n.head_samples = c.head.samples, n.head_rejected = c.head.rejected, n.head_invalid = c.head.invalid;
  n.head_outside = c.head.outside, n.head_jumps = c.head.jumps, n.head_frozen = c.head.frozen;
  n.head_dropouts = c.head.dropouts, n.following_at_end = ctl.neck_following(), n.residual_rad = ctl.neck_residual();
  n.rms_rad = neck_rms_.n ? Nullable<double>(neck_rms_.value()) : Nullable<double>();
  return n;
}

SeriesReport RunMetrics::series_report() const {
  SeriesReport r{series_.t, series_.joint_error, series_.cycle, series_.scale_right, series_.scale_left, {}, {}, {}, {}};
  std::optional<std::vector<Nullable<double>>>* mins[geometry::kCategories] = {&r.min_arm_arm, &r.min_arm_hand, &r.min_hand_hand,
                                                                               &r.min_body};
  for (int c = 0; c < geometry::kCategories; ++c) {
    mins[c]->emplace();
    for (double d : series_.min[c]) (*mins[c])->push_back(finite_or_null(d));
  }
  return r;
}

void RunMetrics::report(const control::Controller& ctl, RunReport& r) const {
  const auto& c = ctl.counters();
  const auto& cfg = ctl.config();
  r.gains = cfg.torque.gains == control::Gains::kScheduled ? "scheduled" : "fixed";
  r.avoidance_enabled = cfg.avoidance.enabled;
  r.law = law_report(ctl);
  r.duration_s = t_, r.cycles = c.cycles, r.cycle_us = percentiles(cycle_us_);
  r.tracking = {joint_rms_.value(), joint_rms_free_.value(), command_rms_.value(), wrist_rms_.value()};
  r.self_contacts = self_contact_steps_, r.table_contacts = table_contact_steps_;
  r.min_distance = {finite_or_null(min_dist_[0]), finite_or_null(min_dist_[1]), finite_or_null(min_dist_[2]),
                    finite_or_null(min_dist_[3])};
  static_assert(geometry::kCategories == 4, "the report's min_distance: arm_arm, arm_hand, hand_hand, body");
  r.avoidance = {c.avoidance_stops, c.slowed_cycles, c.stopped_cycles};
  r.input = input_report(c);
  r.safe_stops = c.safe_stops, r.interlocks = c.interlocks, r.nan_commands = c.nan_commands;
  r.command_faults = c.command_faults;
  r.max_command_step = {c.max_step_rad, c.max_step_nm};
  r.modes_at_end = {std::string(to_string(ctl.mode(0))), std::string(to_string(ctl.mode(1)))};
  if (const control::NeckSetup& neck = ctl.neck(); neck.chain.n > 0) r.neck = neck_report(ctl, neck);
  r.series = series_report();
  r.thresholds = {cfg.avoidance.d_stop, cfg.avoidance.d_slow};
  FingersReport f[2];
  for (int s = 0; s < 2; ++s) {
    f[s] = {feedback_max_[s][0], feedback_max_[s][1], feedback_max_[s][2], feedback_max_[s][3], feedback_max_[s][4]};
  }
  static_assert(hand::kFingers == 5, "the report's feedback: thumb, index, middle, ring, little");
  r.feedback = {f[0], f[1]};
}

StopMeter::StopMeter(const control::ControlSetup& setup, double period)
    : q_cmd_prev_(setup.joint_info.size(), 0.0), period_(period) {
  const int none = static_cast<int>(setup.joint_info.size());  // a joint the arm lacks (ControlSetup)
  for (const auto& side : setup.joints) {
    for (int k = 0; k <= kArmDof; ++k) {  // shoulder to wrist yaw
      if (side[k] < none) arm_index_.push_back(side[k]);
    }
  }
  for (const auto& j : setup.joint_info) limit_.push_back(j.effort_limit);
  stops_.reserve(16);
}

double StopMeter::arm_speed(std::span<const double> qd) const {
  double v = 0;
  for (int i : arm_index_) v = std::max(v, std::abs(qd[i]));
  return v;
}

void StopMeter::add(double t, bool interlock, double t_ref, std::span<const double> q_cmd, std::span<const double> qd,
                    std::span<const double> tau) {
  if (has_prev_ && t < t_prev_) gaps_ = {}, has_prev_ = false;  // a new timeline (a robot restarted): its gaps only
  const double gap = has_prev_ ? t - t_prev_ : 0.0;
  if (gap > 1.5 * period_) gaps_[next_gap_++ % gaps_.size()] = {t, gap};
  if (interlock && !was_locked_) {
    double before = has_prev_ ? gap : 0.0;  // this cycle's gap, and those since the reference time
    for (const auto& [end, length] : gaps_) before = end >= t_ref ? std::max(before, length) : before;
    stops_.push_back({t_ref, t, -1, -1, arm_speed(qd), 0, before});
  }
  if (interlock && !stops_.empty()) {
    Stop& s = stops_.back();
    if (s.t_at_rest < 0) s.gap = std::max(s.gap, t > s.t_interlock ? gap : 0.0);
    double v_cmd = 0;
    for (int i : arm_index_) {
      v_cmd = std::max(v_cmd, std::abs(q_cmd[i] - q_cmd_prev_[i]) / period_);
      if (s.t_at_rest < 0 && limit_[i] > 0) s.effort = std::max(s.effort, std::abs(tau[i]) / limit_[i]);
    }
    if (s.t_commands_stopped < 0 && v_cmd < 1e-9) s.t_commands_stopped = t;
    if (s.t_at_rest < 0 && arm_speed(qd) < kRestSpeed) s.t_at_rest = t;
  }
  was_locked_ = interlock;
  t_prev_ = t;
  has_prev_ = true;
  std::copy(q_cmd.begin(), q_cmd.end(), q_cmd_prev_.begin());
}

nlohmann::json StopMeter::report(const char* reference) const {
  nlohmann::json out = nlohmann::json::array();
  for (const Stop& s : stops_) {
    auto ms = [&](double x) { return x < 0 ? nlohmann::json(nullptr) : nlohmann::json(1e3 * (x - s.t_ref)); };
    out.push_back(
        {{reference,
          {{"interlock", ms(s.t_interlock)}, {"commands_stopped", ms(s.t_commands_stopped)}, {"arms_at_rest", ms(s.t_at_rest)}}},
         {"arm_speed_at_interlock_rad_s", s.speed},
         {"peak_effort_fraction", s.effort},
         {"longest_cycle_gap_ms", 1e3 * s.gap}});
  }
  return out;
}

}  // namespace ulna::teleop
