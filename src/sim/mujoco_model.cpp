#include "sim/mujoco_model.hpp"

#include "sim/guarded_load.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>

namespace ulna::sim {
namespace {

std::mutex g_warning_mutex;
std::vector<std::string>* g_warnings = nullptr;

void collect_warning(const char* msg) {
  if (g_warnings) g_warnings->emplace_back(msg);
}

std::string side_name(Side s) { return std::string(to_string(s)); }

}  // namespace

ModelPtr load_model(const std::string& path, std::vector<std::string>* warnings) {
  vet_model_file(path);  // in a bounded child first: a crafted or huge model fails there (guarded_load.hpp)
  std::vector<std::string> local;
  char error[1024] = "";
  mjModel* m = nullptr;
  {
    std::lock_guard<std::mutex> lock(g_warning_mutex);
    auto* previous = mju_user_warning;
    g_warnings = &local;
    mju_user_warning = collect_warning;
    m = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
    mju_user_warning = previous;
    g_warnings = nullptr;
  }
  if (!m) throw std::runtime_error("cannot load model " + path + ": " + error);
  if (error[0] != '\0') local.emplace_back(error);  // MuJoCo puts compiler warnings here
  if (warnings) warnings->insert(warnings->end(), local.begin(), local.end());
  return ModelPtr(m);
}

std::string default_model_path() {
  namespace fs = std::filesystem;
  if (const char* dir = std::getenv("ULNA_MODEL_DIR")) return (fs::path(dir) / "scene.xml").string();
  if (fs::exists("models/scene.xml")) return "models/scene.xml";
#ifdef ULNA_INSTALLED_MODEL_DIR
  if (fs::exists(fs::path(ULNA_INSTALLED_MODEL_DIR) / "scene.xml")) {
    return (fs::path(ULNA_INSTALLED_MODEL_DIR) / "scene.xml").string();
  }
#endif
#ifdef ULNA_SOURCE_MODEL_DIR
  return (fs::path(ULNA_SOURCE_MODEL_DIR) / "scene.xml").string();
#else
  return "models/scene.xml";
#endif
}

std::string bundled_model_path(const std::string& robot) {
  return (std::filesystem::path(default_model_path()).parent_path() / robot / "scene.xml").string();
}

std::string joint_name(const mjModel* m, int joint) {
  const char* n = mj_id2name(m, mjOBJ_JOINT, joint);
  return n ? std::string(n) : "joint" + std::to_string(joint);
}

int require_id(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    const char* kind = type == mjOBJ_JOINT    ? "joint"
                       : type == mjOBJ_BODY   ? "body"
                       : type == mjOBJ_GEOM   ? "geom"
                       : type == mjOBJ_SITE   ? "site"
                       : type == mjOBJ_CAMERA ? "camera"
                       : type == mjOBJ_SENSOR ? "sensor"
                                              : "object";
    throw std::runtime_error(std::string("the model has no ") + kind + " named \"" + name + "\"");
  }
  return id;
}

namespace {

/// The body named "torso", else the top-level body (a child of the world) with the most
/// actuated hinge joints below it; -1 when there is none.
int find_robot_root(const mjModel* m) noexcept {
  const int torso = mj_name2id(m, mjOBJ_BODY, "torso");
  if (torso >= 0) return torso;
  int best = -1, best_count = 0;
  for (int root = 1; root < m->nbody; ++root) {
    if (m->body_parentid[root] != 0) continue;
    int count = 0;
    for (int a = 0; a < m->nu; ++a) {
      if (m->actuator_trntype[a] != mjTRN_JOINT) continue;
      const int j = m->actuator_trnid[2 * a];
      if (j >= 0 && m->jnt_type[j] == mjJNT_HINGE && m->body_rootid[m->jnt_bodyid[j]] == root) ++count;
    }
    if (count > best_count) {
      best = root;
      best_count = count;
    }
  }
  return best;
}

/// True when body b is `root` or below it.
bool below(const mjModel* m, int b, int root) noexcept {
  while (b > 0) {
    if (b == root) return true;
    b = m->body_parentid[b];
  }
  return false;
}

}  // namespace

int robot_root_body(const mjModel* m) {
  const int root = find_robot_root(m);
  if (root < 0) throw std::runtime_error("the model has no robot: no body named \"torso\" and no actuated hinge joint");
  return root;
}

bool is_robot_body(const mjModel* m, int b) noexcept { return below(m, b, find_robot_root(m)); }

std::vector<char> robot_bodies(const mjModel* m) {
  const int root = find_robot_root(m);
  std::vector<char> out(static_cast<std::size_t>(m->nbody));
  for (int b = 0; b < m->nbody; ++b) out[static_cast<std::size_t>(b)] = below(m, b, root) ? 1 : 0;
  return out;
}

ArmModel arm_model(const mjModel* m, Side side) {
  const std::string s = side_name(side);
  ArmModel a;
  a.side = side;
  a.params.side = side;
  a.upper_arm_body = require_id(m, mjOBJ_BODY, s + "_upper_arm");
  a.forearm_body = require_id(m, mjOBJ_BODY, s + "_forearm");
  a.hand_body = require_id(m, mjOBJ_BODY, s + "_hand");
  for (int i = 0; i < kArmDof; ++i) {
    a.joint_ids[i] = require_id(m, mjOBJ_JOINT, s + "_" + std::string(kArmJointSuffix[i]));
  }
  a.wrist_yaw_id = mj_name2id(m, mjOBJ_JOINT, (s + "_wrist_yaw").c_str());

  auto fail = [&](const std::string& why) {
    throw std::runtime_error("the model's " + s + " arm is not the seed's arm: " + why);
  };
  // Shoulder: the upper-arm body frame is the shoulder frame (base axes, no rotation).
  mjData* d = mj_makeData(m);
  mj_resetData(m, d);
  mj_kinematics(m, d);
  const double* xq = d->xquat + 4 * a.upper_arm_body;
  const bool aligned = std::abs(std::abs(xq[0]) - 1.0) < 1e-12;
  a.p_BS_B = Eigen::Vector3d(d->xpos[3 * a.upper_arm_body], d->xpos[3 * a.upper_arm_body + 1], d->xpos[3 * a.upper_arm_body + 2]);
  const int root = robot_root_body(m);
  a.p_BS_B -= Eigen::Vector3d(d->xpos[3 * root], d->xpos[3 * root + 1], d->xpos[3 * root + 2]);
  mj_deleteData(d);
  if (!aligned) fail(s + "_upper_arm is rotated at q = 0; its frame must have the base axes");

  // Links along -z: the elbow e1 below the shoulder, the wrist e2 below the elbow.
  auto offset_along_minus_z = [&](int body, const char* what) {
    const double* p = m->body_pos + 3 * body;
    const double* q = m->body_quat + 4 * body;
    if (std::abs(p[0]) > 1e-12 || std::abs(p[1]) > 1e-12 || !(p[2] < 0) || std::abs(q[0] - 1.0) > 1e-12) {
      fail(std::string(what) + " must sit on the parent's -z axis with no rotation");
    }
    return -p[2];
  };
  a.params.upper_arm = offset_along_minus_z(a.forearm_body, "the elbow (forearm body)");
  a.params.forearm = offset_along_minus_z(a.hand_body, "the wrist (hand body)");

  // Joint order, bodies, axes (mirrored on the left: -M a), hinge type, anchors at the body origin.
  const double m_sign = side == Side::kRight ? 1.0 : -1.0;
  const std::array<std::array<double, 3>, kArmDof> axes = {
      {{0, 1, 0}, {m_sign, 0, 0}, {0, 0, m_sign}, {0, 1, 0}, {0, 0, m_sign}, {0, 1, 0}}};
  const std::array<int, kArmDof> bodies = {a.upper_arm_body, a.upper_arm_body, a.upper_arm_body,
                                           a.forearm_body,   a.forearm_body,   a.hand_body};
  int previous_qpos = -1;
  for (int i = 0; i < kArmDof; ++i) {
    const int j = a.joint_ids[i];
    const std::string jn = s + "_" + std::string(kArmJointSuffix[i]);
    if (m->jnt_type[j] != mjJNT_HINGE) fail(jn + " is not a hinge");
    if (m->jnt_bodyid[j] != bodies[i]) fail(jn + " is not in the expected body");
    if (m->jnt_qposadr[j] <= previous_qpos) fail(jn + " is out of order");
    previous_qpos = m->jnt_qposadr[j];
    for (int k = 0; k < 3; ++k) {
      if (std::abs(m->jnt_axis[3 * j + k] - axes[i][k]) > 1e-12) fail(jn + " has the wrong axis");
      if (std::abs(m->jnt_pos[3 * j + k]) > 1e-12) fail(jn + " is not at its body's origin");
    }
    if (m->jnt_limited[j]) {
      a.params.limits.lower[i] = m->jnt_range[2 * j];
      a.params.limits.upper[i] = m->jnt_range[2 * j + 1];
    }
  }
  return a;
}

RobotJoints robot_joints(const mjModel* m) {
  RobotJoints r;
  const std::vector<char> robot_body = robot_bodies(m);
  for (int a = 0; a < m->nu; ++a) {  // hinge joints with a motor, in actuator order
    if (m->actuator_trntype[a] != mjTRN_JOINT) continue;
    const int j = m->actuator_trnid[2 * a];
    if (m->jnt_type[j] != mjJNT_HINGE || !robot_body[m->jnt_bodyid[j]]) continue;
    JointInfo ji;
    ji.name = joint_name(m, j);
    ji.lower = m->jnt_limited[j] ? m->jnt_range[2 * j] : -1e10;
    ji.upper = m->jnt_limited[j] ? m->jnt_range[2 * j + 1] : 1e10;
    const double gear = m->actuator_gear[6 * a];
    ji.effort_limit =
        m->actuator_ctrllimited[a]
            ? std::max(std::abs(m->actuator_ctrlrange[2 * a]), std::abs(m->actuator_ctrlrange[2 * a + 1])) * std::abs(gear)
            : 1e10;
    r.info.joints.push_back(ji);
    r.joint_id.push_back(j);
    r.qpos_adr.push_back(m->jnt_qposadr[j]);
    r.dof_adr.push_back(m->jnt_dofadr[j]);
    r.actuator.push_back(a);
  }
  if (r.info.joints.empty()) throw std::runtime_error("the model has no actuated robot joints");
  for (int s = 0; s < m->nsensor; ++s) {
    if (m->sensor_type[s] != mjSENS_TOUCH) continue;
    r.info.touch_sensors.emplace_back(mj_id2name(m, mjOBJ_SENSOR, s));
    r.touch_adr.push_back(m->sensor_adr[s]);
  }
  for (int c = 0; c < m->ncam; ++c) {
    r.info.cameras.emplace_back(mj_id2name(m, mjOBJ_CAMERA, c));
    r.camera_id.push_back(c);
  }
  return r;
}

}  // namespace ulna::sim
