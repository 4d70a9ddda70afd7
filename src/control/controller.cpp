// The control cycle (include/ulna/control/controller.hpp): the stages in the order they run.
#include "ulna/control/controller.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

namespace ulna::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const geometry::GeometryModel& geometry_of(const ControlSetup& s) {
  if (!s.geometry) throw std::invalid_argument("the controller needs a geometric model");
  return *s.geometry;
}

/// The geometric model's joint of a robot joint, or -1.
int geometry_joint(const ControlSetup& s, int robot_joint) {
  return robot_joint >= 0 && robot_joint < static_cast<int>(s.joint_info.size())
             ? s.geometry->joint_index(s.joint_info[static_cast<std::size_t>(robot_joint)].name)
             : -1;
}

/// The body the neck's first joint moves (its subtree is the head), or -1.
int neck_body(const ControlSetup& s) {
  if (s.neck.chain.n == 0 || !s.geometry) return -1;
  const int j = geometry_joint(s, s.neck.joints[0]);
  return j >= 0 ? s.geometry->joints[static_cast<std::size_t>(j)].body : -1;
}

/// The robot at rest (config0) and its joints' ranges, by configuration entry: avoidance's
/// reference for pairs that sit close by construction.
AvoidanceRest avoidance_rest(const ControlSetup& s) {
  AvoidanceRest r;
  const auto n = static_cast<std::size_t>(geometry_of(s).nq);
  r.config.assign(s.config0.begin(), s.config0.end());
  r.config.resize(n, 0.0);
  r.lower.assign(n, -kInf);
  r.upper.assign(n, kInf);
  for (std::size_t i = 0; i < s.robot_to_config.size() && i < s.joint_info.size(); ++i) {
    const auto c = static_cast<std::size_t>(s.robot_to_config[i]);
    if (c >= n) continue;
    r.lower[c] = s.joint_info[i].lower;
    r.upper[c] = s.joint_info[i].upper;
  }
  return r;
}

}  // namespace

SideJointNames seed_joint_names(Side side) {
  const std::string p = side == Side::kRight ? "right_" : "left_";
  SideJointNames n;
  for (int k = 0; k < kArmDof; ++k) n[k] = p + std::string(kArmJointSuffix[k]);
  n[kArmDof] = p + "wrist_yaw";
  int k = kArmDof + 1;
  for (int f = 0; f < 5; ++f) {
    for (int j = 0; j < 4; ++j) n[k++] = p + kFingerNames[f] + "_" + (f == 0 ? kThumbJointNames[j] : kFingerJointNames[j]);
  }
  return n;
}

ControlSetup make_setup(const RobotInfo& robot, const geometry::GeometryModel& geometry, const std::array<ArmParams, 2>& arms,
                        std::span<const double> config0) {
  return make_setup(robot, geometry, arms, config0, {seed_joint_names(Side::kRight), seed_joint_names(Side::kLeft)});
}

ControlSetup make_setup(const RobotInfo& robot, const geometry::GeometryModel& geometry, const std::array<ArmParams, 2>& arms,
                        std::span<const double> config0, const std::array<SideJointNames, 2>& names) {
  ControlSetup s;
  s.arms = arms;
  s.joint_info = robot.joints;
  s.geometry = &geometry;
  s.config0.assign(config0.begin(), config0.end());
  const int none = static_cast<int>(robot.joints.size());
  for (int side = 0; side < 2; ++side) {
    for (int k = 0; k < kSideJoints; ++k) {
      const std::string& name = names[side][k];
      const int i = name.empty() ? none : robot.joint_index(name);
      if (i < 0) throw std::invalid_argument("the robot has no joint \"" + name + "\"");
      s.joints[side][k] = i;
    }
  }
  for (int side = 0; side < 2; ++side) {
    const std::string p = side == 0 ? "right_" : "left_";
    for (int f = 0; f < hand::kFingers; ++f) s.touch[side][f] = robot.touch_index(p + kFingerNames[f] + "_touch");
    s.touch[side][hand::kFingers] = robot.touch_index(p + "palm_touch");
  }
  s.robot_to_config = geometry.config_indices(robot.joints);
  s.neck = find_neck(robot, geometry, config0);
  return s;
}

NeckSetup find_neck(const RobotInfo& robot, const geometry::GeometryModel& geometry, std::span<const double> config0) {
  struct Found {
    int robot = -1, geometry = -1;
  };
  // a neck joint's name, whatever its case and prefix, ends in {neck,head}_{yaw,pan,pitch,tilt,roll}
  // (with or without "_joint"): neck_yaw, head_pitch_joint, Booster T1's AAHead_yaw, OP3's head_tilt
  auto is_neck = [](std::string name) {
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (name.size() > 6 && name.ends_with("_joint")) name.resize(name.size() - 6);
    for (const char* part : {"neck_", "head_"}) {
      for (const char* role : {"yaw", "pan", "pitch", "tilt", "roll"}) {
        if (name.ends_with(std::string(part) + role)) return true;
      }
    }
    return false;
  };
  std::vector<Found> found;
  for (std::size_t i = 0; i < robot.joints.size(); ++i) {
    if (!is_neck(robot.joints[i].name)) continue;
    const int g = geometry.joint_index(robot.joints[i].name);
    if (g < 0) throw std::invalid_argument("the geometric model has no joint \"" + robot.joints[i].name + "\"");
    found.push_back({static_cast<int>(i), g});
  }
  NeckSetup neck;
  if (found.size() > static_cast<std::size_t>(kMaxNeckJoints)) {
    neck.problem = std::to_string(found.size()) + " joints are named as a neck's (" +
                   robot.joints[static_cast<std::size_t>(found[0].robot)].name + ", ...): a neck has at most 3";
    return neck;
  }
  if (found.empty()) return neck;
  // from the torso out: the geometric model lists parents before children
  std::sort(found.begin(), found.end(), [](const Found& a, const Found& b) { return a.geometry < b.geometry; });
  for (std::size_t k = 1; k < found.size(); ++k) {
    const int outer = geometry.joints[static_cast<std::size_t>(found[k].geometry)].body;
    const int inner = geometry.joints[static_cast<std::size_t>(found[k - 1].geometry)].body;
    if (outer < inner || outer >= geometry.bodies[static_cast<std::size_t>(inner)].subtree_end) {
      neck.problem = "the joints named as a neck's, " + robot.joints[static_cast<std::size_t>(found[k - 1].robot)].name +
                     " and " + robot.joints[static_cast<std::size_t>(found[k].robot)].name + ", are not one chain";
      return neck;
    }
  }
  // the axes at rest: the configuration with the neck at 0
  std::vector<double> config(config0.begin(), config0.end());
  config.resize(static_cast<std::size_t>(geometry.nq), 0.0);
  geometry::GeometryData data = geometry::make_data(geometry);
  for (const Found& f : found) config[static_cast<std::size_t>(geometry.joints[static_cast<std::size_t>(f.geometry)].qpos)] = 0.0;
  geometry::forward_kinematics(geometry, data, config);
  neck.chain.n = static_cast<int>(found.size());
  for (std::size_t k = 0; k < found.size(); ++k) {
    const JointInfo& ji = robot.joints[static_cast<std::size_t>(found[k].robot)];
    neck.joints[k] = found[k].robot;
    neck.chain.axis_B[k] = data.axis_B[static_cast<std::size_t>(found[k].geometry)].normalized();
    neck.chain.lower[k] = ji.lower;
    neck.chain.upper[k] = ji.upper;
  }
  return neck;
}

Controller::Controller(const ControlConfig& config, ControlSetup setup)
    : config_(config), setup_(std::move(setup)), avoidance_(geometry_of(setup_), neck_body(setup_), avoidance_rest(setup_)) {
  const std::size_t n = setup_.joint_info.size();
  n_ = n;
  if (setup_.robot_to_config.size() != n) throw std::invalid_argument("robot_to_config does not match the joints");
  for (const auto& side : setup_.joints) {
    for (int i : side) {
      if (i < 0 || i > static_cast<int>(n)) throw std::invalid_argument("a side joint's index is outside the robot's joints");
    }
  }
  if (setup_.neck.chain.n < 0 || setup_.neck.chain.n > kMaxNeckJoints) throw std::invalid_argument("a neck has 0 to 3 joints");
  for (int k = 0; k < setup_.neck.chain.n; ++k) {
    const int i = setup_.neck.joints[static_cast<std::size_t>(k)];
    if (i < 0 || i >= static_cast<int>(n)) throw std::invalid_argument("a neck joint's index is outside the robot's joints");
    neck_geometry_joint_[static_cast<std::size_t>(k)] = geometry_joint(setup_, i);
  }
  // the virtual joint where a side joint is missing: fixed at 0, no torque (its effort limit)
  setup_.joint_info.push_back(JointInfo{"", 0.0, 0.0, 0.0});
  for (auto* v : {&q_in_, &qd_in_, &tau_out_, &pd_kp_, &pd_kd_}) v->assign(n + 1, 0.0);
  if (!(config_.period > 0) || !(config_.avoidance.d_slow > config_.avoidance.d_stop)) {
    throw std::invalid_argument("bad control config");
  }
  for (auto* v : {&target_, &tvel_, &q_cmd_, &v_cmd_, &a_cmd_, &q_prev_, &v_prev_, &tau_prev_, &q_safe_}) v->assign(n + 1, 0.0);
  config_buf_ = setup_.config0;
  geo_meas_ = geometry::make_data(*setup_.geometry);
  for (int s = 0; s < 2; ++s) {
    side_[s].arm.ik = ArmIkSolver(setup_.arms[s]);
    if (setup_.chains[s]) {
      side_[s].arm.chain.emplace(*setup_.chains[s]);
      side_[s].arm.map = setup_.seed_maps[s];
    }
    const int yaw = setup_.joints[s][kArmDof];
    yaw_joint_[s] = yaw < static_cast<int>(n) ? setup_.geometry->joint_index(setup_.joint_info[yaw].name) : -1;
    for (int k = 0; k < kArmDof; ++k)
      brake_limit_[s][k] = config_.interlock.effort_fraction * setup_.joint_info[setup_.joints[s][k]].effort_limit;
    for (int k = 0; k < kGloveValues; ++k) {  // the glove's values are robot joint targets: their ranges
      const int i = setup_.joints[s][glove_joint(k)];
      const auto& ji = setup_.joint_info[i];
      // a value for a joint the robot lacks drives nothing: any finite value is in range
      glove_lower_[s][k] = i < static_cast<int>(n) ? ji.lower : -kInf;
      glove_upper_[s][k] = i < static_cast<int>(n) ? ji.upper : kInf;
    }
  }

  const double w = 2.0 * std::numbers::pi * config_.torque.bandwidth_hz;
  kp_ = w * w;
  kd_ = 2.0 * config_.torque.damping_ratio * w;
  const double wb = 2.0 * M_PI * config_.interlock.bandwidth_hz;
  kp_brake_ = wb * wb;
  kd_brake_ = 2.0 * wb;  // critically damped
  // Fixed-gain baseline, tuned for the same worst-case stability: at the configuration of
  // smallest inertia it has exactly the scheduled loop's dynamics (stiffness = w^2 M_ii),
  // so everywhere else it is softer. The minimum is over 400 configurations within limits.
  std::mt19937 rng(3);
  std::array<Vec6, 2> m_min, m_max;
  m_min.fill(Vec6::Constant(kInf));
  m_max.fill(Vec6::Zero());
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
      m_max[s] = m_max[s].cwiseMax(mp.M.diagonal());
    }
  }
  cap_motor_gains(m_max);
  for (int s = 0; s < 2; ++s) {
    for (int k = 0; k < kArmDof; ++k) {
      fixed_kp_[s][k] = kp_ * m_min[s][k];
      fixed_kd_[s][k] = kd_ * m_min[s][k];
    }
  }
}

void Controller::cap_motor_gains(const std::array<Vec6, 2>& m_max) noexcept {
  const TorqueConfig& tc = config_.torque;
  for (int s = 0; s < 2; ++s) {
    for (int k = 0; k < kArmDof; ++k) {
      const double m = m_max[s][k];
      if (!(m > 0.0)) continue;
      const double effort = setup_.joint_info[setup_.joints[s][k]].effort_limit;
      double kp_cap = tc.motor_kp_max;
      if (std::isfinite(kp_cap) && effort > 0.0 && tc.stiffness_error > 0.0)
        kp_cap = std::min(kp_cap, effort / tc.stiffness_error);
      kp_ = std::min(kp_, kp_cap / m);
    }
  }
  // the same damping ratio at the lowered bandwidth; the motors' share of it within their kd
  // cap, the rest through the feed-forward (motor_commands)
  kd_ = std::min(kd_, 2.0 * tc.damping_ratio * std::sqrt(kp_));
}

void Controller::write_config(std::span<const double> robot_q, std::vector<double>& config) const noexcept {
  geometry::write_robot_joints(setup_.robot_to_config, robot_q, config);
}

std::span<const double> Controller::extended(std::span<const double> v, std::vector<double>& buf) const noexcept {
  const std::size_t m = std::min(v.size(), n_);
  std::copy(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), buf.begin());
  std::fill(buf.begin() + static_cast<std::ptrdiff_t>(m), buf.end(), 0.0);
  return buf;
}

void Controller::reset(std::span<const double> q, double t) noexcept {
  reengage(q, t);
  counters_ = ControlCounters{};
}

void Controller::reengage(std::span<const double> q_robot, double t) noexcept {
  const std::span<const double> q = extended(q_robot, q_in_);
  const std::size_t n = q.size();
  for (std::size_t i = 0; i < n; ++i) {
    q_cmd_[i] = target_[i] = q_prev_[i] = q_safe_[i] = q[i];
    tvel_[i] = v_cmd_[i] = a_cmd_[i] = v_prev_[i] = tau_prev_[i] = 0.0;
  }
  for (int s = 0; s < 2; ++s) {
    SideState& sd = side_[s];
    sd.mode = ModeState{};
    sd.tracker = TrackerTrack{};
    sd.glove = GloveTrack{};
    for (int k = 0; k < kGloveValues; ++k) sd.glove.target[k] = q[setup_.joints[s][glove_joint(k)]];
    sd.faulted = false;
    sd.fault_episodes = 0;
    sd.arm.filter.reset();
    sd.arm.t_seen = -1e9;
    sd.arm.v.fill(0.0);
    ArmAngles a{};
    for (int k = 0; k < kArmDof; ++k) a[k] = q[setup_.joints[s][k]];
    reset_solver(sd.arm, a);
    for (int k = 0; k < kArmDof; ++k) sd.arm.q[k] = a[k];
  }
  neck_.track = HeadTrack{};
  neck_.filter.reset();
  for (int k = 0; k < setup_.neck.chain.n; ++k) neck_.theta[k] = q[setup_.neck.joints[k]];
  neck_.t_ramp = -1e9;
  neck_.residual = 0.0;
  neck_faulted_ = false;
  avoidance_.reset();
  for (auto& f : feedback_) f.reset();
  t_engage_ = t_last_ = t;
}

void Controller::read_tracker(int s, OperatorSlots& slots, double t, bool& good_now) noexcept {
  SideState& sd = side_[s];
  TrackerSample ts;
  std::uint64_t version = 0;
  if (!slots.tracker[s].read(ts, version) || version == sd.tracker_version) return;
  sd.tracker_version = version;
  double dt = 0.0;
  const InputVerdict v = counters_.tracker.count(check_tracker(config_.tracker, setup_.arms[s], sd.tracker, ts, dt));
  if (!accepted(v)) return;
  retarget_arm(config_.filter, sd.arm, ts.X_ST, dt, v == InputVerdict::kReanchored, sd.mode.mode == SideMode::kTracking, t);
  good_now = true;
}

void Controller::read_glove(int s, OperatorSlots& slots, double t) noexcept {
  SideState& sd = side_[s];
  GloveSample gs;
  std::uint64_t version = 0;
  if (slots.glove[s].read(gs, version) && version != sd.glove_version) {
    sd.glove_version = version;
    counters_.glove.count(check_glove(config_.glove, glove_lower_[s], glove_upper_[s], sd.glove, gs, t));
  }
  update_stale(sd.glove.stale, sd.glove.have, t - sd.glove.t_seen, config_.mode.stale_stop, counters_.glove);
}

void Controller::side_commands(int s, double t, OperatorSlots& slots) noexcept {
  SideState& sd = side_[s];
  const auto& J = setup_.joints[s];
  // the input gate (a new tracker sample, retargeted when accepted; a new glove sample), then
  // the side's mode
  bool good_now = false;
  read_tracker(s, slots, t, good_now);
  read_glove(s, slots, t);
  const double age = sd.tracker.have_good ? t - sd.arm.t_seen : kInf;
  const ModeChange change = step_mode(config_.mode, sd.mode, good_now, age, t, sd.tracker.t_good);
  if (sd.mode.mode == SideMode::kTracking) sd.faulted = false;  // a fault episode ends when the side tracks again
  counters_.stale_holds += change.stale_hold ? 1 : 0;
  counters_.safe_stops += change.safe_stop ? 1 : 0;
  // the targets; the commands shaped (the velocity limit ramps up from 0 at
  // start-up and again after a safe stop); the interlock's brake over them
  side_targets(config_.shaping, J, setup_.joint_info, SideInputs{sd.mode.mode, sd.arm, sd.glove, interlock_}, t, config_.period,
               q_cmd_, target_, tvel_);
  const double ramp = velocity_ramp(config_.shaping, t, std::max(t_engage_, sd.mode.t_ramp));
  const double cap =
      config_.interlock.stop_within > 0 ? stop_speed(config_.interlock, sd.brake.stop_alpha, config_.period) : kInf;
  shape_side(config_.shaping, J, target_, tvel_, ramp, cap, config_.period, commands_view());
  if (interlock_) {
    CommandVectors cmd = commands_view();
    brake_commands(config_.interlock, J, config_.period, cmd);
  }
}

void Controller::step(double t_robot, std::span<const double> q_robot, std::span<const double> qd_robot,
                      std::span<const double> touch, OperatorSlots& slots, std::span<double> tau_robot) noexcept {
  ++counters_.cycles;
  // the robot's state with the virtual joint (0) at the end, and the torques likewise
  const std::span<const double> q = extended(q_robot, q_in_), qd = extended(qd_robot, qd_in_);
  const std::span<double> tau(tau_out_);
  // the control clock never runs backwards nor turns NaN: a broken robot time is replaced by
  // one period after the last cycle's (and counted as an invalid state)
  const bool clock_ok = std::isfinite(t_robot) && t_robot >= t_last_;
  const double t = clock_ok ? t_robot : t_last_ + config_.period;
  bool state_finite = clock_ok;
  for (double v : q) state_finite = state_finite && std::isfinite(v);
  for (double v : qd) state_finite = state_finite && std::isfinite(v);
  if (!state_finite) ++counters_.state_invalid;  // the torques of the sides it touches hold (fault_hold)
  for (int s = 0; s < 2; ++s) side_commands(s, t, slots);
  neck_commands(t, slots);
  if (interlock_) ++counters_.interlock_cycles;
  if (config_.avoidance.enabled) {  // avoidance, on the commanded and the measured configuration
    write_config(q, config_buf_);
    geometry::forward_kinematics(*setup_.geometry, geo_meas_, config_buf_);
    geometry::check_interference(*setup_.geometry, geo_meas_, geometry::InterferenceOptions{config_.avoidance.d_slow + 0.01});
    const Avoidance::Result r = avoidance_.apply(
        config_.avoidance, config_.shaping, setup_.joints,
        AvoidanceNeck{std::span<const int>(setup_.neck.joints).first(static_cast<std::size_t>(setup_.neck.chain.n)),
                      config_.neck.max_acceleration},
        setup_.robot_to_config, config_buf_, interlock_, config_.period, commands_view(), state_finite ? &geo_meas_ : nullptr);
    for (int s = 0; s < kAvoidanceGroups; ++s) {
      counters_.stopped_cycles += r.stopped[s] ? 1 : 0;
      counters_.slowed_cycles += r.slowed[s] ? 1 : 0;
      counters_.avoidance_stops += r.newly_stopped[s] ? 1 : 0;
    }
  }
  // the torque laws, at the measured configuration (posed by avoidance where it ran)
  write_config(q, config_buf_);
  if (!config_.avoidance.enabled) geometry::forward_kinematics(*setup_.geometry, geo_meas_, config_buf_);
  for (int s = 0; s < 2; ++s) side_torques(s, q, qd, tau);
  neck_torques(q, qd, tau);
  finish_torques(tau);
  std::copy_n(tau_out_.begin(), std::min(tau_robot.size(), n_), tau_robot.begin());
  feedback_out(t, touch, slots);
  t_last_ = t;
}

void Controller::follow(double t, std::span<const double> q_robot, std::span<const double> qd_robot,
                        std::span<const double> q_cmd, std::span<const double> v_cmd, std::span<const double> a_cmd,
                        std::span<double> tau_robot) noexcept {
  ++counters_.cycles;
  const std::span<const double> q = extended(q_robot, q_in_), qd = extended(qd_robot, qd_in_);
  const std::size_t n = std::min({n_, q_cmd.size(), v_cmd.size(), a_cmd.size()});
  for (std::size_t i = 0; i < n; ++i) {
    q_prev_[i] = q_cmd_[i];
    v_prev_[i] = v_cmd_[i];
    q_cmd_[i] = target_[i] = q_cmd[i];
    v_cmd_[i] = v_cmd[i];
    a_cmd_[i] = a_cmd[i];
  }
  write_config(q, config_buf_);
  geometry::forward_kinematics(*setup_.geometry, geo_meas_, config_buf_);
  for (int s = 0; s < 2; ++s) side_torques(s, q, qd, tau_out_);
  neck_torques(q, qd, tau_out_);
  finish_torques(tau_out_);
  std::copy_n(tau_out_.begin(), std::min(tau_robot.size(), n_), tau_robot.begin());
  t_last_ = std::isfinite(t) ? t : t_last_;
}

void Controller::motor_commands(std::span<const double> q, std::span<const double> qd, std::span<const double> tau,
                                std::span<double> kp, std::span<double> kd, std::span<double> tau_ff) const noexcept {
  const std::size_t n = std::min({n_, q.size(), qd.size(), tau.size(), kp.size(), kd.size(), tau_ff.size()});
  for (std::size_t i = 0; i < n; ++i) {
    // the motors' gains within their caps (TorqueConfig::motor_kp_max): what the law's gains
    // have beyond them acts through the feed-forward, evaluated at each measured state
    double p = std::min(pd_kp_[i], config_.torque.motor_kp_max), d = std::min(pd_kd_[i], config_.torque.motor_kd_max);
    double ff = tau[i] - p * (q_cmd_[i] - q[i]) - d * (v_cmd_[i] - qd[i]);
    if (!std::isfinite(ff) || !std::isfinite(p) || !std::isfinite(d) || p < 0.0 || d < 0.0) {
      p = d = 0.0;  // a measurement that is not finite: the torque alone (finite: finish_torques)
      ff = tau[i];
    }
    kp[i] = p;
    kd[i] = d;
    tau_ff[i] = ff;
  }
}

void Controller::neck_commands(double t, OperatorSlots& slots) noexcept {
  const NeckSetup& N = setup_.neck;
  if (N.chain.n == 0) return;
  const bool following = read_head(config_.neck, config_.filter, config_.mode.stale_hold, config_.mode.stale_stop, N.chain,
                                   slots.head, t, neck_, counters_.head);
  const double ramp = velocity_ramp(config_.shaping, t, std::max(t_engage_, neck_.t_ramp));
  const double w = 2.0 * std::numbers::pi * config_.shaping.shaping_hz;
  for (int k = 0; k < N.chain.n; ++k) {
    const int i = N.joints[k];
    q_prev_[i] = q_cmd_[i];
    v_prev_[i] = v_cmd_[i];
    // the interlock, like a stale input, brings the neck to rest where it is commanded
    target_[i] = within_limits(config_.shaping, setup_.joint_info[i], following && !interlock_ ? neck_.theta[k] : q_cmd_[i]);
    tvel_[i] = 0.0;
    shape_joint(target_[i], 0.0, q_cmd_[i], v_cmd_[i], a_cmd_[i], w, std::max(ramp * config_.neck.max_velocity, 1e-6),
                config_.neck.max_acceleration, config_.period);
  }
}

void Controller::neck_torques(std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept {
  const NeckSetup& N = setup_.neck;
  const NeckConfig& c = config_.neck;
  bool finite = true;
  for (int k = 0; k < N.chain.n; ++k) {
    const int i = N.joints[k], g = neck_geometry_joint_[k];
    // the head's weight held by the geometric model's gravity torque at the measured configuration
    const double hold = g >= 0 ? geometry::subtree_gravity_torque(*setup_.geometry, geo_meas_, g) : 0.0;
    tau[i] = hold + servo(c.kp, c.kd, q_cmd_[i] - q[i], v_cmd_[i] - qd[i]);
    pd_kp_[i] = c.kp;
    pd_kd_[i] = c.kd;
    finite = finite && std::isfinite(tau[i]) && std::isfinite(q_cmd_[i]) && std::isfinite(v_cmd_[i]) && std::isfinite(a_cmd_[i]);
  }
  if (finite) {
    neck_faulted_ = false;
    return;
  }
  // a NaN is never sent: the neck holds where it is measured (else at its last finite command),
  // the head's weight held there (the geometric model posed at the held configuration); a joint
  // whose torque is still not finite keeps its last finite one
  if (!neck_faulted_) ++counters_.command_faults;
  neck_faulted_ = true;
  for (int k = 0; k < N.chain.n; ++k) {
    const int i = N.joints[k];
    const auto& ji = setup_.joint_info[i];
    counters_.nan_commands += std::isfinite(tau[i]) ? 0 : 1;
    const bool measured = std::isfinite(q[i]) && std::isfinite(qd[i]);
    q_cmd_[i] = target_[i] = std::clamp(measured ? q[i] : q_safe_[i], ji.lower, ji.upper);
    v_cmd_[i] = a_cmd_[i] = tvel_[i] = 0.0;
    neck_.theta[k] = q_cmd_[i];
  }
  geometry::GeometryData& held = avoidance_.predicted();  // a scratch workspace now (avoidance has run)
  write_config(q_cmd_, config_buf_);
  geometry::forward_kinematics(*setup_.geometry, held, config_buf_);
  for (int k = 0; k < N.chain.n; ++k) {
    const int i = N.joints[k], g = neck_geometry_joint_[k];
    const bool measured = std::isfinite(q[i]) && std::isfinite(qd[i]);
    const double hold = g >= 0 ? geometry::subtree_gravity_torque(*setup_.geometry, held, g) : 0.0;
    const double t = hold + (measured ? servo(c.kp, c.kd, q_cmd_[i] - q[i], -qd[i]) : 0.0);
    tau[i] = std::isfinite(t) ? t : tau_prev_[i];
    pd_kp_[i] = pd_kd_[i] = 0.0;  // holding: a torque law
  }
  neck_.t_ramp = t_last_;  // following again starts from rest, its velocity ramped
}

void Controller::feedback_out(double t, std::span<const double> touch, OperatorSlots& slots) noexcept {
  // force feedback from the fingertips, back to the operator's glove every cycle
  for (int s = 0; s < 2; ++s) {
    std::array<double, hand::kFingers> f{};
    const auto& idx = setup_.touch[s];
    for (int k = 0; k < hand::kFingers; ++k) f[k] = idx[k] >= 0 && idx[k] < static_cast<int>(touch.size()) ? touch[idx[k]] : 0.0;
    const int pi = idx[hand::kFingers];
    const double palm = pi >= 0 && pi < static_cast<int>(touch.size()) ? touch[pi] : 0.0;
    slots.feedback[s].write(feedback_[s].update(t, config_.period, f, palm, config_.feedback));
  }
}

double Controller::wrist_yaw_braking_torque(int s, const Vec6& a_arm) const noexcept {
  // the arm's deceleration would otherwise whip the hand round the soft wrist yaw
  if (yaw_joint_[s] < 0) return 0.0;
  return geometry::subtree_holding_torque(*setup_.geometry, geo_meas_, yaw_joint_[s], s == 0 ? Side::kRight : Side::kLeft, a_arm);
}

void Controller::set_interlock(bool engaged) noexcept {
  if (engaged && !interlock_) {
    ++counters_.interlocks;
    interlock_since_ = t_last_;
    for (auto& sd : side_) sd.brake.braking = false;
  }
  if (!engaged && interlock_ && t_last_ - interlock_since_ > config_.interlock.short_duration) {
    // stopped for long: the operator may be far from where the arms stopped, catch up gently
    for (auto& sd : side_) sd.mode.t_ramp = t_last_;
    neck_.t_ramp = t_last_;  // and the head likewise
  }
  interlock_ = engaged;
}

void Controller::arm_torques(int s, const ArmDynamics& d, std::span<const double> q, std::span<const double> qd,
                             std::span<double> tau) noexcept {
  SideState& sd = side_[s];
  const auto& J = setup_.joints[s];
  Vec6 t_arm;
  if (interlock_) {
    const double yaw_hold0 = sd.brake.braking ? 0.0 : wrist_yaw_braking_torque(s, Vec6::Zero());
    CommandVectors cmd = commands_view();
    t_arm = brake_arm(config_.interlock, sd.brake, d, J,
                      BrakeInputs{q, qd, tau_prev_, brake_limit_[s], kp_brake_, kd_brake_, yaw_hold0}, config_.period, cmd);
  } else {
    ArmErrors x;
    for (int k = 0; k < kArmDof; ++k) {
      x.e[k] = q_cmd_[J[k]] - q[J[k]];
      x.ed[k] = v_cmd_[J[k]] - qd[J[k]];
      x.acc[k] = a_cmd_[J[k]];
    }
    // computed torque: the mass properties set the gains (the seed's claim 2), or the fixed baseline
    const bool scheduled = config_.torque.gains == Gains::kScheduled;
    t_arm = scheduled ? scheduled_torque(config_.torque, kp_, kd_, d, x) : fixed_torque(fixed_kp_[s], fixed_kd_[s], d, x);
    for (int k = 0; k < kArmDof; ++k) {  // the law's own diagonal, for motors with their own PD
      pd_kp_[J[k]] = scheduled ? kp_ * d.mp.M(k, k) : fixed_kp_[s][k];
      pd_kd_[J[k]] = scheduled ? kd_ * d.mp.M(k, k) : fixed_kd_[s][k];
    }
  }
  if (interlock_) {
    for (int k = 0; k < kArmDof; ++k) pd_kp_[J[k]] = pd_kd_[J[k]] = 0.0;  // the brake is a torque law
  }
  for (int k = 0; k < kArmDof; ++k) tau[J[k]] = t_arm[k];
  if (config_.interlock.stop_within > 0) {
    // how hard this arm could brake now along its commanded direction (the next cycle's speed limit)
    Vec6 u;
    for (int k = 0; k < kArmDof; ++k) u[k] = v_cmd_[J[k]];
    sd.brake.stop_alpha = stop_deceleration(config_.interlock, d, u, brake_limit_[s]);
  }
}

void Controller::side_torques(int s, std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept {
  const auto& G = *setup_.geometry;
  const auto& J = setup_.joints[s];
  const Side side = s == 0 ? Side::kRight : Side::kLeft;
  const geometry::ArmMassProperties mp = geometry::arm_mass_properties(G, geo_meas_, side);
  Vec6 vel;
  for (int k = 0; k < kArmDof; ++k) vel[k] = qd[J[k]];
  // Coriolis and centrifugal torques, once for every law that needs them
  const bool need_h = interlock_ || config_.torque.gains == Gains::kScheduled || config_.interlock.stop_within > 0;
  const Vec6 h = need_h ? geometry::arm_coriolis(G, geo_meas_, side, vel) : Vec6::Zero();
  arm_torques(s, ArmDynamics{mp, h}, q, qd, tau);
  const auto& tc = config_.torque;
  const int yaw = J[kArmDof];
  if (interlock_) {
    // braking: the wrist yaw holds its hand's weight and is a damper while the arm
    // decelerates, then holds where it is (its soft servo would take the arm's whip as a
    // position error and creep back for tens of ms); its torque moves there within the rise
    const BrakeState& b = side_[s].brake;
    bool arm_moving = false;
    for (int k = 0; k < kArmDof; ++k) arm_moving = arm_moving || v_cmd_[J[k]] != 0.0;
    if (arm_moving) {
      q_cmd_[yaw] = q[yaw];
      v_cmd_[yaw] = 0.0;
    }
    tau[yaw] = wrist_yaw_braking_torque(s, b.a_brake) + b.fade * b.yaw_offset + tc.wrist_yaw_kp * (q_cmd_[yaw] - q[yaw]) +
               config_.interlock.wrist_yaw_damping * tc.wrist_yaw_kd * (v_cmd_[yaw] - qd[yaw]);
    pd_kp_[yaw] = tc.wrist_yaw_kp;
    pd_kd_[yaw] = config_.interlock.wrist_yaw_damping * tc.wrist_yaw_kd;
  } else {
    tau[yaw] = servo(tc.wrist_yaw_kp, tc.wrist_yaw_kd, q_cmd_[yaw] - q[yaw], v_cmd_[yaw] - qd[yaw]);
    pd_kp_[yaw] = tc.wrist_yaw_kp;
    pd_kd_[yaw] = tc.wrist_yaw_kd;
  }
  for (int k = kArmDof + 1; k < kSideJoints; ++k) {
    const int i = J[k];
    tau[i] = servo(tc.finger_kp, tc.finger_kd, q_cmd_[i] - q[i], v_cmd_[i] - qd[i]);
    pd_kp_[i] = tc.finger_kp;
    pd_kd_[i] = tc.finger_kd;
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
    for (int k = 0; k < kSideJoints; ++k) pd_kp_[J[k]] = pd_kd_[J[k]] = 0.0;  // holding: a torque law
  }
}

void Controller::finish_torques(std::span<double> tau) noexcept {
  const std::size_t n = std::min(tau.size(), q_cmd_.size());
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

void Controller::fault_hold(int s, std::span<const double> q, std::span<const double> qd, std::span<double> tau) noexcept {
  SideState& sd = side_[s];
  const auto& J = setup_.joints[s];
  if (!sd.faulted) {  // an episode: counted once, latched after fault_latch of them
    sd.faulted = true;
    ++counters_.command_faults;
    if (++sd.fault_episodes >= config_.mode.fault_latch) sd.mode.latched = true;
  }
  if (sd.mode.mode != SideMode::kSafeStop) ++counters_.safe_stops;
  sd.mode.mode = SideMode::kSafeStop;
  restart_resume(sd.mode);
  sd.brake.braking = false;  // under the interlock, braking restarts from the measured state
  for (int k = 0; k < kSideJoints; ++k) {
    const int i = J[k];
    const auto& ji = setup_.joint_info[i];
    const bool measured = std::isfinite(q[i]) && std::isfinite(qd[i]);
    // where to hold: the measured position, else the last finite command (never an arbitrary 0)
    const double hold = std::clamp(measured ? q[i] : q_safe_[i], ji.lower, ji.upper);
    q_cmd_[i] = target_[i] = hold;
    // a moving joint keeps its velocity as the start of the stop, so that the next cycles
    // decelerate it within the acceleration limits instead of at the effort limit
    const double vmax = k < kArmDof ? config_.shaping.arm_max_velocity : config_.shaping.hand_max_velocity;
    v_cmd_[i] = measured ? std::clamp(qd[i], -vmax, vmax) : 0.0;
    a_cmd_[i] = tvel_[i] = 0.0;
  }
  ArmAngles held{};
  for (int k = 0; k < kArmDof; ++k) held[k] = q_cmd_[J[k]];
  reset_solver(sd.arm, held);
  for (int k = 0; k < kArmDof; ++k) sd.arm.q[k] = held[k];
  sd.arm.v.fill(0.0);
  for (int k = 0; k < kGloveValues; ++k) sd.glove.target[k] = q_cmd_[J[glove_joint(k)]];
  sd.glove.velocity.fill(0.0);
  // gravity where the arm is held (the measured configuration may be what is broken)
  geometry::GeometryData& held_geometry = avoidance_.predicted();  // a scratch workspace now (avoidance has run)
  write_config(q_cmd_, config_buf_);
  geometry::forward_kinematics(*setup_.geometry, held_geometry, config_buf_);
  const geometry::ArmMassProperties mp =
      geometry::arm_mass_properties(*setup_.geometry, held_geometry, s == 0 ? Side::kRight : Side::kLeft);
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
      t = servo(config_.torque.wrist_yaw_kp, config_.torque.wrist_yaw_kd, e, v_cmd_[i] - qd[i]);
    } else {
      t = servo(config_.torque.finger_kp, config_.torque.finger_kd, e, v_cmd_[i] - qd[i]);
    }
    tau[i] = std::isfinite(t) ? t : tau_prev_[i];
  }
}

}  // namespace ulna::control
