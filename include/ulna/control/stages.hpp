// ulna — the control cycle's stages, in the order Controller::step runs them every cycle: for
// each side its input gate, retargeting, mode, targets and shaping; then the neck's; then
// avoidance and the torque laws over the whole robot. Each is a file of its own
// (include/ulna/control/<file>.hpp) with its own config and state. docs/architecture.md ("One
// tracker sample, from the operator to a torque") lists them in this order (a test,
// tests/docs/test_stage_order.cpp, holds the docs to this enum); Controller::step calls them
// in it, which its comments name and a reader checks: no test sees the calls' order.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace ulna::control {

enum class Stage : std::uint8_t {
  kInputGate,    ///< every new tracker and glove sample judged and counted (input_gate.hpp, input_check.hpp)
  kRetarget,     ///< an accepted tracker pose filtered, then the elbow-first IK (retarget.hpp)
  kModeMachine,  ///< tracking, holding, a safe stop, from the input's freshness (mode_machine.hpp)
  kTargets,      ///< the joint targets within the limits; the glove's wrist and hand (targets.hpp)
  kShaping,      ///< each command follows its target within the velocity and acceleration limits (shaping.hpp)
  kNeck,         ///< the head's samples gated, filtered and solved to the neck's targets, shaped (neck.hpp)
  kAvoidance,    ///< the commanded configuration kept from self-interference (avoidance.hpp)
  kTorqueLaws,   ///< the torques at the measured configuration; the interlock's brake (torque_laws.hpp)
};

inline constexpr int kStages = 8;
static_assert(kStages == static_cast<int>(Stage::kTorqueLaws) + 1);
/// Each stage's file name (include/ulna/control/<name>.hpp), in Stage order.
inline constexpr std::array<std::string_view, kStages> kStageFiles = {"input_gate", "retarget", "mode_machine", "targets",
                                                                      "shaping",    "neck",     "avoidance",    "torque_laws"};

}  // namespace ulna::control
