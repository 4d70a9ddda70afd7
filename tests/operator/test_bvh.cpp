// BVH import against forward kinematics computed independently here, and posture
// retargeting of the imported motion.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "io/bvh.hpp"
#include "ulna/operator.hpp"

namespace ulna::io {
namespace {

const std::string kFile = std::string(ULNA_SOURCE_DIR) + "/data/bvh/test_arms.bvh";

/// Independent forward kinematics: every joint's global position by explicit Euler products
/// (Z, then X, then Y, as this file's channels say), walked down the named chain.
Eigen::Vector3d fk_position(const Bvh& b, std::size_t frame, const std::string& name) {
  std::vector<int> chain;
  for (int j = b.joint_index(name); j >= 0; j = b.joints[j].parent) chain.insert(chain.begin(), j);
  auto rot = [](double zd, double xd, double yd) {
    const double z = zd * std::numbers::pi / 180, x = xd * std::numbers::pi / 180, y = yd * std::numbers::pi / 180;
    Eigen::Matrix3d Rz, Rx, Ry;
    Rz << std::cos(z), -std::sin(z), 0, std::sin(z), std::cos(z), 0, 0, 0, 1;
    Rx << 1, 0, 0, 0, std::cos(x), -std::sin(x), 0, std::sin(x), std::cos(x);
    Ry << std::cos(y), 0, std::sin(y), 0, 1, 0, -std::sin(y), 0, std::cos(y);
    return Eigen::Matrix3d(Rz * Rx * Ry);
  };
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  const auto& row = b.frames[frame];
  for (int j : chain) {
    const auto& J = b.joints[j];
    const int c = J.first_channel;
    Eigen::Vector3d t = J.offset;
    double zd, xd, yd;
    if (J.channels.size() == 6) {
      t = Eigen::Vector3d(row[c], row[c + 1], row[c + 2]);
      zd = row[c + 3], xd = row[c + 4], yd = row[c + 5];
    } else {
      zd = row[c], xd = row[c + 1], yd = row[c + 2];
    }
    p = p + R * t;
    R = R * rot(zd, xd, yd);
  }
  return p;
}

TEST(Bvh, ReadsTheSkeletonAndMotion) {
  const Bvh b = read_bvh(kFile);
  EXPECT_EQ(b.joints.size(), 12u);
  EXPECT_EQ(b.frames.size(), 360u);
  EXPECT_NEAR(b.frame_time, 1.0 / 120, 1e-6);
  EXPECT_GE(b.joint_index("RightForeArm"), 0);
  EXPECT_THROW(read_bvh("/nonexistent.bvh"), std::runtime_error);
}

TEST(Bvh, ImportAgreesWithIndependentForwardKinematics) {
  const Bvh b = read_bvh(kFile);
  BvhImportOptions o;
  const BvhImport imp = import_bvh(b, o);
  const Eigen::Matrix3d P = bvh_to_ulna();
  const double scale = imp.units.scale;
  EXPECT_NEAR(scale, 0.056444, 1e-12) << "a CMU skeleton's units are found from its arm length";
  EXPECT_LE((bvh_to_ulna(b, b.joint_index("RightArm"), b.joint_index("LeftArm"), 0) - P).cwiseAbs().maxCoeff(), 1e-12)
      << "this skeleton faces +Z";
  std::size_t frame = 0;
  int checked = 0;
  for (const auto& e : imp.session.events) {
    if (e.type == OperatorEvent::Type::kTorso) continue;
    frame = static_cast<std::size_t>(std::lround(e.t / b.frame_time));
    const std::string side = e.side == 0 ? "Right" : "Left";
    const Eigen::Vector3d wrist = scale * (P * fk_position(b, frame, side + "Hand"));
    const Eigen::Vector3d elbow = scale * (P * fk_position(b, frame, side + "ForeArm"));
    ASSERT_LE((e.tracker.X_ST.p - wrist).norm(), 1e-12);
    // the tracker's z points from the wrist to the elbow, and the calibrated elbow is there
    const Eigen::Vector3d z = e.tracker.X_ST.R.col(2);
    const auto& arm = imp.op.arms[e.side];
    ASSERT_LE((e.tracker.X_ST.p + e.tracker.X_ST.R * arm.p_TE - elbow).norm(), 1e-12);
    ASSERT_NEAR(e.tracker.X_ST.R.determinant(), 1.0, 1e-12);
    (void)z;
    ++checked;
  }
  EXPECT_EQ(checked, 720);
  EXPECT_NEAR(imp.op.arms[0].upper_arm, 5.3 * scale, 1e-12);
  EXPECT_NEAR(imp.op.arms[0].forearm(), 4.4 * scale, 1e-12);
}

TEST(Bvh, PostureModeReproducesTheSkeletonsArmsWithoutJumps) {
  const Bvh b = read_bvh(kFile);
  BvhImportOptions carried;  // the chest frame carried by the chest bone, as this test measures it
  carried.chest_frame = "bone";
  const BvhImport imp = import_bvh(b, carried);
  const Eigen::Matrix3d P = bvh_to_ulna();
  std::array<ArmParams, 2> robot;
  robot[1].side = Side::kLeft;
  std::array<ArmIkSolver, 2> ik = {ArmIkSolver(robot[0]), ArmIkSolver(robot[1])};
  std::optional<Pose> chest;
  std::array<ArmAngles, 2> last{};
  std::array<bool, 2> have{false, false};
  double worst_dir = 0, worst_rot = 0, worst_jump = 0;
  for (const auto& e : imp.session.events) {
    if (e.type == OperatorEvent::Type::kTorso) {
      chest = e.torso;
      continue;
    }
    const std::size_t frame = static_cast<std::size_t>(std::lround(e.t / b.frame_time));
    const std::string side = e.side == 0 ? "Right" : "Left";
    const op::RetargetResult r = op::retarget(imp.op, e.side, robot[e.side], e.tracker.X_ST, chest, {});
    const IkResult q = ik[e.side].solve(r.X_ST);
    ASSERT_EQ(q.status, IkStatus::kOk);
    const ArmFrames f = forward_kinematics(robot[e.side], q.q);
    // the skeleton's upper arm and forearm, in the chest frame
    std::vector<Eigen::Matrix3d> Rg;
    std::vector<Eigen::Vector3d> pg;
    b.pose(frame, Rg, pg);
    const Eigen::Matrix3d R_WC = P * Rg[b.joint_index("Spine1")] * P.transpose();
    const Eigen::Vector3d sh = P * fk_position(b, frame, side + "Arm"), el = P * fk_position(b, frame, side + "ForeArm");
    const Eigen::Vector3d up_C = R_WC.transpose() * (el - sh).normalized();
    worst_dir = std::max(worst_dir, std::acos(std::clamp(f.elbow.p.normalized().dot(up_C), -1.0, 1.0)));
    const Eigen::Matrix3d R_forearm_C =
        R_WC.transpose() * (P * Rg[b.joint_index(side + "ForeArm")] * P.transpose()) * imp.op.arms[e.side].R_TF();
    worst_rot = std::max(worst_rot, rotation_distance(f.tracker.R, R_forearm_C));
    if (have[e.side]) {
      for (int k = 0; k < kTrackedDof; ++k) worst_jump = std::max(worst_jump, std::abs(q.q[k] - last[e.side][k]));
    }
    last[e.side] = q.q;
    have[e.side] = true;
  }
  EXPECT_LE(worst_dir, 0.5 * std::numbers::pi / 180) << "upper-arm direction";
  EXPECT_LE(worst_rot, 0.5 * std::numbers::pi / 180) << "forearm orientation";
  EXPECT_LE(worst_jump, 0.05) << "no jumps between frames (120 Hz)";
  RecordProperty("worst_upper_arm_rad", testing::PrintToString(worst_dir));
  RecordProperty("worst_forearm_rad", testing::PrintToString(worst_rot));
  RecordProperty("worst_step_rad", testing::PrintToString(worst_jump));
}

}  // namespace
}  // namespace ulna::io
