// Glove configurations as JSON (docs/hands.md): a layout (built-in or described), its
// calibration, and optionally the robot hand map.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <string>
#include <vector>

#include "ulna/hand/glove.hpp"

namespace ulna::io {

inline constexpr std::size_t kMaxGloveSensors = 256;  ///< sensors of one glove layout

struct GloveConfig {
  hand::GloveLayout layout;
  hand::RobotHandMap robot = hand::ulna_hand_map();
  bool robot_given = false;    ///< the file has its own "robot_hand" (else ulna's hand, one to one)
  nlohmann::json calibration;  ///< residuals, verdict, problems (as written by `ulna glove calibrate`)
};

/// Reads a glove configuration file. Throws std::runtime_error naming the file and what is
/// wrong (a syntax error with its line and column). glove_config_from_json may also throw
/// nlohmann::json::exception for a value of the wrong type.
GloveConfig read_glove_config(const std::string& path);
GloveConfig glove_config_from_json(const nlohmann::json& j);
nlohmann::json to_json(const hand::GloveLayout& layout);

/// A robot hand map, the "robot_hand" object of a glove configuration (docs/hands.md): joints,
/// map entries {"robot", "human", "weight", "side"} ("side": only that hand's; none: both).
/// Throws std::runtime_error saying what is wrong.
hand::RobotHandMap robot_hand_from_json(const nlohmann::json& robot_hand);
/// A file {"robot_hand": {...}} (a robot's hand map beside its model). Throws std::runtime_error
/// naming the file.
hand::RobotHandMap read_robot_hand(const std::string& path);

/// A raw glove sample {"glove_raw": [...]}: exactly `n` finite numbers (one per sensor of
/// the layout). Returns "" or why not.
std::string parse_glove_raw(const nlohmann::json& j, std::size_t n, std::vector<double>& raw);

}  // namespace ulna::io
