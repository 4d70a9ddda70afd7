#include "sim/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/offscreen_renderer.hpp"

namespace ulna::sim {

SimRobot::SimRobot(const SimRobotOptions& options) : options_(options) {
  path_ = options.model_path.empty() ? default_model_path() : options.model_path;
  model_ = load_model(path_);
  data_ = DataPtr(mj_makeData(model_.get()));
  const mjModel* m = model_.get();
  const double ratio = options.control_period / m->opt.timestep;
  substeps_ = static_cast<int>(std::lround(ratio));
  if (substeps_ < 1 || std::abs(ratio - substeps_) > 1e-6) {
    throw std::runtime_error("control period " + std::to_string(options.control_period) +
                             " s is not a whole number of model timesteps (" + std::to_string(m->opt.timestep) + " s)");
  }
  info_.control_period = substeps_ * m->opt.timestep;

  robot_body_ = robot_bodies(m);
  RobotJoints rj;
  try {
    rj = robot_joints(m);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path_ + ": " + e.what());
  }
  rj.info.control_period = info_.control_period;
  info_ = std::move(rj.info);
  jnt_ = std::move(rj.joint_id);
  qadr_ = std::move(rj.qpos_adr);
  vadr_ = std::move(rj.dof_adr);
  act_ = std::move(rj.actuator);
  touch_adr_ = std::move(rj.touch_adr);
  cam_ = std::move(rj.camera_id);
  table_body_ = mj_name2id(m, mjOBJ_BODY, "table");
  for (int j = 0; j < m->njnt; ++j) {  // objects: every body with a free joint
    if (m->jnt_type[j] != mjJNT_FREE) continue;
    const int b = m->jnt_bodyid[j];
    const char* name = mj_id2name(m, mjOBJ_BODY, b);
    objects_.push_back({name ? name : "object", Eigen::Vector3d::Zero(), false});
    object_body_.push_back(b);
  }
  const std::size_t n = info_.joints.size();
  q_.assign(n, 0.0);
  qd_.assign(n, 0.0);
  tau_.assign(n, 0.0);
  q_target_.assign(n, 0.0);
  touch_.assign(touch_adr_.size(), 0.0);
  // Default servo: stiff enough to hold, damped near critically for the link inertia.
  kp_.resize(n);
  kd_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double tmax = info_.joints[i].effort_limit;
    kp_[i] = tmax >= 10 ? 400.0 : tmax >= 2 ? 60.0 : 2.0;
    kd_[i] = tmax >= 10 ? 20.0 : tmax >= 2 ? 2.0 : 0.02;
  }
  mj_forward(m, data_.get());
  read_state();
}

SimRobot::~SimRobot() = default;

void SimRobot::read_state() noexcept {
  const mjData* d = data_.get();
  for (std::size_t i = 0; i < q_.size(); ++i) {
    q_[i] = d->qpos[qadr_[i]];
    qd_[i] = d->qvel[vadr_[i]];
  }
  for (std::size_t k = 0; k < touch_.size(); ++k) touch_[k] = d->sensordata[touch_adr_[k]];
  for (std::size_t k = 0; k < objects_.size(); ++k) {
    const int b = object_body_[k];
    objects_[k].p_WO = Eigen::Vector3d(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
    objects_[k].touched = touches_body(b);
  }
}

void SimRobot::command_torques(std::span<const double> tau) noexcept {
  position_mode_ = false;
  const std::size_t n = std::min(tau.size(), tau_.size());
  for (std::size_t i = 0; i < n; ++i) {
    const double lim = info_.joints[i].effort_limit;
    tau_[i] = std::isfinite(tau[i]) ? std::clamp(tau[i], -lim, lim) : 0.0;
  }
}

void SimRobot::command_positions(std::span<const double> q) noexcept {
  position_mode_ = true;
  const std::size_t n = std::min(q.size(), q_target_.size());
  for (std::size_t i = 0; i < n; ++i) {
    const JointInfo& j = info_.joints[i];
    q_target_[i] = std::isfinite(q[i]) ? std::clamp(q[i], j.lower, j.upper) : q_[i];
  }
}

void SimRobot::step() noexcept {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int s = 0; s < substeps_; ++s) {
    for (std::size_t i = 0; i < act_.size(); ++i) {
      double u = tau_[i];
      if (position_mode_) {
        const double qi = d->qpos[qadr_[i]], vi = d->qvel[vadr_[i]];
        u = d->qfrc_bias[vadr_[i]] + kp_[i] * (q_target_[i] - qi) - kd_[i] * vi;
        const double lim = info_.joints[i].effort_limit;
        u = std::clamp(u, -lim, lim);
      }
      d->ctrl[act_[i]] = u / m->actuator_gear[6 * act_[i]];
    }
    mj_step(m, d);
  }
  read_state();
}

void SimRobot::set_joint_positions(std::span<const double> q) {
  mjData* d = data_.get();
  const std::size_t n = std::min(q.size(), q_.size());
  for (std::size_t i = 0; i < n; ++i) {
    d->qpos[qadr_[i]] = q[i];
    d->qvel[vadr_[i]] = 0.0;
    q_target_[i] = q[i];
  }
  mj_forward(model_.get(), d);
  read_state();
}

void SimRobot::set_state(std::span<const double> qpos, std::span<const double> qvel, double t) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  if (qpos.size() != static_cast<std::size_t>(m->nq) || qvel.size() != static_cast<std::size_t>(m->nv)) {
    throw std::invalid_argument("a state of " + std::to_string(qpos.size()) + " + " + std::to_string(qvel.size()) +
                                " values for a model with nq = " + std::to_string(m->nq) + ", nv = " + std::to_string(m->nv));
  }
  std::copy(qpos.begin(), qpos.end(), d->qpos);
  std::copy(qvel.begin(), qvel.end(), d->qvel);
  d->time = t;
  for (std::size_t i = 0; i < q_target_.size(); ++i) q_target_[i] = d->qpos[qadr_[i]];
  mj_forward(m, d);
  read_state();
}

bool SimRobot::touches_body(int body) const noexcept {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  for (int c = 0; c < d->ncon; ++c) {
    const int b1 = m->geom_bodyid[d->contact[c].geom1], b2 = m->geom_bodyid[d->contact[c].geom2];
    if ((b1 == body && robot_body_[b2]) || (b2 == body && robot_body_[b1])) return true;
  }
  return false;
}

bool SimRobot::is_self_contact(int c) const noexcept {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  const int b1 = m->geom_bodyid[d->contact[c].geom1], b2 = m->geom_bodyid[d->contact[c].geom2];
  return robot_body_[b1] && robot_body_[b2] && m->body_parentid[b1] != b2 && m->body_parentid[b2] != b1;
}

int SimRobot::self_contact_count() const noexcept {
  int count = 0;
  for (int c = 0; c < data_->ncon; ++c) count += is_self_contact(c) ? 1 : 0;
  return count;
}

void SimRobot::bias_torques(std::span<double> tau) const noexcept {
  const std::size_t n = std::min(tau.size(), vadr_.size());
  for (std::size_t i = 0; i < n; ++i) tau[i] = data_->qfrc_bias[vadr_[i]];
}

OffscreenRenderer* SimRobot::renderer(std::string* error) {
  if (!renderer_ && renderer_error_.empty()) {
    try {
      renderer_ = std::make_unique<OffscreenRenderer>(model_.get(), options_.image_width, options_.image_height);
    } catch (const std::exception& e) {
      renderer_error_ = e.what();
    }
  }
  if (!renderer_ && error) *error = renderer_error_;
  return renderer_.get();
}

bool SimRobot::render(std::string_view camera, Image& out, std::string* error) {
  const int id = mj_name2id(model_.get(), mjOBJ_CAMERA, std::string(camera).c_str());
  if (id < 0) {
    if (error) *error = "the model has no camera named \"" + std::string(camera) + "\"";
    return false;
  }
  OffscreenRenderer* r = renderer(error);
  if (!r) return false;
  r->render(data_.get(), id, out);
  return true;
}

bool SimRobot::render_stereo(Image& side_by_side, std::string* error) {
  const int l = mj_name2id(model_.get(), mjOBJ_CAMERA, "head_left");
  const int r = mj_name2id(model_.get(), mjOBJ_CAMERA, "head_right");
  if (l < 0 || r < 0) {
    if (error) *error = "the model has no head_left / head_right camera pair";
    return false;
  }
  OffscreenRenderer* ren = renderer(error);
  if (!ren) return false;
  ren->render_pair(data_.get(), l, r, side_by_side);
  return true;
}

}  // namespace ulna::sim
