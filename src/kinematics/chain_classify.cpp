// An arm chain's model and class (ArmChain::classify): the joints checked, the shoulder centre,
// the elbow point, the forearm's direction, the forward kinematics' frames, and which inverse
// solves it (docs/arm_chains.md).
#include <Eigen/SVD>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "kinematics/chain_internal.hpp"

namespace ulna {

using chain_internal::closest_on_first;
using chain_internal::distance_to_line;
using chain_internal::Mat3;
using chain_internal::Vec3;

std::string_view to_string(ChainClass c) noexcept {
  switch (c) {
    case ChainClass::kSeed:
      return "seed";
    case ChainClass::kNearSeed:
      return "near_seed";
    case ChainClass::kNoRoll:
      return "no_roll";
    case ChainClass::kGeneral:
      return "general";
  }
  return "unknown";
}

namespace {

/// A joint that is in the chain twice (the same id, or the same name), or null: fk would set
/// it once where the IK moved it twice.
const ChainJoint* joint_twice(const std::vector<ChainJoint>& joints) {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      const bool same_id = joints[i].id >= 0 && joints[i].id == joints[k].id;
      const bool same_name = !joints[i].name.empty() && joints[i].name == joints[k].name;
      if (same_id || same_name) return &joints[i];
    }
  }
  return nullptr;
}

/// Throws std::invalid_argument (`who` first) where the chain cannot be one: no joints or too
/// many, no elbow after a shoulder joint, a joint twice, an axis of zero length, limits the
/// wrong way round. Normalizes the axes.
void check_joints(ArmChain& c, const std::string& who) {
  if (c.joints.empty() || c.size() > kMaxChainJoints) {
    throw std::invalid_argument(who + "a chain has 1 to " + std::to_string(kMaxChainJoints) + " joints, not " +
                                std::to_string(c.joints.size()));
  }
  if (c.elbow < 1 || c.elbow >= c.size()) {
    throw std::invalid_argument(who + "the elbow must come after a shoulder joint in the chain");
  }
  if (const ChainJoint* twice = joint_twice(c.joints)) {
    throw std::invalid_argument(who + "joint " + twice->name + " is in the chain twice");
  }
  for (auto& j : c.joints) {
    if (!(j.axis.norm() > 1e-9) || !j.axis.allFinite() || !j.point.allFinite()) {
      throw std::invalid_argument(who + "joint " + j.name + " has no axis");
    }
    j.axis.normalize();
    if (!(j.lower <= j.upper)) throw std::invalid_argument(who + "joint " + j.name + " has its lower limit above its upper");
  }
}

/// The shoulder centre: the point nearest every shoulder axis (least squares); and the largest
/// distance from it to a shoulder axis.
void find_shoulder_centre(ArmChain& c) {
  Mat3 A = Mat3::Zero();
  Vec3 b = Vec3::Zero();
  for (int i = 0; i < c.elbow; ++i) {
    const Mat3 Pp = Mat3::Identity() - c.joints[i].axis * c.joints[i].axis.transpose();
    A += Pp;
    b += Pp * c.joints[i].point;
  }
  c.p_WC0 = A.jacobiSvd(Eigen::ComputeFullU | Eigen::ComputeFullV).solve(b);
  if (c.elbow == 1) c.p_WC0 = c.joints[0].point;
  c.shoulder_miss = 0;
  for (int i = 0; i < c.elbow; ++i) {
    c.shoulder_miss = std::max(c.shoulder_miss, distance_to_line(c.p_WC0, c.joints[i].point, c.joints[i].axis));
  }
}

}  // namespace

void ArmChain::classify(const Eigen::Vector3d& wrist_point, double tol) {
  const std::string who = std::string(to_string(side)) + " arm: ";
  check_joints(*this, who);
  find_shoulder_centre(*this);
  // the elbow point: on the elbow axis where it comes nearest the last shoulder axis
  const ChainJoint& je = joints[elbow];
  const ChainJoint& js = joints[elbow - 1];
  Vec3 e = closest_on_first(je.point, je.axis, js.point, js.axis, &elbow_offset);
  roll_offset = 0.0;
  if (roll >= 0) {
    // a roll that misses the elbow moves the elbow in the tracker frame: use the roll axis's
    // point nearest the elbow axis, which is fixed in both
    const ChainJoint& jr = joints[roll];
    roll_offset = distance_to_line(e, jr.point, jr.axis);
    if (roll_offset > tol) e = closest_on_first(jr.point, jr.axis, je.point, je.axis, nullptr);
  }
  p_TE = X_WT0.R.transpose() * (e - X_WT0.p);
  Vec3 f;
  if (roll >= 0) {
    f = joints[roll].axis;
    const Vec3 toward = (wrist_point - e).norm() > 1e-6 ? Vec3(wrist_point - e) : Vec3(X_WT0.p - e);
    if (f.dot(toward) < 0) f = -f;
  } else {
    f = wrist_point - e;
    if (!(f.norm() > 1e-6)) {
      throw std::invalid_argument(who + "cannot tell the forearm's direction: the wrist point is at the elbow (add a " +
                                  std::string(to_string(side)) + "_tracker site at the wrist)");
    }
    f.normalize();
  }
  f_T = X_WT0.R.transpose() * f;
  upper_arm = (e - p_WC0).norm();
  forearm = (wrist_point - e).norm();
  chain_internal::derive_dh_frames(*this);
  const bool seed_roles = elbow == 3 && roll == 4 && size() == 5;
  if (seed_roles && shoulder_miss <= tol && elbow_offset <= tol && roll_offset <= tol) {
    cls = ChainClass::kSeed;
  } else if (seed_roles) {
    cls = ChainClass::kNearSeed;
  } else if (elbow == 3 && roll < 0 && size() == 4) {
    cls = ChainClass::kNoRoll;
  } else {
    cls = ChainClass::kGeneral;
  }
}

}  // namespace ulna
