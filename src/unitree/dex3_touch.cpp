// ulna — the Dex3-1's pressure arrays as touch sensors: dex3_touch.hpp.
#include "unitree/dex3_touch.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace ulna::unitree {

Dex3TouchSlots dex3_touch_slots(const RobotInfo& info, int hand) {
  static constexpr const char* kPadNames[kDex3Pads] = {"", "thumb", "index", "middle", "palm"};
  Dex3TouchSlots s;
  const std::string side = hand == 0 ? "left_" : "right_";
  for (std::size_t p = 1; p < kDex3Pads; ++p) s.slot[p] = info.touch_index(side + kPadNames[p] + "_touch");
  return s;
}

long dex3_touch(std::span<const float> pressure, std::size_t arrays, const Dex3TouchConfig& c, const Dex3TouchSlots& slots,
                std::span<double> touch) noexcept {
  std::array<double, kDex3Pads> force{};  // per pad [N]
  long rejected = 0;
  const std::size_t n = std::min({arrays, kDex3MaxArrays, pressure.size() / kDex3Taxels});
  for (std::size_t a = 0; a < n; ++a) {
    const auto pad = static_cast<std::size_t>(c.placement[a]);
    for (std::size_t k = 0; k < kDex3Taxels; ++k) {
      const double v = pressure[a * kDex3Taxels + k];
      if (!std::isfinite(v) || v < 0.0 || v > c.pressure_max) {
        ++rejected;  // never reaches the glove
        continue;
      }
      force[pad] += c.pressure_scale * v;
    }
  }
  for (std::size_t p = 1; p < kDex3Pads; ++p) {
    const int i = slots.slot[p];
    if (i >= 0 && static_cast<std::size_t>(i) < touch.size()) touch[static_cast<std::size_t>(i)] = force[p];
  }
  return rejected;
}

}  // namespace ulna::unitree
