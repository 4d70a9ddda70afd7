// The seed's arm as a KDL chain: the peer that ulna's closed-form IK is measured against.
// Only benchmarks and tests use it; the core does not depend on KDL.
#pragma once

#include <memory>

#include "ulna/arm_kinematics.hpp"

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

}  // namespace ulna::peers
