// Named joint configurations (`ulna check`, `ulna mass`, `--joints`): {"joints": {...}}.
#include <cmath>
#include <sstream>

#include "fuzz_common.hpp"
#include "io/joint_json.hpp"
#include "io/json_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ulna::RobotInfo info = [] {
    ulna::RobotInfo r;
    for (const char* n : {"right_shoulder_pitch", "right_elbow", "left_elbow", "left_wrist_yaw"})
      r.joints.push_back({n, -2.0, 2.0, 10.0});
    return r;
  }();
  std::istringstream in(ulna::fuzz::text(data, size));
  ulna::io::JsonLinesReader lines(in);
  nlohmann::json j;
  std::string why;
  std::vector<double> q;
  while (lines.next(j, why)) {
    if (j.is_discarded()) continue;
    const nlohmann::json& obj = j.is_object() && j.contains("joints") ? j["joints"] : j;
    if (ulna::io::parse_named_joints(obj, info, q).empty()) {
      for (double v : q) {
        if (!std::isfinite(v)) __builtin_trap();
      }
    }
  }
  return 0;
}
