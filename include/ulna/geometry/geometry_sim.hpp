// ulna — the geometric simulator (the seed's 31): a 3-D model of both arms and hands that
// reproduces the robot's configuration from its joint angles (31c) and computes, in real
// time, the mass properties and interference checks the controller uses (31d).
//
// Pinocchio-style: a const GeometryModel (built once from the robot's MJCF by
// ulna::sim::geometry_model_from_mujoco, so there is one description) and a GeometryData
// workspace allocated once; every query after that is allocation-free and noexcept.
// Frames: everything is in the robot base frame B (X forward, Y left, Z up) [m, kg, rad].
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ulna/arm_kinematics.hpp"
#include "ulna/geometry/distance.hpp"

namespace ulna::geometry {

/// The seed's interference categories.
enum class Category : std::uint8_t {
  kArmArm = 0,    ///< left arm vs right arm
  kArmHand = 1,   ///< an arm vs the other hand, or vs its own hand beyond the adjacent links
  kHandHand = 2,  ///< left hand vs right hand
  kBody = 3,      ///< arms and hands vs torso and head
};
inline constexpr int kCategories = 4;
std::string_view to_string(Category c) noexcept;

/// What a body is part of.
enum class Part : std::uint8_t { kBody, kArm, kHand };

struct GeometryModel {
  struct Body {
    std::string name;
    int parent = -1;                       ///< -1 for the root (the torso, fixed in B)
    Eigen::Vector3d pos;                   ///< origin in the parent frame at zero joint angles [m]
    Eigen::Matrix3d R;                     ///< orientation in the parent frame at zero joint angles
    double mass = 0.0;                     ///< [kg]
    Eigen::Vector3d com;                   ///< centre of mass in the body frame [m]
    Eigen::Matrix3d inertia;               ///< about the centre of mass, in the body frame [kg m^2]
    int first_joint = 0, joint_count = 0;  ///< hinge joints, applied in order
    Part part = Part::kBody;
    int side = -1;        ///< 0 right, 1 left, -1 neither
    int subtree_end = 0;  ///< bodies [this, subtree_end) are this body's subtree (set by finalize)
  };
  struct Joint {
    std::string name;
    int body = -1;
    Eigen::Vector3d axis;    ///< unit, in the body frame
    Eigen::Vector3d anchor;  ///< in the body frame [m]
    int qpos = -1;           ///< index into the configuration vector
    double armature = 0.0;   ///< rotor inertia reflected to the joint [kg m^2]
  };
  struct Geom {
    std::string name;
    int body = -1;
    Shape shape;                   ///< in the body frame (R, p relative to the body)
    double bounding_radius = 0.0;  ///< about the geom origin [m]
  };
  struct Pair {
    int a = -1, b = -1;  ///< geom indices
    Category category = Category::kBody;
  };
  /// Per arm: the joints q1..q6 (indices into joints; -1 where the robot's arm has no such
  /// joint, e.g. H1's forearm roll and wrist), the first arm body, the tracker's (forearm) body
  /// and the hand's (-1: none). The mass properties take the bodies from the joints.
  struct Arm {
    std::array<int, kArmDof> joints{};
    int upper_arm = -1, forearm = -1, hand = -1;
  };

  std::vector<Body> bodies;  ///< parents before children
  std::vector<Joint> joints;
  std::vector<Geom> geoms;
  std::vector<Pair> pairs;
  std::array<Arm, 2> arms;                                 ///< [0] right, [1] left
  int nq = 0;                                              ///< size of the configuration vector (the model's qpos)
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  ///< [m/s^2]
  std::vector<std::pair<std::string, std::string>> excluded_always_touching;  ///< by name
  std::array<int, kCategories + 1> category_begin{};  ///< pairs of category c: [begin[c], begin[c+1]) (finalize)

  /// Checks the model (parents before children, subtrees contiguous, indices in range),
  /// sorts the pairs by category and fills the derived fields. Throws std::invalid_argument.
  void finalize();

  int geom_index(std::string_view name) const noexcept;
  int joint_index(std::string_view name) const noexcept;
  /// For each named joint (e.g. a robot's joints in command order), its index into the
  /// configuration vector. Throws std::invalid_argument naming a joint the model lacks.
  template <class Joints>  // a range of objects with a std::string `name`
  std::vector<int> config_indices(const Joints& named) const {
    std::vector<int> out;
    for (const auto& j : named) out.push_back(config_index(j.name));
    return out;
  }
  int config_index(std::string_view joint_name) const;
};

/// The robot's joint positions q (robot order) into a configuration of the geometric model:
/// config[robot_to_config[i]] = q[i] (robot_to_config from GeometryModel::config_indices);
/// everything else in `config` stays as it is.
inline void write_robot_joints(std::span<const int> robot_to_config, std::span<const double> q,
                               std::span<double> config) noexcept {
  const std::size_t n = std::min(robot_to_config.size(), q.size());
  for (std::size_t i = 0; i < n; ++i) config[static_cast<std::size_t>(robot_to_config[i])] = q[i];
}

/// Mass properties of one arm: the subtree from the shoulder (arm plus the hand it carries).
struct ArmMassProperties {
  double mass = 0.0;                                           ///< [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();               ///< in B [m]
  Eigen::Matrix3d inertia_shoulder = Eigen::Matrix3d::Zero();  ///< about the shoulder centre, axes of B [kg m^2]
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();       ///< about the centre of mass, axes of B [kg m^2]
  /// Joint-space inertia over q1..q6, rigid bodies plus each joint's armature [kg m^2].
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> gravity = Eigen::Matrix<double, 6, 1>::Zero();  ///< g(q): torques that hold the arm [N m]
};

/// The result of one pair's check.
struct PairDistance {
  double distance = 0.0;  ///< signed [m] (exact when `exact`; else a lower bound)
  Eigen::Vector3d p_a = Eigen::Vector3d::Zero(), p_b = Eigen::Vector3d::Zero();  ///< witnesses in B [m]
  bool exact = false;
};

struct InterferenceOptions {
  double margin = 0.05;  ///< every pair closer than this is computed exactly [m]
};

/// Everything a query writes; allocated once for a model by make_data().
struct GeometryData {
  std::vector<Eigen::Matrix3d> R_B;                ///< (nbody) body orientations in B
  std::vector<Eigen::Vector3d> p_B;                ///< (nbody) body origins in B [m]
  std::vector<Eigen::Vector3d> axis_B;             ///< (njoint) joint axes in B
  std::vector<Eigen::Vector3d> anchor_B;           ///< (njoint) joint anchors in B [m]
  std::vector<Shape> shapes;                       ///< (ngeom) geoms posed in B
  std::vector<PairDistance> pairs;                 ///< (npair) results of the last check
  std::array<double, kCategories> min_distance{};  ///< per category, exact [m]
  std::array<int, kCategories> min_pair{};         ///< the pair that attains it (-1 if none)
  int exact_evaluations = 0;                       ///< narrowphase calls in the last check
  int colliding_pairs = 0;                         ///< pairs with distance < 0 in the last check
};

GeometryData make_data(const GeometryModel& model);

/// 31c: poses every body, joint and geom for the configuration q (model.nq, the model's
/// qpos order; only the robot's hinge joints are read).
void forward_kinematics(const GeometryModel& model, GeometryData& data, std::span<const double> q) noexcept;

/// 31d: mass properties of one arm in the posed configuration.
ArmMassProperties arm_mass_properties(const GeometryModel& model, const GeometryData& data, Side side) noexcept;

/// Inverse dynamics of one arm over q1..q6 with every other joint locked (the hand moves
/// rigidly with the wrist): tau = M(q) qdd + h(q, qd) [+ g(q) if with_gravity] [N m],
/// armature included.
Eigen::Matrix<double, 6, 1> arm_inverse_dynamics(const GeometryModel& model, const GeometryData& data, Side side,
                                                 const Eigen::Matrix<double, 6, 1>& qd, const Eigen::Matrix<double, 6, 1>& qdd,
                                                 bool with_gravity) noexcept;

/// The torque at `joint` (a joint beyond the arm's q1..q6, e.g. the wrist yaw) that holds
/// its subtree, taken as rigid, against gravity while the arm joints accelerate at qdd_arm
/// and `joint` itself does not (velocity terms left out) [N m].
double subtree_holding_torque(const GeometryModel& model, const GeometryData& data, int joint, Side side,
                              const Eigen::Matrix<double, 6, 1>& qdd_arm) noexcept;

/// The torque at `joint` that holds its subtree against gravity alone, at rest [N m] (it
/// depends on the subtree's configuration only: a neck's head, whatever the arms do).
double subtree_gravity_torque(const GeometryModel& model, const GeometryData& data, int joint) noexcept;

/// Coriolis and centrifugal torques h(q, qd) of one arm [N m].
inline Eigen::Matrix<double, 6, 1> arm_coriolis(const GeometryModel& model, const GeometryData& data, Side side,
                                                const Eigen::Matrix<double, 6, 1>& qd) noexcept {
  return arm_inverse_dynamics(model, data, side, qd, Eigen::Matrix<double, 6, 1>::Zero(), false);
}

/// 31d: interference of every pair in the posed configuration. Exact minimum per category
/// (branch and bound on bounding spheres) and exact distances for every pair closer than
/// the margin; pairs further away hold a lower bound (exact = false).
void check_interference(const GeometryModel& model, GeometryData& data, const InterferenceOptions& options) noexcept;

/// Removes the pairs that overlap in every one of `samples` random configurations within
/// the joint limits (`lower`, `upper` per configuration entry), recording them by name.
void exclude_always_touching(GeometryModel& model, std::span<const double> lower, std::span<const double> upper, int samples = 64,
                             unsigned seed = 1);

}  // namespace ulna::geometry
