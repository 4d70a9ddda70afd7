// The geometric simulator: configuration, mass properties, interference (seed 31c, 31d).
#include "ulna/geometry/geometry_sim.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace ulna::geometry {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;

inline Matrix3d axis_rotation(const Vector3d& k, double q) noexcept {
  const double c = std::cos(q), s = std::sin(q), t = 1.0 - c;
  Matrix3d R;
  R << c + k.x() * k.x() * t, k.x() * k.y() * t - k.z() * s, k.x() * k.z() * t + k.y() * s,  //
      k.y() * k.x() * t + k.z() * s, c + k.y() * k.y() * t, k.y() * k.z() * t - k.x() * s,   //
      k.z() * k.x() * t - k.y() * s, k.z() * k.y() * t + k.x() * s, c + k.z() * k.z() * t;
  return R;
}

/// A rigid composite: mass, first moment sum(m c), second moment about the origin of B.
struct Composite {
  double m = 0.0;
  Vector3d h = Vector3d::Zero();
  Matrix3d J = Matrix3d::Zero();

  void add_body(const GeometryModel::Body& b, const Matrix3d& R, const Vector3d& p) noexcept {
    if (b.mass <= 0.0) return;
    const Vector3d c = p + R * b.com;
    m += b.mass;
    h += b.mass * c;
    J += R * b.inertia * R.transpose() + b.mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
  }
  void add(const Composite& o) noexcept {
    m += o.m;
    h += o.h;
    J += o.J;
  }
  Vector3d com() const noexcept { return m > 0 ? Vector3d(h / m) : Vector3d::Zero(); }
  Matrix3d inertia_about(const Vector3d& x) const noexcept {
    // J about the origin -> about the COM -> about x (parallel axis twice).
    const Vector3d c = com();
    const Matrix3d Ic = J - m * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
    const Vector3d d = c - x;
    return Ic + m * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  }
};

/// The rigid segments an arm's joints move when everything else is locked: one per body that
/// holds arm joints, in chain order; a segment is that body with everything below it that the
/// next segment does not carry (the last one: its whole subtree, the hand with its fingers).
/// The seed's arm has three: [0] the upper arm (q1..q3), [1] the forearm (q4, q5), [2] the hand
/// (q6); an arm with a body per joint (Unitree's) has one per joint. Absent joints (-1) move
/// nothing.
struct ArmBodies {
  int n = 0;                                 ///< segments
  std::array<Composite, kArmDof> body;       ///< segment s alone
  std::array<Composite, kArmDof> beyond;     ///< segment s and every segment after it
  std::array<int, kArmDof> seg{};            ///< segment of arm joint k (-1: absent)
  std::array<int, kArmDof> first{}, last{};  ///< the arm joints of segment s: [first, last] (absent ones skipped)
};

ArmBodies arm_bodies(const GeometryModel& model, const GeometryData& data, Side side) noexcept {
  const auto& arm = model.arms[side == Side::kRight ? 0 : 1];
  ArmBodies a;
  std::array<int, kArmDof> root{};  // each segment's body
  for (int k = 0; k < kArmDof; ++k) {
    a.seg[k] = -1;
    if (arm.joints[k] < 0) continue;
    const int b = model.joints[arm.joints[k]].body;
    if (a.n == 0 || root[a.n - 1] != b) {
      root[a.n] = b;
      a.first[a.n] = k;
      ++a.n;
    }
    a.seg[k] = a.n - 1;
    a.last[a.n - 1] = k;
  }
  for (int s = 0; s < a.n; ++s) {
    const int b0 = root[s];
    const int skip0 = s + 1 < a.n ? root[s + 1] : model.bodies[b0].subtree_end;
    const int skip1 = s + 1 < a.n ? model.bodies[skip0].subtree_end : skip0;
    for (int b = b0; b < model.bodies[b0].subtree_end; ++b) {
      if (b >= skip0 && b < skip1) continue;
      a.body[s].add_body(model.bodies[b], data.R_B[b], data.p_B[b]);
    }
  }
  for (int s = a.n - 1; s >= 0; --s) {
    a.beyond[s] = s + 1 < a.n ? a.beyond[s + 1] : a.body[s];
    if (s + 1 < a.n) a.beyond[s].add(a.body[s]);
  }
  return a;
}

/// Joint k's axis and anchor in B (zero for an absent joint: it moves nothing).
void arm_axes(const GeometryData& data, const GeometryModel::Arm& arm, std::array<Vector3d, kArmDof>& ax,
              std::array<Vector3d, kArmDof>& an) noexcept {
  for (int k = 0; k < kArmDof; ++k) {
    const int j = arm.joints[k];
    ax[k] = j >= 0 ? data.axis_B[j] : Vector3d::Zero();
    an[k] = j >= 0 ? data.anchor_B[j] : Vector3d::Zero();
  }
}

double armature(const GeometryModel& model, const GeometryModel::Arm& arm, int k) noexcept {
  return arm.joints[k] >= 0 ? model.joints[arm.joints[k]].armature : 0.0;
}

}  // namespace

std::string_view to_string(Category c) noexcept {
  switch (c) {
    case Category::kArmArm:
      return "arm_arm";
    case Category::kArmHand:
      return "arm_hand";
    case Category::kHandHand:
      return "hand_hand";
    case Category::kBody:
      return "body";
  }
  return "unknown";
}

int GeometryModel::geom_index(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < geoms.size(); ++i) {
    if (geoms[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int GeometryModel::joint_index(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int GeometryModel::config_index(std::string_view joint_name) const {
  const int j = joint_index(joint_name);
  if (j < 0) throw std::invalid_argument("the geometric model has no joint \"" + std::string(joint_name) + "\"");
  return joints[j].qpos;
}

void GeometryModel::finalize() {
  const int nb = static_cast<int>(bodies.size());
  for (int b = 0; b < nb; ++b) {
    if (bodies[b].parent >= b) throw std::invalid_argument("body " + bodies[b].name + " comes before its parent");
    bodies[b].subtree_end = b + 1;
  }
  for (int b = nb - 1; b > 0; --b) {
    const int p = bodies[b].parent;
    if (p >= 0) bodies[p].subtree_end = std::max(bodies[p].subtree_end, bodies[b].subtree_end);
  }
  for (int b = 0; b < nb; ++b) {  // contiguous subtrees: every body in the range descends from b
    for (int c = b + 1; c < bodies[b].subtree_end; ++c) {
      int a = c;
      while (a > b) a = bodies[a].parent;
      if (a != b) throw std::invalid_argument("bodies are not in depth-first order at " + bodies[c].name);
    }
  }
  for (const auto& j : joints) {
    if (j.body < 0 || j.body >= nb || j.qpos < 0 || j.qpos >= nq) {
      throw std::invalid_argument("joint " + j.name + " has a body or configuration index out of range");
    }
  }
  for (const auto& g : geoms) {
    if (g.body < 0 || g.body >= nb) throw std::invalid_argument("geom " + g.name + " has no body");
  }
  std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.category < y.category; });
  for (int c = 0, i = 0; c <= kCategories; ++c) {
    while (i < static_cast<int>(pairs.size()) && static_cast<int>(pairs[i].category) < c) ++i;
    category_begin[c] = i;
  }
  category_begin[kCategories] = static_cast<int>(pairs.size());
}

GeometryData make_data(const GeometryModel& model) {
  GeometryData d;
  d.R_B.assign(model.bodies.size(), Matrix3d::Identity());
  d.p_B.assign(model.bodies.size(), Vector3d::Zero());
  d.axis_B.assign(model.joints.size(), Vector3d::UnitZ());
  d.anchor_B.assign(model.joints.size(), Vector3d::Zero());
  d.shapes.resize(model.geoms.size());
  d.pairs.resize(model.pairs.size());
  d.min_distance.fill(std::numeric_limits<double>::infinity());
  d.min_pair.fill(-1);
  return d;
}

void forward_kinematics(const GeometryModel& model, GeometryData& data, std::span<const double> q) noexcept {
  const int nb = static_cast<int>(model.bodies.size());
  for (int b = 0; b < nb; ++b) {
    const auto& body = model.bodies[b];
    Matrix3d R;
    Vector3d p;
    if (body.parent < 0) {
      R = body.R;
      p = body.pos;
    } else {
      R = data.R_B[body.parent] * body.R;
      p = data.p_B[body.parent] + data.R_B[body.parent] * body.pos;
    }
    for (int k = 0; k < body.joint_count; ++k) {
      const int j = body.first_joint + k;
      const auto& joint = model.joints[j];
      const Vector3d anchor = p + R * joint.anchor;
      data.anchor_B[j] = anchor;
      data.axis_B[j] = R * joint.axis;
      const double angle = static_cast<std::size_t>(joint.qpos) < q.size() ? q[joint.qpos] : 0.0;
      R = R * axis_rotation(joint.axis, angle);
      p = anchor - R * joint.anchor;
    }
    data.R_B[b] = R;
    data.p_B[b] = p;
  }
  for (std::size_t g = 0; g < model.geoms.size(); ++g) {
    const auto& geom = model.geoms[g];
    Shape& s = data.shapes[g];
    s.type = geom.shape.type;
    s.size = geom.shape.size;
    s.R = data.R_B[geom.body] * geom.shape.R;
    s.p = data.p_B[geom.body] + data.R_B[geom.body] * geom.shape.p;
  }
}

ArmMassProperties arm_mass_properties(const GeometryModel& model, const GeometryData& data, Side side) noexcept {
  const auto& arm = model.arms[side == Side::kRight ? 0 : 1];
  const ArmBodies a = arm_bodies(model, data, side);
  ArmMassProperties out;
  if (a.n == 0) return out;
  const Composite& all = a.beyond[0];
  const Vector3d shoulder = data.anchor_B[arm.joints[a.first[0]]];
  out.mass = all.m;
  out.com = all.com();
  out.inertia_com = all.inertia_about(out.com);
  out.inertia_shoulder = all.inertia_about(shoulder);
  // CRBA: M_ij = a_i' I_C a_j + m_C (a_i x (c_C - p_i)) . (a_j x (c_C - p_j)), C = what joint j moves.
  std::array<Vector3d, kArmDof> ax, an;
  arm_axes(data, arm, ax, an);
  std::array<Matrix3d, kArmDof> Ic;
  std::array<Vector3d, kArmDof> cc;
  for (int s = 0; s < a.n; ++s) {
    cc[s] = a.beyond[s].com();
    Ic[s] = a.beyond[s].inertia_about(cc[s]);
  }
  for (int j = 0; j < kArmDof; ++j) {
    const int C = a.seg[j];
    if (C < 0) {  // an absent joint: a unit inertia of its own, which nothing couples to, and no weight
      out.M(j, j) = 1.0;
      continue;
    }
    const Vector3d vj = ax[j].cross(cc[C] - an[j]);
    const Vector3d Iaj = Ic[C] * ax[j];
    for (int i = 0; i <= j; ++i) {
      if (a.seg[i] < 0) continue;
      const double Mij = ax[i].dot(Iaj) + a.beyond[C].m * ax[i].cross(cc[C] - an[i]).dot(vj);
      out.M(i, j) = out.M(j, i) = Mij;
    }
    out.M(j, j) += armature(model, arm, j);
    out.gravity[j] = -a.beyond[C].m * model.gravity.dot(vj);
  }
  return out;
}

Vec6 arm_inverse_dynamics(const GeometryModel& model, const GeometryData& data, Side side, const Vec6& qd, const Vec6& qdd,
                          bool with_gravity) noexcept {
  const auto& arm = model.arms[side == Side::kRight ? 0 : 1];
  const ArmBodies a = arm_bodies(model, data, side);
  Vec6 tau = Vec6::Zero();
  if (a.n == 0) return tau;
  std::array<Vector3d, kArmDof> ax, an;
  arm_axes(data, arm, ax, an);
  // Forward: angular velocity and acceleration of each segment; linear acceleration of its
  // reference point (its first joint's anchor), gravity as an upward acceleration of the base.
  std::array<Vector3d, kArmDof> w, dw, acc_c;
  Vector3d omega = Vector3d::Zero(), alpha = Vector3d::Zero();
  Vector3d acc_ref = with_gravity ? Vector3d(-model.gravity) : Vector3d::Zero();
  Vector3d ref = an[a.first[0]];
  for (int b = 0; b < a.n; ++b) {
    if (b > 0) {  // the new reference point moves with the previous segment
      const Vector3d r = an[a.first[b]] - ref;
      acc_ref += alpha.cross(r) + omega.cross(omega.cross(r));
      ref = an[a.first[b]];
    }
    for (int k = a.first[b]; k <= a.last[b]; ++k) {
      if (a.seg[k] < 0) continue;
      const Vector3d wk = ax[k] * qd[k];
      alpha += ax[k] * qdd[k] + omega.cross(wk);
      omega += wk;
    }
    w[b] = omega;
    dw[b] = alpha;
    const Vector3d r = a.body[b].com() - ref;
    acc_c[b] = acc_ref + alpha.cross(r) + omega.cross(omega.cross(r));
  }
  // Backward: each segment's wrench at its COM, then the joint torques.
  std::array<Vector3d, kArmDof> f, n, c;
  for (int b = 0; b < a.n; ++b) {
    c[b] = a.body[b].com();
    const Matrix3d I = a.body[b].inertia_about(c[b]);
    f[b] = a.body[b].m * acc_c[b];
    n[b] = I * dw[b] + w[b].cross(I * w[b]);
  }
  for (int k = 0; k < kArmDof; ++k) {
    if (a.seg[k] < 0) continue;
    Vector3d total = Vector3d::Zero();
    for (int b = a.seg[k]; b < a.n; ++b) total += n[b] + (c[b] - an[k]).cross(f[b]);
    tau[k] = ax[k].dot(total) + armature(model, arm, k) * qdd[k];
  }
  return tau;
}

void check_interference(const GeometryModel& model, GeometryData& data, const InterferenceOptions& options) noexcept {
  const int np = static_cast<int>(model.pairs.size());
  data.exact_evaluations = 0;
  data.colliding_pairs = 0;
  auto evaluate = [&](int i) {
    const auto& pr = model.pairs[i];
    const DistanceResult r = signed_distance(data.shapes[pr.a], data.shapes[pr.b]);
    PairDistance& out = data.pairs[i];
    out.distance = r.distance;
    out.p_a = r.p_a;
    out.p_b = r.p_b;
    out.exact = true;
    ++data.exact_evaluations;
    if (r.distance < 0) ++data.colliding_pairs;
  };
  // Broadphase: a lower bound from bounding spheres; exact for every pair under the margin.
  for (int i = 0; i < np; ++i) {
    const auto& pr = model.pairs[i];
    const double lb = (data.shapes[pr.a].p - data.shapes[pr.b].p).norm() - model.geoms[pr.a].bounding_radius -
                      model.geoms[pr.b].bounding_radius;
    PairDistance& out = data.pairs[i];
    out.distance = lb;
    out.exact = false;
    if (lb < options.margin) evaluate(i);
  }
  // Exact minimum per category: branch and bound on the lower bounds.
  for (int c = 0; c < kCategories; ++c) {
    const int begin = model.category_begin[c], end = model.category_begin[c + 1];
    double best = std::numeric_limits<double>::infinity();
    int best_pair = -1;
    for (int i = begin; i < end; ++i) {
      if (data.pairs[i].exact && data.pairs[i].distance < best) best = data.pairs[i].distance, best_pair = i;
    }
    for (;;) {
      int next = -1;
      double next_lb = best;
      for (int i = begin; i < end; ++i) {
        if (!data.pairs[i].exact && data.pairs[i].distance < next_lb) next_lb = data.pairs[i].distance, next = i;
      }
      if (next < 0) break;
      evaluate(next);
      if (data.pairs[next].distance < best) best = data.pairs[next].distance, best_pair = next;
    }
    data.min_distance[c] = best;
    data.min_pair[c] = best_pair;
  }
}

void exclude_always_touching(GeometryModel& model, std::span<const double> lower, std::span<const double> upper, int samples,
                             unsigned seed) {
  if (model.pairs.empty() || samples <= 0) return;
  GeometryData data = make_data(model);
  std::mt19937 rng(seed);
  std::vector<double> q(static_cast<std::size_t>(model.nq), 0.0);
  std::vector<char> always(model.pairs.size(), 1);
  for (int s = 0; s < samples; ++s) {
    for (std::size_t i = 0; i < q.size(); ++i) {
      const double lo = i < lower.size() ? lower[i] : 0.0, hi = i < upper.size() ? upper[i] : 0.0;
      q[i] = lo + (hi - lo) * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    }
    forward_kinematics(model, data, q);
    for (std::size_t p = 0; p < model.pairs.size(); ++p) {
      if (!always[p]) continue;
      const auto& pr = model.pairs[p];
      if (signed_distance(data.shapes[pr.a], data.shapes[pr.b]).distance >= 0) always[p] = 0;
    }
  }
  std::vector<GeometryModel::Pair> kept;
  for (std::size_t p = 0; p < model.pairs.size(); ++p) {
    if (always[p]) {
      model.excluded_always_touching.emplace_back(model.geoms[model.pairs[p].a].name, model.geoms[model.pairs[p].b].name);
    } else {
      kept.push_back(model.pairs[p]);
    }
  }
  model.pairs = std::move(kept);
  model.finalize();
}

double subtree_holding_torque(const GeometryModel& model, const GeometryData& data, int joint, Side side,
                              const Eigen::Matrix<double, 6, 1>& qdd_arm) noexcept {
  // The subtree as one rigid body: mass m, centre c, inertia I_c about c; each joint k moves
  // it with w_k and v_k(c) = w_k x (c - anchor_k), so M_joint,k = w_j . I_c w_k + m v_j . v_k.
  const int b0 = model.joints[joint].body;
  double m = 0.0;
  Eigen::Vector3d mc = Eigen::Vector3d::Zero();
  for (int b = b0; b < model.bodies[b0].subtree_end; ++b) {
    m += model.bodies[b].mass;
    mc += model.bodies[b].mass * (data.p_B[b] + data.R_B[b] * model.bodies[b].com);
  }
  if (m <= 0) return 0.0;
  const Eigen::Vector3d c = mc / m;
  Eigen::Matrix3d I_c = Eigen::Matrix3d::Zero();
  for (int b = b0; b < model.bodies[b0].subtree_end; ++b) {
    const Eigen::Matrix3d& R = data.R_B[b];
    const Eigen::Vector3d r = data.p_B[b] + R * model.bodies[b].com - c;
    I_c += R * model.bodies[b].inertia * R.transpose() +
           model.bodies[b].mass * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
  }
  const Eigen::Vector3d& w_j = data.axis_B[joint];
  const Eigen::Vector3d r_j = c - data.anchor_B[joint];
  const Eigen::Vector3d v_j = w_j.cross(r_j);
  double tau = -w_j.dot(r_j.cross(m * model.gravity));
  const auto& arm = model.arms[side == Side::kRight ? 0 : 1];
  for (int k = 0; k < kArmDof; ++k) {
    if (arm.joints[k] < 0) continue;
    const Eigen::Vector3d& w_k = data.axis_B[arm.joints[k]];
    const Eigen::Vector3d v_k = w_k.cross(c - data.anchor_B[arm.joints[k]]);
    tau += (w_j.dot(I_c * w_k) + m * v_j.dot(v_k)) * qdd_arm[k];
  }
  return tau;
}

double subtree_gravity_torque(const GeometryModel& model, const GeometryData& data, int joint) noexcept {
  // static: the gravity torque of every body beyond the joint about its axis, -w . sum (c_b - a) x m_b g
  const int b0 = model.joints[static_cast<std::size_t>(joint)].body;
  const Eigen::Vector3d& w = data.axis_B[static_cast<std::size_t>(joint)];
  const Eigen::Vector3d& a = data.anchor_B[static_cast<std::size_t>(joint)];
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (int b = b0; b < model.bodies[static_cast<std::size_t>(b0)].subtree_end; ++b) {
    const auto& body = model.bodies[static_cast<std::size_t>(b)];
    const Eigen::Vector3d c = data.p_B[static_cast<std::size_t>(b)] + data.R_B[static_cast<std::size_t>(b)] * body.com;
    moment += (c - a).cross(body.mass * model.gravity);
  }
  return -w.dot(moment);
}

}  // namespace ulna::geometry
