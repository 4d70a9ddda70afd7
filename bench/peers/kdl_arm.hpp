// The seed's arm as a KDL chain: the peer that ulna's closed-form IK is measured against.
// Only benchmarks and tests use it; the core does not depend on KDL.
#pragma once

#include <memory>

#include "ulna/arm_chain.hpp"
#include "ulna/arm_kinematics.hpp"
#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::peers {

/// Iterative IK solvers of KDL on the same 5-joint arm (q1..q5; tip = the tracker frame).
class KdlArm {
 public:
  enum class Solver { kLma, kNrJl };

  explicit KdlArm(const ArmParams& arm);
  ~KdlArm();
  KdlArm(const KdlArm&) = delete;
  KdlArm& operator=(const KdlArm&) = delete;

  /// Tip pose for q (KDL's forward kinematics).
  Pose fk(const ArmAngles& q) const;

  /// Solves for X_ST from q_init; returns KDL's error code (>= 0 on success).
  int ik(Solver solver, const Pose& X_ST, const ArmAngles& q_init, ArmAngles& q_out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Any robot's arm chain (include/ulna/arm_chain.hpp) as a KDL chain: one segment per joint,
/// every joint placed at its zero-configuration axis in W (the product of exponentials), the
/// last segment ending at the tracker frame. KDL's joint values are q - q0.
class KdlChain {
 public:
  explicit KdlChain(const ArmChain& chain);
  ~KdlChain();
  KdlChain(const KdlChain&) = delete;
  KdlChain& operator=(const KdlChain&) = delete;

  Pose fk(const ChainAngles& q) const;
  /// KDL's ChainIkSolverPos_LMA from q_init; returns its error code (>= 0 on success).
  int ik_lma(const Pose& X_WT, const ChainAngles& q_init, ChainAngles& q_out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Mass, centre of mass and inertia (about the centre of mass) of a link, in its frame.
struct LinkInertia {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

/// KDL's ChainDynParam on the seed's arm with q1..q6 (the peer of ulna's mass properties).
/// Links: [0] the upper arm (frame after q3, at the shoulder), [1] the forearm (after q5, at
/// the elbow), [2] the hand with its fingers locked (after q6, at the wrist).
class KdlArmDynamics {
 public:
  KdlArmDynamics(const ArmParams& arm, const std::array<LinkInertia, 3>& links, const Eigen::Vector3d& gravity);
  ~KdlArmDynamics();

  /// The links read from ulna's geometric model, the hand and fingers as posed in `data`
  /// (exact for a wrist yaw of 0, which KDL's 6-joint chain does not have).
  static std::unique_ptr<KdlArmDynamics> from_geometry(const geometry::GeometryModel& model, const geometry::GeometryData& data,
                                                       Side side);

  Eigen::Matrix<double, 6, 6> mass(const ArmAngles& q);
  Eigen::Matrix<double, 6, 1> gravity(const ArmAngles& q);
  Eigen::Matrix<double, 6, 1> coriolis(const ArmAngles& q, const Eigen::Matrix<double, 6, 1>& qd);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ulna::peers
