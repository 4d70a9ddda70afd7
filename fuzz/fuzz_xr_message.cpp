// The headset's messages (/xr, docs/xr.md): parse_xr_frame, then the calibration and the
// retargeting of what it accepted, its tracked hands' joint angles, and its head as a neck's
// target (validated, then solved on a yaw-pitch and a three-joint neck). Whatever the bytes: no
// crash, an error or a frame with finite, bounded poses, finite tracker samples and hand angles,
// a short pose name, and neck angles finite and within their limits.
#include <cmath>

#include "fuzz_common.hpp"
#include "io/xr_input.hpp"
#include "ulna/control/neck.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static ulna::io::XrOperator op({}, {ulna::ArmParams{}, ulna::ArmParams{}});
  std::string error;
  const auto f = ulna::io::parse_xr_frame(ulna::fuzz::text(data, size), &error);
  if (!f) {
    if (error.empty()) __builtin_trap();  // a refusal always says why
    return 0;
  }
  if (!f->head.p.allFinite() || !f->head.q.coeffs().allFinite() || std::abs(f->head.q.norm() - 1.0) > 1e-9) __builtin_trap();
  if (f->hand_pose.size() > ulna::io::kXrPoseNameLimit) __builtin_trap();
  if (f->calibrate) op.calibrate(*f, &error);
  const ulna::io::XrInputs in = op.read(*f, 1.0);
  if (f->clutch) op.reanchor(*f, in.X_CT, in.have_tracker);  // the clutch engaging on this frame's own poses
  if (in.have_head) {
    static ulna::control::HeadTrack track;
    static double t = 0.0;
    const ulna::control::NeckConfig config;
    ulna::HeadSample h = in.head;
    h.t = t += 0.011;
    if (ulna::control::accepted(ulna::control::check_head(config, track, h, t))) {
      for (int n : {2, 3}) {
        ulna::control::NeckChain chain;
        chain.n = n;
        chain.axis_B = {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
        chain.lower = {-1.4, -0.6, -0.5};
        chain.upper = {1.4, 0.75, 0.5};
        std::array<double, ulna::control::kMaxNeckJoints> theta{};
        const double residual = ulna::control::solve_neck(chain, track.last.toRotationMatrix(), theta);
        if (!std::isfinite(residual)) __builtin_trap();
        for (int k = 0; k < n; ++k) {
          if (!(theta[k] >= chain.lower[k] && theta[k] <= chain.upper[k])) __builtin_trap();
        }
      }
    }
  }
  std::array<ulna::TrackerSample, 2> s;
  std::array<bool, 2> have{};
  op.samples(*f, 1.0, s, have);
  for (int k = 0; k < 2; ++k) {
    if (have[k] && (!s[k].X_ST.p.allFinite() || !s[k].X_ST.R.allFinite())) __builtin_trap();
    std::array<double, ulna::hand::kHumanJoints> angles;
    if (op.hand_angles(*f, k, angles)) {
      for (const double a : angles) {
        if (!std::isfinite(a)) __builtin_trap();
      }
    }
  }
  return 0;
}
