#include "sim/geometry_from_mujoco.hpp"

#include <map>
#include <optional>
#include <stdexcept>
#include <string>

#include "sim/arm_chain_mujoco.hpp"
#include "sim/mujoco_model.hpp"

namespace ulna::sim {
namespace {

Eigen::Matrix3d quat_matrix(const double* q) {
  double R[9];
  mju_quat2Mat(R, q);
  Eigen::Matrix3d M;
  M << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  return M;
}

using geometry::GeometryModel;
using geometry::Part;

/// Body b's hinge joints, appended to g.joints (for the body g.bodies will hold next).
void add_joints(const mjModel* m, int b, GeometryModel& g) {
  for (int k = 0; k < m->body_jntnum[b]; ++k) {
    const int j = m->body_jntadr[b] + k;
    if (m->jnt_type[j] != mjJNT_HINGE) {
      throw std::runtime_error("robot joint " + joint_name(m, j) + " is not a hinge");
    }
    GeometryModel::Joint joint;
    joint.name = joint_name(m, j);
    joint.body = static_cast<int>(g.bodies.size());
    joint.axis = Eigen::Vector3d(m->jnt_axis[3 * j], m->jnt_axis[3 * j + 1], m->jnt_axis[3 * j + 2]).normalized();
    joint.anchor = Eigen::Vector3d(m->jnt_pos[3 * j], m->jnt_pos[3 * j + 1], m->jnt_pos[3 * j + 2]);
    joint.qpos = m->jnt_qposadr[j];
    joint.armature = m->dof_armature[m->jnt_dofadr[j]];
    g.joints.push_back(joint);
  }
}

/// Part and side of body b: the hand is the subtree of the hand's body (the wrist pitch's), the
/// arm the rest of the subtree of the arm's first body.
void assign_part(const mjModel* m, int b, int torso, const std::array<ArmModel, 2>& arms, GeometryModel::Body& body) {
  for (int a = b; a > 0 && a != torso; a = m->body_parentid[a]) {
    for (int side = 0; side < 2; ++side) {
      if (a == arms[side].hand_body) body.part = Part::kHand, body.side = side;
      if (a == arms[side].upper_arm_body && body.part != Part::kHand && body.side < 0) body.part = Part::kArm, body.side = side;
    }
    if (body.part == Part::kHand) break;
  }
}

/// Bodies: the torso's subtree, in MuJoCo's (depth-first) order, with their joints. Returns
/// MuJoCo body id -> ours.
std::map<int, int> add_bodies(const mjModel* m, int torso, const std::array<ArmModel, 2>& arms, GeometryModel& g) {
  std::map<int, int> index;
  for (int b = torso; b < m->nbody; ++b) {
    if (b != torso && !index.count(m->body_parentid[b])) continue;
    GeometryModel::Body body;
    body.name = mj_id2name(m, mjOBJ_BODY, b);
    body.parent = b == torso ? -1 : index.at(m->body_parentid[b]);
    if (b == torso && m->body_parentid[b] != 0) throw std::runtime_error("the torso must be a child of the world body");
    body.pos = Eigen::Vector3d(m->body_pos[3 * b], m->body_pos[3 * b + 1], m->body_pos[3 * b + 2]);
    body.R = quat_matrix(m->body_quat + 4 * b);
    body.mass = m->body_mass[b];
    body.com = Eigen::Vector3d(m->body_ipos[3 * b], m->body_ipos[3 * b + 1], m->body_ipos[3 * b + 2]);
    const Eigen::Matrix3d Ri = quat_matrix(m->body_iquat + 4 * b);
    body.inertia = Ri *
                   Eigen::Vector3d(m->body_inertia[3 * b], m->body_inertia[3 * b + 1], m->body_inertia[3 * b + 2]).asDiagonal() *
                   Ri.transpose();
    body.first_joint = static_cast<int>(g.joints.size());
    add_joints(m, b, g);
    body.joint_count = m->body_jntnum[b];
    assign_part(m, b, torso, arms, body);
    index[b] = static_cast<int>(g.bodies.size());
    g.bodies.push_back(body);
  }
  return index;
}

/// Geoms of the robot bodies (index: MuJoCo body id -> ours). Returns MuJoCo geom id -> ours.
std::map<int, int> add_geoms(const mjModel* m, const std::map<int, int>& index, GeometryModel& g) {
  std::map<int, int> geom_index;
  for (int gi = 0; gi < m->ngeom; ++gi) {
    auto it = index.find(m->geom_bodyid[gi]);
    if (it == index.end()) continue;
    GeometryModel::Geom geom;
    const char* name = mj_id2name(m, mjOBJ_GEOM, gi);
    geom.name = name ? name : "geom" + std::to_string(gi);
    geom.body = it->second;
    switch (m->geom_type[gi]) {
      case mjGEOM_SPHERE:
        geom.shape.type = geometry::ShapeType::kSphere;
        break;
      case mjGEOM_CAPSULE:
        geom.shape.type = geometry::ShapeType::kCapsule;
        break;
      case mjGEOM_BOX:
        geom.shape.type = geometry::ShapeType::kBox;
        break;
      default:
        throw std::runtime_error("robot geom " + geom.name + ": the geometric simulator takes spheres, capsules and boxes");
    }
    geom.shape.size = Eigen::Vector3d(m->geom_size[3 * gi], m->geom_size[3 * gi + 1], m->geom_size[3 * gi + 2]);
    geom.shape.p = Eigen::Vector3d(m->geom_pos[3 * gi], m->geom_pos[3 * gi + 1], m->geom_pos[3 * gi + 2]);
    geom.shape.R = quat_matrix(m->geom_quat + 4 * gi);
    geom.bounding_radius = geometry::bounding_radius(geom.shape);
    geom_index[gi] = static_cast<int>(g.geoms.size());
    g.geoms.push_back(geom);
  }
  return geom_index;
}

/// True when the model excludes the pair of bodies b1, b2 (an <exclude>).
bool excluded(const mjModel* m, int b1, int b2) {
  // MuJoCo: exclude_signature = (body1 + 1) << 16 + body2 + 1
  const int sig1 = ((b1 + 1) << 16) + b2 + 1, sig2 = ((b2 + 1) << 16) + b1 + 1;
  for (int e = 0; e < m->nexclude; ++e) {
    if (m->exclude_signature[e] == sig1 || m->exclude_signature[e] == sig2) return true;
  }
  return false;
}

/// The seed's category of a pair of bodies' geoms; none for a pair the seed does not check (the
/// body with itself, an arm or a hand with its own side's).
std::optional<geometry::Category> pair_category(const GeometryModel::Body& A, const GeometryModel::Body& B) {
  if (A.part == Part::kBody || B.part == Part::kBody) {
    if (A.part == Part::kBody && B.part == Part::kBody) return std::nullopt;
    return geometry::Category::kBody;
  }
  if (A.part == Part::kArm && B.part == Part::kArm) {
    if (A.side == B.side) return std::nullopt;
    return geometry::Category::kArmArm;
  }
  if (A.part == Part::kHand && B.part == Part::kHand) {
    if (A.side == B.side) return std::nullopt;
    return geometry::Category::kHandHand;
  }
  return geometry::Category::kArmHand;
}

/// Pairs MuJoCo would collide, by the seed's categories.
void add_pairs(const mjModel* m, const std::map<int, int>& geom_index, GeometryModel& g) {
  for (const auto& [ga, ia] : geom_index) {
    for (const auto& [gb, ib] : geom_index) {
      if (gb <= ga) continue;
      const int b1 = m->geom_bodyid[ga], b2 = m->geom_bodyid[gb];
      if (b1 == b2 || m->body_weldid[b1] == m->body_weldid[b2]) continue;
      const bool parent_child = m->body_parentid[b1] == b2 || m->body_parentid[b2] == b1;
      const int parent = m->body_parentid[b1] == b2 ? b2 : b1;
      if (parent_child && m->body_weldid[parent] != 0) continue;  // MuJoCo's filterparent
      if (!((m->geom_contype[ga] & m->geom_conaffinity[gb]) || (m->geom_contype[gb] & m->geom_conaffinity[ga]))) continue;
      if (excluded(m, b1, b2)) continue;
      const auto c = pair_category(g.bodies[g.geoms[ia].body], g.bodies[g.geoms[ib].body]);
      if (!c) continue;
      g.pairs.push_back({ia, ib, *c});
    }
  }
}

/// The arms' joints and bodies, by our indices.
void add_arms(const mjModel* m, const std::array<ArmModel, 2>& arms, const std::map<int, int>& index, GeometryModel& g) {
  for (int side = 0; side < 2; ++side) {
    const ArmModel& am = arms[side];
    auto& arm = g.arms[side];
    for (int k = 0; k < kArmDof; ++k) {
      arm.joints[k] = am.joint_ids[k] >= 0 ? g.joint_index(joint_name(m, am.joint_ids[k])) : -1;
    }
    arm.upper_arm = index.at(am.upper_arm_body);
    arm.forearm = index.at(am.forearm_body);
    arm.hand = am.hand_body >= 0 ? index.at(am.hand_body) : -1;
  }
}

/// Drops the pairs in contact over the whole joint range (sampled `samples` times).
void exclude_touching_pairs(const mjModel* m, GeometryModel& g, int samples) {
  std::vector<double> lo = default_configuration(m), hi = lo;
  for (const auto& j : g.joints) {
    const int mj = mj_name2id(m, mjOBJ_JOINT, j.name.c_str());
    if (m->jnt_limited[mj]) {
      lo[j.qpos] = m->jnt_range[2 * mj];
      hi[j.qpos] = m->jnt_range[2 * mj + 1];
    }
  }
  geometry::exclude_always_touching(g, lo, hi, samples);
}

}  // namespace

std::vector<double> default_configuration(const mjModel* m) { return std::vector<double>(m->qpos0, m->qpos0 + m->nq); }

geometry::GeometryModel geometry_model_from_mujoco(const mjModel* m, int always_touching_samples) {
  GeometryModel g;
  g.nq = m->nq;
  g.gravity = Eigen::Vector3d(m->opt.gravity[0], m->opt.gravity[1], m->opt.gravity[2]);
  const int torso = robot_root_body(m);
  const std::array<ArmModel, 2> arms = robot_arm_models(m);
  const std::map<int, int> index = add_bodies(m, torso, arms, g);  // MuJoCo body id -> ours
  const std::map<int, int> geom_index = add_geoms(m, index, g);    // MuJoCo geom id -> ours
  add_pairs(m, geom_index, g);
  add_arms(m, arms, index, g);
  g.finalize();
  if (always_touching_samples > 0) exclude_touching_pairs(m, g, always_touching_samples);
  return g;
}

}  // namespace ulna::sim
