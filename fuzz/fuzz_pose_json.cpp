// `ulna ik` and `ulna fk` input lines: poses and joint angles; and the IK on what passes.
#include <cmath>
#include <sstream>

#include "fuzz_common.hpp"
#include "io/json_input.hpp"
#include "io/pose_json.hpp"
#include "ulna/arm_kinematics.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(ulna::fuzz::text(data, size));
  ulna::io::JsonLinesReader lines(in);
  nlohmann::json j;
  std::string why;
  ulna::ArmIkSolver solver{ulna::ArmParams{}};
  while (lines.next(j, why)) {
    if (j.is_discarded()) continue;
    ulna::io::PoseSample s;
    if (ulna::io::parse_pose_sample(j, s).empty()) {
      const ulna::IkResult r = solver.solve(s.X);
      if (r.ok()) {
        for (double q : r.q) {
          if (!std::isfinite(q)) __builtin_trap();  // a solved pose has finite angles
        }
      }
    }
    ulna::ArmAngles q{};
    if (ulna::io::parse_arm_angles(j, q).empty()) (void)ulna::forward_kinematics(ulna::ArmParams{}, q);
  }
  return 0;
}
