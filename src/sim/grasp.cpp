// The grasp scenario on any robot's hand (src/sim/grasp.hpp).
#include "sim/grasp.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ulna::sim {
namespace {

Eigen::Matrix3d mat(const mjtNum* m) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = m[3 * r + c];
  }
  return R;
}

/// The joints solved: the chain, then the wrist pitch and yaw.
std::vector<int> solved_joints(const ArmModel& arm, const ArmChain& chain) {
  std::vector<int> joints;
  for (const auto& j : chain.joints) joints.push_back(j.id);
  for (int id : {arm.joint_ids[kWristPitch], arm.wrist_yaw_id}) {
    if (id >= 0) joints.push_back(id);
  }
  return joints;
}

/// The remaining position [m] and orientation [rad] error of a reach.
struct ReachError {
  double p = 1e9, r = 1e9;
};

/// Damped least squares on `joints` (within their limits, at most 0.2 rad a step) from d's
/// posture, until the site is at p_goal with orientation R_goal, or 400 iterations; jacp and
/// jacr are the site's Jacobians' buffers (3 nv each).
ReachError reach(const mjModel* m, mjData* d, int site, const std::vector<int>& joints, const Eigen::Vector3d& p_goal,
                 const Eigen::Matrix3d& R_goal, std::vector<mjtNum>& jacp, std::vector<mjtNum>& jacr) {
  const int n = static_cast<int>(joints.size());
  ReachError err;
  for (int it = 0; it < 400 && (err.p > 1e-6 || err.r > 1e-5); ++it) {
    mj_kinematics(m, d);
    mj_comPos(m, d);
    const Eigen::Vector3d p(d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]);
    const Eigen::Matrix3d R = mat(d->site_xmat + 9 * site);
    const Eigen::Matrix3d E = R_goal * R.transpose();
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = p_goal - p;
    e.tail<3>() = 0.5 * Eigen::Vector3d(E(2, 1) - E(1, 2), E(0, 2) - E(2, 0), E(1, 0) - E(0, 1));
    err.p = e.head<3>().norm();
    err.r = e.tail<3>().norm();
    mj_jacSite(m, d, jacp.data(), jacr.data(), site);
    Eigen::MatrixXd J(6, n);
    for (int k = 0; k < n; ++k) {
      const int dof = m->jnt_dofadr[joints[static_cast<std::size_t>(k)]];
      for (int r = 0; r < 3; ++r) {
        J(r, k) = jacp[static_cast<std::size_t>(r * m->nv + dof)];
        J(3 + r, k) = 0.3 * jacr[static_cast<std::size_t>(r * m->nv + dof)];  // [m] per [rad]: a hand's size
      }
    }
    e.tail<3>() *= 0.3;
    const Eigen::MatrixXd A = J * J.transpose() + 1e-6 * Eigen::MatrixXd::Identity(6, 6);
    const Eigen::VectorXd dq = J.transpose() * A.ldlt().solve(e);
    for (int k = 0; k < n; ++k) {
      const int j = joints[static_cast<std::size_t>(k)];
      double& q = d->qpos[m->jnt_qposadr[j]];
      q += std::clamp(dq[k], -0.2, 0.2);
      if (m->jnt_limited[j]) q = std::clamp(q, m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
    }
  }
  return err;
}

/// d's posture read back as the seed's arm: the elbow's direction, the forearm's orientation,
/// the wrist.
std::array<double, 7> seed_posture(const ArmModel& arm, const mjModel* m, const mjData* d) {
  const ArmChain& chain = *arm.chain;
  ChainAngles qc = zero_configuration(chain);
  for (int i = 0; i < chain.size(); ++i) qc[i] = d->qpos[m->jnt_qposadr[chain.joints[static_cast<std::size_t>(i)].id]];
  const ChainPose f = chain_fk(chain, qc);
  const SeedMap& map = arm.seed;
  Pose X_ST;
  X_ST.R = map.X_WS.R.transpose() * f.X_WT.R * map.R_TsT.transpose();
  const Eigen::Vector3d u = (map.X_WS.R.transpose() * (f.p_WE - map.X_WS.p)).normalized();
  X_ST.p = map.params.upper_arm * u - map.params.forearm * X_ST.R.col(2);
  const IkResult r = solve_ik(map.params, X_ST, ArmAngles{-0.5, 0.0, 0.0, -1.0, 0.0, 0.0});
  if (!r.ok()) throw std::runtime_error("grasp: the posture has no seed-arm counterpart");
  std::array<double, 7> q{r.q[0], r.q[1], r.q[2], r.q[3], r.q[4], 0.0, 0.0};
  if (arm.joint_ids[kWristPitch] >= 0) q[5] = d->qpos[m->jnt_qposadr[arm.joint_ids[kWristPitch]]];
  if (arm.wrist_yaw_id >= 0) q[6] = d->qpos[m->jnt_qposadr[arm.wrist_yaw_id]];
  return q;
}

}  // namespace

std::vector<std::array<double, 7>> grasp_postures(const RobotContext& ctx, const std::string& object) {
  if (ctx.seed_arms()) return {};
  const ArmModel& arm = ctx.arm_models[0];
  const ArmChain& chain = *arm.chain;
  const mjModel* m = ctx.model.get();
  const int site = mj_name2id(m, mjOBJ_SITE, "right_grasp");
  if (site < 0)
    throw std::runtime_error(ctx.model_path +
                             ": grasp needs a site right_grasp on the right hand (where the object's centre sits)");
  const int body = mj_name2id(m, mjOBJ_BODY, object.c_str());
  if (body < 0) throw std::runtime_error(ctx.model_path + ": grasp needs a body \"" + object + "\" in the scene");
  const std::vector<int> joints = solved_joints(arm, chain);
  DataPtr d(mj_makeData(m));
  const std::vector<double> ready = ctx.pose("ready");
  for (std::size_t i = 0; i < ready.size(); ++i) {
    const int j = mj_name2id(m, mjOBJ_JOINT, ctx.info.joints[i].name.c_str());
    if (j >= 0) d->qpos[m->jnt_qposadr[j]] = ready[i];  // (an unnamed joint stays at qpos0)
  }
  mj_kinematics(m, d.get());
  const Eigen::Vector3d p_object(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
  // palm down (the site's y, the palm's normal, along -z), fingers forward (its x along +x)
  Eigen::Matrix3d R_goal;
  R_goal << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  std::vector<std::array<double, 7>> out;
  std::vector<mjtNum> jacp(static_cast<std::size_t>(3 * m->nv)), jacr(static_cast<std::size_t>(3 * m->nv));
  for (double lift : {0.07, 0.0, 0.12}) {
    const Eigen::Vector3d p_goal = p_object + Eigen::Vector3d(0, 0, lift);
    const ReachError err = reach(m, d.get(), site, joints, p_goal, R_goal, jacp, jacr);
    if (err.p > 1e-4 || err.r > 1e-3) {
      throw std::runtime_error(ctx.model_path + ": the right hand cannot reach \"" + object + "\" palm down (" +
                               std::to_string(err.p) + " m, " + std::to_string(err.r) + " rad away)");
    }
    out.push_back(seed_posture(arm, m, d.get()));
  }
  return out;
}

}  // namespace ulna::sim
