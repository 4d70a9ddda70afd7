// ulna — the Dex3-1's pressure arrays as ulna's touch sensors (docs/unitree.md, "The Dex3's
// state and touch"). Each element of HandState_.press_sensor_state is one 3 x 4 array of taxels
// on one pad of the hand; its 12 readings, in Unitree's unit, become one touch reading [N] on
// the model's touch sensor of that pad (`left_index_touch`, ...), which the force feedback turns
// into the glove's force (docs/hands.md). Plain code on plain data: no DDS here.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "ulna/robot.hpp"

namespace ulna::unitree {

/// The pads ulna's G1 model has touch sensors on (models/unitree_g1/g1.xml).
enum class Dex3Pad : std::uint8_t { kNone, kThumb, kIndex, kMiddle, kPalm };
inline constexpr std::size_t kDex3Pads = 5;       ///< Dex3Pad's values
inline constexpr std::size_t kDex3Taxels = 12;    ///< PressSensorState_::pressure, a 3 x 4 array
inline constexpr std::size_t kDex3MaxArrays = 9;  ///< the arrays read per hand (more are ignored)

struct Dex3TouchConfig {
  /// One taxel's force per unit of Unitree's pressure [N/unit]. Unitree publishes no unit: a
  /// chosen default, to be calibrated on the hand (`ulna run --dex3-pressure-scale`).
  double pressure_scale = 1e-5;
  /// A taxel reading outside [0, pressure_max] (or not finite) is rejected and counted, and adds
  /// nothing [Unitree's unit]
  double pressure_max = 1e7;
  /// press_sensor_state[k] lies on placement[k]. Unitree publishes no placement in text (only
  /// drawings on its support site, not read for this): the default is an assumption, the motors'
  /// finger order (thumb, middle, index), each finger's two arrays on it, then three on the palm
  std::array<Dex3Pad, kDex3MaxArrays> placement{Dex3Pad::kThumb,  Dex3Pad::kThumb, Dex3Pad::kMiddle,
                                                Dex3Pad::kMiddle, Dex3Pad::kIndex, Dex3Pad::kIndex,
                                                Dex3Pad::kPalm,   Dex3Pad::kPalm,  Dex3Pad::kPalm};
};

/// One hand's touch sensors (indices into RobotInfo::touch_sensors by Dex3Pad; -1: none).
struct Dex3TouchSlots {
  std::array<int, kDex3Pads> slot{-1, -1, -1, -1, -1};
};

/// The touch sensors of `hand` (0 left, 1 right): "{left,right}_{thumb,index,middle,palm}_touch".
Dex3TouchSlots dex3_touch_slots(const RobotInfo& info, int hand);

/// One hand state's arrays (`arrays` of them, 12 taxels each in `pressure`, array-major) into
/// `touch`: every slot of the hand is set to the sum over its pads' arrays of the valid taxels
/// times pressure_scale [N]. Returns the taxels rejected.
long dex3_touch(std::span<const float> pressure, std::size_t arrays, const Dex3TouchConfig& c, const Dex3TouchSlots& slots,
                std::span<double> touch) noexcept;

}  // namespace ulna::unitree
