#include "peers/kdl_arm.hpp"

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/chaindynparam.hpp>

namespace ulna::peers {

struct KdlArm::Impl {
  KDL::Chain chain;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainIkSolverVel_pinv> vel;
  std::unique_ptr<KDL::ChainIkSolverPos_LMA> lma;
  std::unique_ptr<KDL::ChainIkSolverPos_NR_JL> nrjl;
  KDL::JntArray q_in{kTrackedDof}, q_out{kTrackedDof};
};

KdlArm::KdlArm(const ArmParams& arm) : impl_(std::make_unique<Impl>()) {
  using KDL::Frame;
  using KDL::Joint;
  using KDL::Segment;
  using KDL::Vector;
  // The left arm's q2, q3, q5 axes point the other way (docs/kinematics.md, "Forward kinematics": the left arm).
  const double m = arm.side == Side::kRight ? 1.0 : -1.0;
  auto axis = [](double x, double y, double z) { return Joint(Vector(0, 0, 0), Vector(x, y, z), Joint::RotAxis); };
  KDL::Chain& c = impl_->chain;
  c.addSegment(Segment(axis(0, 1, 0), Frame::Identity()));
  c.addSegment(Segment(axis(m, 0, 0), Frame::Identity()));
  c.addSegment(Segment(axis(0, 0, m), Frame(Vector(0, 0, -arm.upper_arm))));
  c.addSegment(Segment(axis(0, 1, 0), Frame::Identity()));
  c.addSegment(Segment(axis(0, 0, m), Frame(Vector(0, 0, -arm.forearm))));
  impl_->fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(c);
  impl_->vel = std::make_unique<KDL::ChainIkSolverVel_pinv>(c);
  Eigen::Matrix<double, 6, 1> L;
  L << 1, 1, 1, 1, 1, 1;  // metres and radians weigh the same: the success test is 1e-6 in each
  impl_->lma = std::make_unique<KDL::ChainIkSolverPos_LMA>(c, L, 1e-9, 500, 1e-15);
  KDL::JntArray lo(kTrackedDof), hi(kTrackedDof);
  for (int i = 0; i < kTrackedDof; ++i) {
    lo(i) = arm.limits.lower[i];
    hi(i) = arm.limits.upper[i];
  }
  impl_->nrjl = std::make_unique<KDL::ChainIkSolverPos_NR_JL>(c, lo, hi, *impl_->fk, *impl_->vel, 500, 1e-9);
}

KdlArm::~KdlArm() = default;

Pose KdlArm::fk(const ArmAngles& q) const {
  KDL::JntArray jq(kTrackedDof);
  for (int i = 0; i < kTrackedDof; ++i) jq(i) = q[i];
  KDL::Frame f;
  impl_->fk->JntToCart(jq, f);
  Pose X;
  for (int r = 0; r < 3; ++r) {
    X.p[r] = f.p(r);
    for (int col = 0; col < 3; ++col) X.R(r, col) = f.M(r, col);
  }
  return X;
}

int KdlArm::ik(Solver solver, const Pose& X_ST, const ArmAngles& q_init, ArmAngles& q_out) {
  KDL::Frame f;
  for (int r = 0; r < 3; ++r) {
    f.p(r) = X_ST.p[r];
    for (int col = 0; col < 3; ++col) f.M(r, col) = X_ST.R(r, col);
  }
  for (int i = 0; i < kTrackedDof; ++i) impl_->q_in(i) = q_init[i];
  const int rc = solver == Solver::kLma ? impl_->lma->CartToJnt(impl_->q_in, f, impl_->q_out)
                                        : impl_->nrjl->CartToJnt(impl_->q_in, f, impl_->q_out);
  q_out = q_init;
  for (int i = 0; i < kTrackedDof; ++i) q_out[i] = impl_->q_out(i);
  return rc;
}

struct KdlChain::Impl {
  ArmChain chain;
  KDL::Chain kdl;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainIkSolverPos_LMA> lma;
  KDL::JntArray q_in, q_out;
};

namespace {
KDL::Frame to_kdl(const Pose& X) {
  KDL::Frame f;
  for (int r = 0; r < 3; ++r) {
    f.p(r) = X.p[r];
    for (int c = 0; c < 3; ++c) f.M(r, c) = X.R(r, c);
  }
  return f;
}
Pose from_kdl(const KDL::Frame& f) {
  Pose X;
  for (int r = 0; r < 3; ++r) {
    X.p[r] = f.p(r);
    for (int c = 0; c < 3; ++c) X.R(r, c) = f.M(r, c);
  }
  return X;
}
}  // namespace

KdlChain::KdlChain(const ArmChain& chain) : impl_(std::make_unique<Impl>()) {
  impl_->chain = chain;
  const int n = chain.size();
  for (int i = 0; i < n; ++i) {
    const ChainJoint& j = chain.joints[static_cast<std::size_t>(i)];
    const KDL::Joint joint(KDL::Vector(j.point.x(), j.point.y(), j.point.z()), KDL::Vector(j.axis.x(), j.axis.y(), j.axis.z()),
                           KDL::Joint::RotAxis);
    impl_->kdl.addSegment(KDL::Segment(joint, i + 1 == n ? to_kdl(chain.X_WT0) : KDL::Frame::Identity()));
  }
  impl_->fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(impl_->kdl);
  Eigen::Matrix<double, 6, 1> L;
  L << 1, 1, 1, 1, 1, 1;
  impl_->lma = std::make_unique<KDL::ChainIkSolverPos_LMA>(impl_->kdl, L, 1e-9, 500, 1e-15);
  impl_->q_in.resize(static_cast<unsigned>(n));
  impl_->q_out.resize(static_cast<unsigned>(n));
}

KdlChain::~KdlChain() = default;

Pose KdlChain::fk(const ChainAngles& q) const {
  const int n = impl_->chain.size();
  KDL::JntArray jq(static_cast<unsigned>(n));
  for (int i = 0; i < n; ++i) jq(i) = q[i] - impl_->chain.joints[static_cast<std::size_t>(i)].q0;
  KDL::Frame f;
  impl_->fk->JntToCart(jq, f);
  return from_kdl(f);
}

int KdlChain::ik_lma(const Pose& X, const ChainAngles& q_init, ChainAngles& q_out) {
  const int n = impl_->chain.size();
  for (int i = 0; i < n; ++i) impl_->q_in(i) = q_init[i] - impl_->chain.joints[static_cast<std::size_t>(i)].q0;
  const int rc = impl_->lma->CartToJnt(impl_->q_in, to_kdl(X), impl_->q_out);
  q_out = q_init;
  for (int i = 0; i < n; ++i) q_out[i] = impl_->q_out(i) + impl_->chain.joints[static_cast<std::size_t>(i)].q0;
  return rc;
}

struct KdlArmDynamics::Impl {
  KDL::Chain chain;
  std::unique_ptr<KDL::ChainDynParam> dyn;
  KDL::JntArray q{kArmDof}, qd{kArmDof}, out{kArmDof};
  KDL::JntSpaceInertiaMatrix M{kArmDof};
  void set(const ArmAngles& a) {
    for (int i = 0; i < kArmDof; ++i) q(i) = a[i];
  }
};

namespace {
KDL::RigidBodyInertia kdl_inertia(const LinkInertia& l) {
  const Eigen::Matrix3d& I = l.inertia;
  return KDL::RigidBodyInertia(l.mass, KDL::Vector(l.com.x(), l.com.y(), l.com.z()),
                               KDL::RotationalInertia(I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)));
}
}  // namespace

KdlArmDynamics::KdlArmDynamics(const ArmParams& arm, const std::array<LinkInertia, 3>& links, const Eigen::Vector3d& gravity)
    : impl_(std::make_unique<Impl>()) {
  using KDL::Frame;
  using KDL::Joint;
  using KDL::RigidBodyInertia;
  using KDL::Segment;
  using KDL::Vector;
  const double m = arm.side == Side::kRight ? 1.0 : -1.0;
  auto axis = [](double x, double y, double z) { return Joint(Vector(0, 0, 0), Vector(x, y, z), Joint::RotAxis); };
  KDL::Chain& c = impl_->chain;
  // KDL expresses a segment's inertia in its tip frame: the upper arm's and the forearm's
  // segments end at the elbow and the wrist, so their centres of mass move up by e1, e2.
  auto at_tip = [](LinkInertia l, double length) {
    l.com.z() += length;
    return l;
  };
  c.addSegment(Segment(axis(0, 1, 0), Frame::Identity()));
  c.addSegment(Segment(axis(m, 0, 0), Frame::Identity()));
  c.addSegment(Segment(axis(0, 0, m), Frame(Vector(0, 0, -arm.upper_arm)), kdl_inertia(at_tip(links[0], arm.upper_arm))));
  c.addSegment(Segment(axis(0, 1, 0), Frame::Identity()));
  c.addSegment(Segment(axis(0, 0, m), Frame(Vector(0, 0, -arm.forearm)), kdl_inertia(at_tip(links[1], arm.forearm))));
  c.addSegment(Segment(axis(0, 1, 0), Frame::Identity(), kdl_inertia(links[2])));
  impl_->dyn = std::make_unique<KDL::ChainDynParam>(c, Vector(gravity.x(), gravity.y(), gravity.z()));
}

KdlArmDynamics::~KdlArmDynamics() = default;

std::unique_ptr<KdlArmDynamics> KdlArmDynamics::from_geometry(const geometry::GeometryModel& model,
                                                              const geometry::GeometryData& data, Side side) {
  const auto& arm = model.arms[side == Side::kRight ? 0 : 1];
  std::array<LinkInertia, 3> links;
  for (int k = 0; k < 2; ++k) {
    const auto& b = model.bodies[k == 0 ? arm.upper_arm : arm.forearm];
    links[k] = {b.mass, b.com, b.inertia};
  }
  // The hand subtree, expressed in the hand body's frame.
  const Eigen::Matrix3d Rh = data.R_B[arm.hand];
  const Eigen::Vector3d ph = data.p_B[arm.hand];
  double mass = 0;
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  for (int b = arm.hand; b < model.bodies[arm.hand].subtree_end; ++b) {
    const Eigen::Vector3d c = Rh.transpose() * (data.p_B[b] + data.R_B[b] * model.bodies[b].com - ph);
    mass += model.bodies[b].mass;
    h += model.bodies[b].mass * c;
  }
  const Eigen::Vector3d com = h / mass;
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (int b = arm.hand; b < model.bodies[arm.hand].subtree_end; ++b) {
    const Eigen::Matrix3d R = Rh.transpose() * data.R_B[b];
    const Eigen::Vector3d d = Rh.transpose() * (data.p_B[b] + data.R_B[b] * model.bodies[b].com - ph) - com;
    I += R * model.bodies[b].inertia * R.transpose() +
         model.bodies[b].mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  links[2] = {mass, com, I};
  ArmParams params;
  params.side = side;
  params.upper_arm = model.bodies[arm.forearm].pos.norm();
  params.forearm = model.bodies[arm.hand].pos.norm();
  return std::make_unique<KdlArmDynamics>(params, links, model.gravity);
}

Eigen::Matrix<double, 6, 6> KdlArmDynamics::mass(const ArmAngles& q) {
  impl_->set(q);
  impl_->dyn->JntToMass(impl_->q, impl_->M);
  return impl_->M.data;
}

Eigen::Matrix<double, 6, 1> KdlArmDynamics::gravity(const ArmAngles& q) {
  impl_->set(q);
  impl_->dyn->JntToGravity(impl_->q, impl_->out);
  return impl_->out.data;
}

Eigen::Matrix<double, 6, 1> KdlArmDynamics::coriolis(const ArmAngles& q, const Eigen::Matrix<double, 6, 1>& qd) {
  impl_->set(q);
  for (int i = 0; i < kArmDof; ++i) impl_->qd(i) = qd[i];
  impl_->dyn->JntToCoriolis(impl_->q, impl_->qd, impl_->out);
  return impl_->out.data;
}

}  // namespace ulna::peers
