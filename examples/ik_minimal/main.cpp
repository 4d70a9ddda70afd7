// The smallest use of ulna: one tracker pose in, the elbow and five joint angles out.
#include <cstdio>

#include <ulna/arm_kinematics.hpp>

int main() {
  ulna::ArmParams arm;  // e1 = 0.30 m, e2 = 0.25 m, right arm
  arm.limits = ulna::JointLimits::human();

  // A pose a robot arm can take: shoulder pitched forward, elbow bent.
  const ulna::ArmAngles q_true{-0.6, 0.2, 0.3, -1.2, 0.4, 0.0};
  const ulna::Pose X_ST = ulna::tracker_pose(arm, q_true);

  ulna::ArmIkSolver solver(arm);
  const ulna::IkResult r = solver.solve(X_ST);
  std::printf("status: %.*s\n", static_cast<int>(to_string(r.status).size()), to_string(r.status).data());
  std::printf("elbow [m]: %.6f %.6f %.6f\n", r.p_SE_S.x(), r.p_SE_S.y(), r.p_SE_S.z());
  double max_err = 0.0;
  for (int i = 0; i < ulna::kTrackedDof; ++i) {
    std::printf("%-15s %+.9f rad\n", ulna::kArmJointSuffix[i].data(), r.q[i]);
    const double e = r.q[i] - q_true[i];
    max_err = e > max_err ? e : (-e > max_err ? -e : max_err);
  }
  std::printf("max angle error: %.3g rad\n", max_err);
  return (r.status == ulna::IkStatus::kOk && max_err < 1e-9) ? 0 : 1;
}
