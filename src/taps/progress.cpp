#include "taps/progress.hpp"

#include <cstdio>

namespace ulna::teleop {

void ProgressTap::on_cycle(const CycleView& v) {
  if (cycles_ < 2000) return;
  const int step = static_cast<int>(100 * (v.k + 1) / cycles_) / 20;
  if (step <= step_) return;
  step_ = step;
  std::fprintf(stderr, "  %3d%%  t = %5.2f s  modes %s/%s  self contacts %ld\n", 20 * step_, v.robot.time(),
               to_string(v.controller.mode(0)), to_string(v.controller.mode(1)), metrics_.self_contact_steps());
}

}  // namespace ulna::teleop
