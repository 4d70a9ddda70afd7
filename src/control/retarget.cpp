// Stage::kRetarget: an accepted tracker sample becomes the arm's joint targets (include/ulna/control/retarget.hpp).
#include "ulna/control/retarget.hpp"

namespace ulna::control {

void retarget_arm(const FilterConfig& c, ArmTarget& a, const Pose& X, double dt, bool reanchored, bool tracking,
                  double t) noexcept {
  if (reanchored) a.filter.reset();
  a.filtered = c.enabled ? a.filter.filter(X, dt, c.params) : X;
  a.t_seen = t;
  ArmAngles q{};
  if (a.chain) {
    // any robot's arm: the elbow and the forearm where the seed's arm would put them
    // (include/ulna/arm_chain.hpp); its joints in the seed's slots, absent ones 0
    const ChainIkResult r = drive_chain(*a.chain, a.map, a.filtered);
    if (r.status == IkStatus::kInvalidInput) return;
    for (int k = 0; k < kTrackedDof; ++k) q[k] = a.map.slot[k] >= 0 ? r.q[a.map.slot[k]] : 0.0;
  } else {
    const IkResult r = a.ik.solve(a.filtered);
    if (!r.ok()) return;
    q = r.q;
  }
  // the target's velocity between consecutive samples predicts it until the next one
  const bool fresh = tracking && dt >= kMinSampleDt && dt < 0.1;
  for (int k = 0; k < kTrackedDof; ++k) {
    a.v[k] = fresh ? (q[k] - a.q[k]) / dt : 0.0;
    a.q[k] = q[k];
  }
}

void reset_solver(ArmTarget& a, const ArmAngles& q) noexcept {
  a.ik.reset(q);
  if (!a.chain) return;
  ChainAngles c = a.chain->previous();
  for (int k = 0; k < kTrackedDof; ++k) {
    if (a.map.slot[k] >= 0) c[a.map.slot[k]] = q[k];
  }
  a.chain->reset(c);
}

}  // namespace ulna::control
