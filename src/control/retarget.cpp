// Stage 3: an accepted tracker sample becomes the arm's joint targets (include/ulna/control/retarget.hpp).
#include "ulna/control/retarget.hpp"

namespace ulna::control {

void retarget_arm(const FilterConfig& c, ArmTarget& a, const Pose& X, double dt, bool reanchored, bool tracking,
                  double t) noexcept {
  if (reanchored) a.filter.reset();
  a.filtered = c.enabled ? a.filter.filter(X, dt, c.params) : X;
  a.t_seen = t;
  const IkResult r = a.ik.solve(a.filtered);
  if (!r.ok()) return;
  // the target's velocity between consecutive samples predicts it until the next one
  const bool fresh = tracking && dt >= kMinSampleDt && dt < 0.1;
  for (int k = 0; k < kTrackedDof; ++k) {
    a.v[k] = fresh ? (r.q[k] - a.q[k]) / dt : 0.0;
    a.q[k] = r.q[k];
  }
}

}  // namespace ulna::control
