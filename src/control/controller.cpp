// The control cycle (include/ulna/control/controller.hpp).
#include "ulna/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace ulna::control {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Samples closer in time than this give no velocity estimate [s].
constexpr double kMinSampleDt = 1e-4;

/// The side joint (kSideJoints order) of glove value k: wrist pitch, wrist yaw, then the hand.
constexpr int glove_joint(int k) noexcept { return k == 0 ? kWristPitch : kArmDof + k - 1; }

/// Follows a moving target (position x_t, velocity v_t) with a critically damped
/// second-order response of natural frequency w, within velocity and acceleration limits:
/// a = w^2 (x_t - q) + 2 w (v_t - v). Continuous velocity, bounded acceleration, no overshoot
/// for a step, and no lag for a target moving at constant velocity.
inline void shape_joint(double x_t, double v_t, double& q, double& v, double& a, double w, double vmax, double amax,
                        double dt) noexcept {
  a = std::clamp(w * w * (x_t - q) + 2.0 * w * (v_t - v), -amax, amax);
  // a limit lowered below the velocity (the stop-time limit) is reached within amax
  const double v_new = std::clamp(v + a * dt, std::min(-vmax, v + amax * dt), std::max(vmax, v - amax * dt));
  a = (v_new - v) / dt;
  q += v_new * dt;
  v = v_new;
}

// The interval of decelerations alpha along u (|u|_inf = 1) for which the torques
// f - alpha m (m = M u) stay within [t_lo, t_hi], intersected with [0, cap]; lo > hi when no
// alpha does (a joint beyond its window whatever the others do).
struct AlphaRange {
  double lo = 0.0, hi = 0.0;
  double best() const noexcept { return lo <= hi ? hi : lo; }  // infeasible: the least that helps
};
template <class V>
AlphaRange path_deceleration(const V& m, const V& f, const V& t_lo, const V& t_hi, double cap) noexcept {
  AlphaRange r{0.0, cap};
  for (int k = 0; k < static_cast<int>(m.size()); ++k) {
    if (std::abs(m[k]) < 1e-12) continue;
    const double x = (f[k] - t_hi[k]) / m[k], y = (f[k] - t_lo[k]) / m[k];
    r.lo = std::max(r.lo, std::min(x, y));
    r.hi = std::min(r.hi, std::max(x, y));
  }
  r.lo = std::min(r.lo, cap);
  return r;
}

}  // namespace

ControlSetup make_setup(const RobotInfo& robot, const geometry::GeometryModel& geometry,
                        const std::array<ArmParams, 2>& arms, std::span<const double> config0) {
  ControlSetup s;
  s.arms = arms;
  s.joint_info = robot.joints;
  s.geometry = &geometry;
  s.config0.assign(config0.begin(), config0.end());
  auto need = [&](const std::string& name) {
    const int i = robot.joint_index(name);
    if (i < 0) throw std::invalid_argument("the robot has no joint \"" + name + "\"");
    return i;
  };
  for (int side = 0; side < 2; ++side) {
    const std::string p = side == 0 ? "right_" : "left_";
    auto& j = s.joints[side];
    for (int k = 0; k < kArmDof; ++k) j[k] = need(p + std::string(kArmJointSuffix[k]));
    j[kArmDof] = need(p + "wrist_yaw");
    int k = kArmDof + 1;
    for (int f = 0; f < 5; ++f) {
      for (int n = 0; n < 4; ++n) {
        j[k++] = need(p + kFingerNames[f] + "_" + (f == 0 ? kThumbJointNames[n] : kFingerJointNames[n]));
      }
    }
  }
  for (int side = 0; side < 2; ++side) {
    const std::string p = side == 0 ? "right_" : "left_";
    for (int f = 0; f < hand::kFingers; ++f) s.touch[side][f] = robot.touch_index(p + kFingerNames[f] + "_touch");
    s.touch[side][hand::kFingers] = robot.touch_index(p + "palm_touch");
  }
  s.robot_to_config = geometry.config_indices(robot.joints);
  return s;
}

Controller::Controller(const ControlConfig& config, ControlSetup setup) : config_(config), setup_(std::move(setup)) {
  if (!setup_.geometry) throw std::invalid_argument("the controller needs a geometric model");
  const std::size_t n = setup_.joint_info.size();
  if (setup_.robot_to_config.size() != n) throw std::invalid_argument("robot_to_config does not match the joints");
  if (!(config_.period > 0) || !(config_.d_slow > config_.d_stop)) throw std::invalid_argument("bad control config");
  for (auto* v : {&target_, &tvel_, &q_cmd_, &v_cmd_, &a_cmd_, &q_prev_, &v_prev_, &tau_prev_, &q_safe_}) v->assign(n, 0.0);
  shaping_w_ = 2.0 * std::numbers::pi * config_.shaping_hz;
  config_buf_ = setup_.config0;
  geo_next_ = geometry::make_data(*setup_.geometry);
  geo_meas_ = geometry::make_data(*setup_.geometry);
  prev_distance_.assign(setup_.geometry->pairs.size(), kInf);
  prev_exact_.assign(setup_.geometry->pairs.size(), 0);
  for (int s = 0; s < 2; ++s) {
    side_[s].ik = ArmIkSolver(setup_.arms[s]);
    yaw_joint_[s] = setup_.geometry->joint_index(setup_.joint_info[setup_.joints[s][kArmDof]].name);
    for (int k = 0; k < kArmDof; ++k)
      brake_limit_[s][k] = config_.interlock_effort_fraction * setup_.joint_info[setup_.joints[s][k]].effort_limit;
  }

  const double w = 2.0 * std::numbers::pi * config_.bandwidth_hz;
  kp_ = w * w;
  kd_ = 2.0 * config_.damping_ratio * w;
  const double wb = 2.0 * M_PI * config_.interlock_bandwidth_hz;
  kp_brake_ = wb * wb;
  kd_brake_ = 2.0 * wb;  // critically damped
  // Fixed-gain baseline, tuned for the same worst-case stability: at the configuration of
  // smallest inertia it has exactly the scheduled loop's dynamics (stiffness = w^2 M_ii),
  // so everywhere else it is softer. The minimum is over 400 configurations within limits.
  std::mt19937 rng(3);
  std::array<Vec6, 2> m_min;
  m_min.fill(Vec6::Constant(kInf));
  std::vector<double> q(n);
  for (int sample = 0; sample < 400; ++sample) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto& ji = setup_.joint_info[i];
      q[i] = std::uniform_real_distribution<double>(ji.lower, ji.upper)(rng);
    }
    write_config(q, config_buf_);
    geometry::forward_kinematics(*setup_.geometry, geo_meas_, config_buf_);
    for (int s = 0; s < 2; ++s) {
      const auto mp = geometry::arm_mass_properties(*setup_.geometry, geo_meas_, s == 0 ? Side::kRight : Side::kLeft);
      m_min[s] = m_min[s].cwiseMin(mp.M.diagonal());
    }
  }
  for (int s = 0; s < 2; ++s) {
    for (int k = 0; k < kArmDof; ++k) {
      fixed_kp_[s][k] = kp_ * m_min[s][k];
      fixed_kd_[s][k] = kd_ * m_min[s][k];
    }
  }
  predicted_min_.fill(kInf);
}

void Controller::write_config(std::span<const double> robot_q, std::vector<double>& config) const noexcept {
  geometry::write_robot_joints(setup_.robot_to_config, robot_q, config);
}

void Controller::reset(std::span<const double> q, double t) noexcept {
  reengage(q, t);
  counters_ = ControlCounters{};
}

void Controller::reengage(std::span<const double> q, double t) noexcept {
  const std::size_t n = std::min(q.size(), q_cmd_.size());
  for (std::size_t i = 0; i < n; ++i) {
    q_cmd_[i] = target_[i] = q_prev_[i] = q_safe_[i] = q[i];
    tvel_[i] = v_cmd_[i] = a_cmd_[i] = v_prev_[i] = tau_prev_[i] = 0.0;
  }
  for (int s = 0; s < 2; ++s) {
    SideState& sd = side_[s];
    sd.mode = SideMode::kWaiting;
    sd.have_good = sd.have_glove = sd.glove_stale = false;
    sd.t_good = sd.t_seen = sd.t_glove = sd.t_glove_stamp = -1e9;
    sd.arm_velocity.fill(0.0);
    sd.glove_velocity.fill(0.0);
    for (int k = 0; k < 2 + kHandJoints; ++k) {
      sd.glove_target[k] = q[setup_.joints[s][glove_joint(k)]];
    }
    sd.t_resume_start = -1;
    sd.t_ramp = -1e9;
    sd.jump_count = 0;
    sd.glove_jump_count = 0;
    sd.faulted = sd.latched = false;
    sd.fault_episodes = 0;
    sd.scale = 1.0;
    sd.stopped = false;
    sd.opening = false;
    sd.filter.reset();
    ArmAngles a{};
    for (int k = 0; k < kArmDof; ++k) a[k] = q[setup_.joints[s][k]];
    sd.ik.reset(a);
    for (int k = 0; k < kArmDof; ++k) sd.arm_target[k] = a[k];
  }
  for (auto& f : feedback_) f.reset();
  t_engage_ = t_last_ = t;
  std::fill(prev_distance_.begin(), prev_distance_.end(), kInf);
  std::fill(prev_exact_.begin(), prev_exact_.end(), 0);
}

bool Controller::accept_tracker(int s, const TrackerSample& sample, double t) noexcept {
  SideState& sd = side_[s];
  const ArmParams& arm = setup_.arms[s];
  ++counters_.samples;
  if (validate_pose(sample.X_ST) != nullptr || !std::isfinite(sample.t)) {
    ++counters_.invalid;
    ++counters_.rejected;
    return false;
  }
  if (sd.have_good && sample.t <= sd.t_good) {  // nothing new: the tracker is stalled
    ++counters_.frozen;
    return false;
  }
  const Eigen::Vector3d elbow = sample.X_ST.p + arm.forearm * sample.X_ST.R.col(2);
  if (sample.X_ST.p.norm() > arm.upper_arm + arm.forearm + config_.workspace_margin ||
      std::abs(elbow.norm() - arm.upper_arm) > config_.max_residual) {
    ++counters_.outside;
    ++counters_.rejected;
    return false;
  }
  if (sd.have_good) {
    const double dt = std::max(0.0, sample.t - sd.t_good);
    const double dp = (sample.X_ST.p - sd.last_accepted.p).norm();
    const double da = rotation_distance(sample.X_ST.R, sd.last_accepted.R);
    const bool jump = dp > config_.jump_distance + config_.operator_speed * dt ||
                      da > config_.jump_angle + config_.operator_turn_rate * dt;
    if (jump) {
      // A lone spike is rejected; a jump that the next samples confirm (the tracker really
      // is there now) re-anchors the track, and the command limits make the catch-up smooth.
      const bool consistent = sd.jump_count > 0 && (sample.X_ST.p - sd.jump_candidate.p).norm() <
                                                       config_.jump_distance && rotation_distance(sample.X_ST.R, sd.jump_candidate.R) < config_.jump_angle;
      sd.jump_count = consistent ? sd.jump_count + 1 : 1;
      sd.jump_candidate = sample.X_ST;
      ++counters_.jumps;
      ++counters_.rejected;
      if (sd.jump_count < config_.jump_confirm) return false;
      ++counters_.reanchors;
      sd.filter.reset();
    }
  }
  sd.jump_count = 0;
  const double dt = sd.have_good ? sample.t - sd.t_good : 0.0;
  sd.last_accepted = sample.X_ST;
  sd.filtered = config_.filter ? sd.filter.filter(sample.X_ST, dt, config_.filter_params) : sample.X_ST;
  sd.have_good = true;
  sd.t_good = sample.t;
  sd.t_seen = t;
  const IkResult r = sd.ik.solve(sd.filtered);
  if (r.ok()) {
    // the target's velocity between consecutive samples predicts it until the next one
    const bool fresh = sd.mode == SideMode::kTracking && dt >= kMinSampleDt && dt < 0.1;
    for (int k = 0; k < kTrackedDof; ++k) {
      sd.arm_velocity[k] = fresh ? (r.q[k] - sd.arm_target[k]) / dt : 0.0;
      sd.arm_target[k] = r.q[k];
    }
  }
  return true;
}

bool Controller::accept_glove(int s, const GloveSample& gs, double t) noexcept {
  SideState& sd = side_[s];
  const auto& J = setup_.joints[s];
  std::array<double, 2 + kHandJoints> v;
  v[0] = gs.wrist_pitch;
  v[1] = gs.wrist_yaw;
  for (int k = 0; k < kHandJoints; ++k) v[2 + k] = gs.hand[k];
  bool finite = std::isfinite(gs.t);
  for (double x : v) finite = finite && std::isfinite(x);
  if (!finite) {
    ++counters_.glove_invalid;
    ++counters_.glove_rejected;
    return false;
  }
  for (int k = 0; k < 2 + kHandJoints; ++k) {
    const auto& ji = setup_.joint_info[J[glove_joint(k)]];
    if (v[k] < ji.lower - config_.glove_range_margin || v[k] > ji.upper + config_.glove_range_margin) {
      ++counters_.glove_outside;
      ++counters_.glove_rejected;
      return false;
    }
  }
  const double gdt = gs.t - sd.t_glove_stamp;
  if (sd.have_glove && !(gdt > 0.0)) {  // nothing new: the glove is stalled (or its clock went back)
    ++counters_.glove_frozen;
    return false;
  }
  bool reanchored = false;
  if (sd.have_glove) {
    // faster than a hand moves: a lone spike is rejected, a jump that the next samples
    // confirm re-anchors (the command limits make the catch-up smooth), as for the tracker
    const double allowed = config_.glove_jump + config_.glove_max_rate * std::max(0.0, gdt);
    bool jump = false;
    for (int k = 0; k < 2 + kHandJoints; ++k) jump = jump || std::abs(v[k] - sd.glove_target[k]) > allowed;
    if (jump) {
      bool consistent = sd.glove_jump_count > 0;
      for (int k = 0; k < 2 + kHandJoints && consistent; ++k) {
        consistent = std::abs(v[k] - sd.glove_candidate[k]) < config_.glove_jump;
      }
      sd.glove_jump_count = consistent ? sd.glove_jump_count + 1 : 1;
      sd.glove_candidate = v;
      ++counters_.glove_jumps;
      ++counters_.glove_rejected;
      if (sd.glove_jump_count < config_.jump_confirm) return false;
      reanchored = true;
    }
  }
  sd.glove_jump_count = 0;
  // the rate between consecutive samples predicts the next; samples closer than kMinSampleDt
  // say nothing about it (and would blow it up)
  const bool fresh = sd.have_glove && !reanchored && gdt >= kMinSampleDt && gdt < 0.1;
  for (int k = 0; k < 2 + kHandJoints; ++k) {
    sd.glove_velocity[k] =
        fresh ? std::clamp((v[k] - sd.glove_target[k]) / gdt, -config_.glove_max_rate, config_.glove_max_rate) : 0.0;
    sd.glove_target[k] = v[k];
  }
  sd.have_glove = true;
  sd.t_glove = t;
  sd.t_glove_stamp = gs.t;
  return true;
}

void Controller::step(double t_robot, std::span<const double> q, std::span<const double> qd, std::span<const double> touch,
                      OperatorSlots& slots, std::span<double> tau) noexcept {
  ++counters_.cycles;
  // the control clock never runs backwards nor turns NaN: a broken robot time is replaced by
  // one period after the last cycle's (and counted as an invalid state)
  const bool clock_ok = std::isfinite(t_robot) && t_robot >= t_last_;
  const double t = clock_ok ? t_robot : t_last_ + config_.period;
  bool state_finite = clock_ok;
  for (double v : q) state_finite = state_finite && std::isfinite(v);
  for (double v : qd) state_finite = state_finite && std::isfinite(v);
  if (!state_finite) ++counters_.state_invalid;  // the torques of the sides it touches hold (fault_hold)
  for (int s = 0; s < 2; ++s) {
    SideState& sd = side_[s];
    const auto& J = setup_.joints[s];
    // --- tracker ---
    TrackerSample ts;
    std::uint64_t version = 0;
    bool good_now = false;
    if (slots.tracker[s].read(ts, version) && version != sd.tracker_version) {
      sd.tracker_version = version;
      good_now = accept_tracker(s, ts, t);
    }
    const double age = sd.have_good ? t - sd.t_seen : kInf;
    const SideMode before = sd.mode;
    switch (sd.mode) {
      case SideMode::kWaiting:
        if (good_now) {
          sd.mode = SideMode::kTracking;
          sd.t_ramp = t;  // the first sample may be far from the robot: ramp from here
        }
        break;
      case SideMode::kTracking:
      case SideMode::kHolding:
        if (age > config_.stale_stop) {
          sd.mode = SideMode::kSafeStop;
        } else if (age > config_.stale_hold) {
          sd.mode = SideMode::kHolding;
        } else {
          sd.mode = SideMode::kTracking;
        }
        break;
      case SideMode::kSafeStop:
        if (sd.latched) break;  // repeated command faults: held until re-engaged
        if (age <= config_.stale_hold) {
          if (sd.t_resume_start < 0) sd.t_resume_start = t;
          if (t - sd.t_resume_start >= config_.resume_after) {
            sd.mode = SideMode::kTracking;
            sd.t_resume_start = -1;
            sd.t_ramp = t;  // the operator may be far from where the arm stopped: catch up gently
          }
        } else {
          sd.t_resume_start = -1;
        }
        break;
    }
    if (sd.mode == SideMode::kTracking) sd.faulted = false;  // a fault episode ends when the side tracks again
    if (sd.mode == SideMode::kHolding && before == SideMode::kTracking) ++counters_.stale_holds;
    if (sd.mode == SideMode::kSafeStop && before != SideMode::kSafeStop) ++counters_.safe_stops;

    // --- glove ---
    GloveSample gs;
    std::uint64_t gversion = 0;
    if (slots.glove[s].read(gs, gversion) && gversion != sd.glove_version) {
      sd.glove_version = gversion;
      accept_glove(s, gs, t);
    }
    const bool glove_stale = sd.have_glove && t - sd.t_glove > config_.stale_stop;
    if (glove_stale && !sd.glove_stale) ++counters_.glove_dropouts;
    sd.glove_stale = glove_stale;
    // --- targets: the latest sample, predicted forward by its velocity (at most 50 ms) ---
    const double ahead = std::min(std::max(t - sd.t_seen, 0.0), 0.05);
    if (sd.mode == SideMode::kTracking) {
      for (int k = 0; k < kTrackedDof; ++k) {
        target_[J[k]] = sd.arm_target[k] + sd.arm_velocity[k] * ahead;
        tvel_[J[k]] = sd.arm_velocity[k];
      }
    } else {
      // waiting, holding (stale input) or safe stop: come to rest where the command is
      for (int k = 0; k < kTrackedDof; ++k) {
        target_[J[k]] = q_cmd_[J[k]];
        tvel_[J[k]] = 0.0;
      }
      if (sd.mode == SideMode::kSafeStop) {
        ArmAngles held{};
        for (int k = 0; k < kArmDof; ++k) held[k] = q_cmd_[J[k]];
        sd.ik.reset(held);
      }
    }
    if (glove_stale && sd.mode == SideMode::kSafeStop) {
      // the glove is lost and the arm has stopped safely: only now open the hand, slowly
      const double step = config_.hand_open_rate * config_.period;
      if (!sd.opening) {  // start from where the hand is commanded now
        for (int k = 0; k < kHandJoints; ++k) sd.glove_target[2 + k] = q_cmd_[J[kArmDof + 1 + k]];
        sd.opening = true;
      }
      for (int k = 0; k < kHandJoints; ++k) {
        double& g = sd.glove_target[2 + k];  // the last glove target walks to open (0)
        const double d = std::clamp(g, -step, step);
        g -= d;
        target_[J[kArmDof + 1 + k]] = g;
        tvel_[J[kArmDof + 1 + k]] = -d / config_.period;
      }
      target_[J[kWristPitch]] = q_cmd_[J[kWristPitch]];
      target_[J[kArmDof]] = q_cmd_[J[kArmDof]];
      tvel_[J[kWristPitch]] = tvel_[J[kArmDof]] = 0.0;
    } else if (sd.have_glove && !glove_stale) {
      sd.opening = false;
      const double gahead = std::min(std::max(t - sd.t_glove, 0.0), 0.05);
      auto put = [&](int joint, int k) {
        target_[J[joint]] = sd.glove_target[k] + sd.glove_velocity[k] * gahead;
        tvel_[J[joint]] = sd.glove_velocity[k];
      };
      put(kWristPitch, 0);
      put(kArmDof, 1);
      for (int k = 0; k < kHandJoints; ++k) put(kArmDof + 1 + k, 2 + k);
    } else {
      // no glove yet, or a glove dropout: the wrist and the hand hold (never let go)
      for (int k = kWristPitch; k < kSideJoints; ++k) {
        target_[J[k]] = q_cmd_[J[k]];
        tvel_[J[k]] = 0.0;
      }
    }
    // the interlock overlays the modes (they go on following the input, so the counts stay
    // those of the input): the whole side, hand included, comes to rest where it is commanded
    if (interlock_) {
      for (int k = 0; k < kSideJoints; ++k) {
        target_[J[k]] = q_cmd_[J[k]];
        tvel_[J[k]] = 0.0;
      }
    }
    for (int k = 0; k < kSideJoints; ++k) {
      const auto& ji = setup_.joint_info[J[k]];
      const double m = std::min(config_.limit_margin, 0.25 * (ji.upper - ji.lower));
      target_[J[k]] = std::clamp(target_[J[k]], ji.lower + m, ji.upper - m);
    }
    // start-up, and again after a safe stop: the velocity limit ramps up from 0
    const double ramp = std::clamp((t - std::max(t_engage_, sd.t_ramp)) / std::max(config_.ramp_time, 1e-9), 0.0, 1.0);
    shape(s, ramp);
    if (interlock_) brake(s);
  }
  if (interlock_) ++counters_.interlock_cycles;
  if (config_.avoidance) avoid();
  torques(q, qd, tau);
  // force feedback from the fingertips, back to the operator's glove every cycle
  for (int s = 0; s < 2; ++s) {
    std::array<double, hand::kFingers> f{};
    const auto& idx = setup_.touch[s];
    for (int k = 0; k < hand::kFingers; ++k) f[k] = idx[k] >= 0 && idx[k] < static_cast<int>(touch.size()) ? touch[idx[k]] : 0.0;
    const int pi = idx[hand::kFingers];
    const double palm = pi >= 0 && pi < static_cast<int>(touch.size()) ? touch[pi] : 0.0;
    slots.feedback[s].write(feedback_[s].update(t, config_.period, f, palm, config_.feedback));
  }
  t_last_ = t;
}

void Controller::shape(int s, double ramp) noexcept {
  const auto& J = setup_.joints[s];
  for (int k = 0; k < kSideJoints; ++k) {
    const int i = J[k];
    q_prev_[i] = q_cmd_[i];
    v_prev_[i] = v_cmd_[i];
    const bool arm = k < kArmDof;
    double vmax = ramp * (arm ? config_.arm_max_velocity : config_.hand_max_velocity);
    if (arm && config_.stop_within > 0) vmax = std::min(vmax, stop_speed(s));
    const double amax = arm ? config_.arm_max_acceleration : config_.hand_max_acceleration;
    shape_joint(target_[i], tvel_[i], q_cmd_[i], v_cmd_[i], a_cmd_[i], shaping_w_, std::max(vmax, 1e-6), amax,
                config_.period);
  }
}

double Controller::wrist_yaw_braking_torque(int s, const Vec6& a_arm) const noexcept {
  // the arm's deceleration would otherwise whip the hand round the soft wrist yaw
  if (yaw_joint_[s] < 0) return 0.0;
  return geometry::subtree_holding_torque(*setup_.geometry, geo_meas_, yaw_joint_[s], s == 0 ? Side::kRight : Side::kLeft,
                                          a_arm);
}

double Controller::stop_speed(int s) const noexcept {
  // an interlock's stop: detection, the torque's rise and ease-out, a cycle of transport
  // each way, then braking at the arm's deceleration (the last cycle's estimate)
  const double braking = config_.stop_within - config_.stop_detection - 2.0 * config_.interlock_torque_rise -
                         2.0 * config_.period;
  return std::max(side_[s].stop_alpha * braking, config_.stop_min_speed);
}

void Controller::set_interlock(bool engaged) noexcept {
  if (engaged && !interlock_) {
    ++counters_.interlocks;
    interlock_since_ = t_last_;
    for (auto& sd : side_) sd.braking = false;
  }
  if (!engaged && interlock_ && t_last_ - interlock_since_ > config_.interlock_short) {
    // stopped for long: the operator may be far from where the arms stopped, catch up gently
    for (auto& sd : side_) sd.t_ramp = t_last_;
  }
  interlock_ = engaged;
}

void Controller::brake(int s) noexcept {
  // the commanded velocity goes to zero at the interlock deceleration, from where it was
  const double dv = config_.interlock_deceleration * config_.period;
  const auto& J = setup_.joints[s];
  for (int k = 0; k < kArmDof; ++k) {  // the arm's braking reference advances in torques()
    q_cmd_[J[k]] = q_prev_[J[k]];
    v_cmd_[J[k]] = v_prev_[J[k]];
  }
  for (int k = kArmDof; k < kSideJoints; ++k) {
    const int i = J[k];
    const double v = std::clamp(0.0, v_prev_[i] - dv, v_prev_[i] + dv);
    q_cmd_[i] = q_prev_[i] + v * config_.period;
    a_cmd_[i] = (v - v_prev_[i]) / config_.period;
    v_cmd_[i] = v;
  }
}

void Controller::avoid() noexcept {
  const auto& G = *setup_.geometry;
  const geometry::InterferenceOptions opt{config_.d_slow + 0.01};
  write_config(q_cmd_, config_buf_);
  geometry::forward_kinematics(G, geo_next_, config_buf_);
  geometry::check_interference(G, geo_next_, opt);
  std::array<double, 2> scale = {1.0, 1.0};
  for (std::size_t p = 0; p < G.pairs.size(); ++p) {
    const auto& r = geo_next_.pairs[p];
    if (!r.exact || r.distance >= config_.d_slow) continue;
    const double before = prev_exact_[p] ? prev_distance_[p] : kInf;
    if (r.distance >= before) continue;  // moving away (or still): always allowed
    double s = std::clamp((r.distance - config_.d_stop) / (config_.d_slow - config_.d_stop), 0.0, 1.0);
    if (s < 0.02) s = 0.0;  // within 0.8 mm of d_stop: stop
    for (int g : {G.pairs[p].a, G.pairs[p].b}) {
      const int side = G.bodies[G.geoms[g].body].side;
      if (side >= 0) scale[side] = std::min(scale[side], s);
    }
  }
  bool rescaled = false;
  for (int s = 0; s < 2; ++s) {
    SideState& sd = side_[s];
    // slow down at once, speed up again gradually (no stop-go chatter at the boundary)
    scale[s] = std::min(scale[s], sd.scale + config_.period / std::max(config_.release_time, 1e-9));
    sd.scale = scale[s];
    if (scale[s] < 1.0) {
      rescaled = true;
      const double dt = config_.period;
      for (int k = 0; k < kSideJoints; ++k) {
        if (interlock_ && k < kArmDof) continue;  // braking: the arm follows its own reference
        const int i = setup_.joints[s][k];
        // the scaled velocity, reached within the acceleration limit (a stop from speed
        // takes v^2 / 2 a_max: about 0.3 degrees from 1 rad/s, well inside d_stop)
        const double amax = config_.arm_max_acceleration;
        const double v_prop = (q_cmd_[i] - q_prev_[i]) / dt;
        double v_new = std::clamp(scale[s] * v_prop, v_prev_[i] - amax * dt, v_prev_[i] + amax * dt);
        if (std::abs(v_new) > std::abs(v_prop)) v_new = v_prop;
        q_cmd_[i] = q_prev_[i] + v_new * dt;
        a_cmd_[i] = (v_new - v_prev_[i]) / dt;
        v_cmd_[i] = v_new;
      }
      if (scale[s] <= 0.0) {
        ++counters_.stopped_cycles;
      } else {
        ++counters_.slowed_cycles;
      }
    }
    const bool stopped = scale[s] <= 0.0;
    if (stopped && !sd.stopped) ++counters_.avoidance_stops;
    sd.stopped = stopped;
  }
  if (rescaled) {  // the distances of what is actually commanded, for the next cycle
    write_config(q_cmd_, config_buf_);
    geometry::forward_kinematics(G, geo_next_, config_buf_);
    geometry::check_interference(G, geo_next_, opt);
  }
  for (std::size_t p = 0; p < G.pairs.size(); ++p) {
    prev_distance_[p] = geo_next_.pairs[p].distance;
    prev_exact_[p] = geo_next_.pairs[p].exact ? 1 : 0;
  }
  predicted_min_ = geo_next_.min_distance;
}

void Controller::fault_hold(int s, std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept {
  SideState& sd = side_[s];
  const auto& J = setup_.joints[s];
  if (!sd.faulted) {  // an episode: counted once, latched after fault_latch of them
    sd.faulted = true;
    ++counters_.command_faults;
    if (++sd.fault_episodes >= config_.fault_latch) sd.latched = true;
  }
  if (sd.mode != SideMode::kSafeStop) ++counters_.safe_stops;
  sd.mode = SideMode::kSafeStop;
  sd.t_resume_start = -1;
  sd.braking = false;  // under the interlock, braking restarts from the measured state
  for (int k = 0; k < kSideJoints; ++k) {
    const int i = J[k];
    const auto& ji = setup_.joint_info[i];
    const bool measured = std::isfinite(q[i]) && std::isfinite(qd[i]);
    // where to hold: the measured position, else the last finite command (never an arbitrary 0)
    const double hold = std::clamp(measured ? q[i] : q_safe_[i], ji.lower, ji.upper);
    q_cmd_[i] = target_[i] = hold;
    // a moving joint keeps its velocity as the start of the stop, so that the next cycles
    // decelerate it within the acceleration limits instead of at the effort limit
    const double vmax = k < kArmDof ? config_.arm_max_velocity : config_.hand_max_velocity;
    v_cmd_[i] = measured ? std::clamp(qd[i], -vmax, vmax) : 0.0;
    a_cmd_[i] = tvel_[i] = 0.0;
  }
  ArmAngles held{};
  for (int k = 0; k < kArmDof; ++k) held[k] = q_cmd_[J[k]];
  sd.ik.reset(held);
  for (int k = 0; k < kArmDof; ++k) sd.arm_target[k] = held[k];
  sd.arm_velocity.fill(0.0);
  for (int k = 0; k < 2 + kHandJoints; ++k) sd.glove_target[k] = q_cmd_[J[glove_joint(k)]];
  sd.glove_velocity.fill(0.0);
  // gravity where the arm is held (the measured configuration may be what is broken)
  write_config(q_cmd_, config_buf_);
  geometry::forward_kinematics(*setup_.geometry, geo_next_, config_buf_);
  const geometry::ArmMassProperties mp =
      geometry::arm_mass_properties(*setup_.geometry, geo_next_, s == 0 ? Side::kRight : Side::kLeft);
  // hold: the fixed-gain baseline plus gravity on the arm, the servos on the wrist and hand;
  // a joint without a finite measurement gets no feedback: gravity only (arm), its last
  // finite torque (wrist and hand)
  for (int k = 0; k < kSideJoints; ++k) {
    const int i = J[k];
    const bool measured = std::isfinite(q[i]) && std::isfinite(qd[i]);
    const double e = q_cmd_[i] - q[i];
    double t;
    if (k < kArmDof) {
      t = (measured ? fixed_kp_[s][k] * e + fixed_kd_[s][k] * (v_cmd_[i] - qd[i]) : 0.0) + mp.gravity[k];
    } else if (k == kArmDof) {
      t = config_.wrist_yaw_kp * e + config_.wrist_yaw_kd * (v_cmd_[i] - qd[i]);
    } else {
      t = config_.finger_kp * e + config_.finger_kd * (v_cmd_[i] - qd[i]);
    }
    tau[i] = std::isfinite(t) ? t : tau_prev_[i];
  }
}

void Controller::torques(std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept {
  const auto& G = *setup_.geometry;
  const std::size_t n = std::min({tau.size(), q.size(), qd.size(), q_cmd_.size()});
  write_config(q, config_buf_);
  geometry::forward_kinematics(G, geo_meas_, config_buf_);
  for (int s = 0; s < 2; ++s) {
    const auto& J = setup_.joints[s];
    const Side side = s == 0 ? Side::kRight : Side::kLeft;
    const geometry::ArmMassProperties mp = geometry::arm_mass_properties(G, geo_meas_, side);
    Vec6 e, ed, acc, vel;
    for (int k = 0; k < kArmDof; ++k) {
      e[k] = q_cmd_[J[k]] - q[J[k]];
      ed[k] = v_cmd_[J[k]] - qd[J[k]];
      acc[k] = a_cmd_[J[k]];
      vel[k] = qd[J[k]];
    }
    // Coriolis and centrifugal torques, once for every law that needs them
    const bool need_h = interlock_ || config_.gains == Gains::kScheduled || config_.stop_within > 0;
    const Vec6 h = need_h ? geometry::arm_coriolis(G, geo_meas_, side, vel) : Vec6::Zero();
    const Vec6& lim = brake_limit_[s];
    Vec6 t_arm;
    if (interlock_) {
      // Stopping along the path: the command becomes a braking reference that starts at the
      // measured state and decelerates without turning (a = -alpha v / |v|_inf), alpha as
      // large as the effort limits allow with the tracking law's own torque included (at most
      // interlock_deceleration); a stiff, critically damped computed-torque law follows it
      // and holds where it ends. Model errors show as a position error, not as a drift.
      SideState& sd = side_[s];
      if (!sd.braking) {
        sd.braking = true;
        sd.brake_cycle = 0;
        for (int k = 0; k < kArmDof; ++k) {
          q_cmd_[J[k]] = q_prev_[J[k]] = q[J[k]];
          v_cmd_[J[k]] = vel[k];
        }
        const int yaw = J[kArmDof];  // the wrist yaw's offset: the torque it had beyond holding
        q_cmd_[yaw] = q_prev_[yaw] = q[yaw];
        sd.yaw_offset = tau_prev_[yaw] - wrist_yaw_braking_torque(s, Vec6::Zero());
      }
      Vec6 v_ref;
      for (int k = 0; k < kArmDof; ++k) {
        v_ref[k] = v_cmd_[J[k]];
        e[k] = q_cmd_[J[k]] - q[J[k]];
        ed[k] = v_ref[k] - vel[k];
      }
      Vec6 f = mp.M * (kp_brake_ * e + kd_brake_ * ed) + h + mp.gravity;
      // bumpless: the torque the arm had when braking began fades out over the rise time
      const int rise_cycles = std::max(1, static_cast<int>(std::lround(config_.interlock_torque_rise / config_.period)));
      if (sd.brake_cycle == 0) {
        for (int k = 0; k < kArmDof; ++k) sd.brake_offset[k] = tau_prev_[J[k]] - f[k];
      }
      const double fade = std::max(0.0, 1.0 - static_cast<double>(sd.brake_cycle) / rise_cycles);
      sd.fade = fade;
      for (int k = 0; k < kArmDof; ++k) f[k] += fade * sd.brake_offset[k];
      ++sd.brake_cycle;
      // each joint's torque window: the derated effort limit, and a bounded rise per cycle
      Vec6 t_lo, t_hi;
      for (int k = 0; k < kArmDof; ++k) {
        const double rise = lim[k] * config_.period / std::max(config_.interlock_torque_rise, config_.period);
        t_lo[k] = std::max(-lim[k], tau_prev_[J[k]] - rise);
        t_hi[k] = std::min(lim[k], tau_prev_[J[k]] + rise);
      }
      const double speed = v_ref.cwiseAbs().maxCoeff();
      Vec6 a = Vec6::Zero();
      if (speed > 0) {
        // tau(alpha) = f - alpha m within each joint's torque window: alpha in [lo, hi]
        const Vec6 u = v_ref / speed;
        const Vec6 m = mp.M * u;
        double dalpha = kInf;  // alpha's largest change per cycle (the torque's rise)
        for (int k = 0; k < kArmDof; ++k) {
          if (std::abs(m[k]) > 1e-12) dalpha = std::min(dalpha, 0.5 * (t_hi[k] - t_lo[k]) / std::abs(m[k]));
        }
        // it eases off before the end as it eased in (v = alpha^2 / 2 j left)
        const double ease = std::sqrt(2.0 * speed * dalpha / config_.period);
        const double alpha = std::min({path_deceleration(m, f, t_lo, t_hi, config_.interlock_deceleration).best(),
                                       speed / config_.period, ease});
        a = -alpha * u;
      }
      t_arm = (f + mp.M * a).cwiseMax(t_lo).cwiseMin(t_hi);
      sd.a_brake = a;
      for (int k = 0; k < kArmDof; ++k) {  // the reference, one cycle on
        const int i = J[k];
        a_cmd_[i] = a[k];
        v_cmd_[i] = std::abs(v_ref[k] + a[k] * config_.period) < 1e-12 ? 0.0 : v_ref[k] + a[k] * config_.period;
        q_cmd_[i] += v_cmd_[i] * config_.period;
      }
    } else if (config_.gains == Gains::kScheduled) {
      // computed torque: the mass properties set the gains (the seed's claim 2)
      t_arm = mp.M * (config_.acceleration_feedforward * acc + kp_ * e + kd_ * ed) + h + mp.gravity;
    } else {
      for (int k = 0; k < kArmDof; ++k) t_arm[k] = fixed_kp_[s][k] * e[k] + fixed_kd_[s][k] * ed[k];
      t_arm += mp.gravity;
    }
    for (int k = 0; k < kArmDof; ++k) tau[J[k]] = t_arm[k];
    if (config_.stop_within > 0) {
      // how hard this arm could brake now along its commanded direction (the next cycle's
      // speed limit, see shape())
      Vec6 u;
      for (int k = 0; k < kArmDof; ++k) u[k] = v_cmd_[J[k]];
      const double speed = u.cwiseAbs().maxCoeff();
      double alpha = config_.interlock_deceleration;
      if (speed > 1e-6) {
        alpha = path_deceleration(Vec6(mp.M * (u / speed)), Vec6(h + mp.gravity), Vec6(-lim), lim,
                                  config_.interlock_deceleration).best();
      }
      side_[s].stop_alpha = alpha;
    }
    const int yaw = J[kArmDof];
    if (interlock_) {
      // braking: the wrist yaw holds its hand's weight and is a damper while the arm
      // decelerates, then holds where it is (its soft servo would take the arm's whip as a
      // position error and creep back for tens of ms); its torque moves there within the rise
      const SideState& sd = side_[s];
      bool arm_moving = false;
      for (int k = 0; k < kArmDof; ++k) arm_moving = arm_moving || v_cmd_[J[k]] != 0.0;
      if (arm_moving) {
        q_cmd_[yaw] = q[yaw];
        v_cmd_[yaw] = 0.0;
      }
      tau[yaw] = wrist_yaw_braking_torque(s, sd.a_brake) + sd.fade * sd.yaw_offset + config_.wrist_yaw_kp * (q_cmd_[yaw] - q[yaw]) +
                 config_.interlock_wrist_yaw_damping * config_.wrist_yaw_kd * (v_cmd_[yaw] - qd[yaw]);
    } else {
      tau[yaw] = config_.wrist_yaw_kp * (q_cmd_[yaw] - q[yaw]) + config_.wrist_yaw_kd * (v_cmd_[yaw] - qd[yaw]);
    }
    for (int k = kArmDof + 1; k < kSideJoints; ++k) {
      const int i = J[k];
      tau[i] = config_.finger_kp * (q_cmd_[i] - q[i]) + config_.finger_kd * (v_cmd_[i] - qd[i]);
    }
    // a NaN anywhere in this side's commands or torques is never sent (and never becomes
    // zero torque): the side holds where it is and waits as after a safe stop
    long bad = 0;
    bool commands_finite = true;
    for (int k = 0; k < kSideJoints; ++k) {
      const int i = J[k];
      bad += std::isfinite(tau[i]) ? 0 : 1;
      commands_finite = commands_finite && std::isfinite(q_cmd_[i]) && std::isfinite(v_cmd_[i]) && std::isfinite(a_cmd_[i]);
    }
    if (bad > 0 || !commands_finite) {
      counters_.nan_commands += bad;
      fault_hold(s, q, qd, tau);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    double t = tau[i];
    if (!std::isfinite(t)) {  // a joint of neither side: its last finite torque
      ++counters_.nan_commands;
      t = tau_prev_[i];
    }
    const double lim = setup_.joint_info[i].effort_limit;
    t = std::clamp(t, -lim, lim);
    tau[i] = t;
    if (counters_.cycles > 1) {  // the first cycle engages from no command at all
      counters_.max_step_nm = std::max(counters_.max_step_nm, std::abs(t - tau_prev_[i]));
    }
    counters_.max_step_rad = std::max(counters_.max_step_rad, std::abs(q_cmd_[i] - q_prev_[i]));
    tau_prev_[i] = t;
    if (std::isfinite(q_cmd_[i])) q_safe_[i] = q_cmd_[i];
  }
}

}  // namespace ulna::control
