#include "peers/kdl_arm.hpp"

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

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
  using KDL::Joint;
  using KDL::Segment;
  using KDL::Frame;
  using KDL::Vector;
  // The left arm's q2, q3, q5 axes point the other way (SPEC §5).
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

}  // namespace ulna::peers
