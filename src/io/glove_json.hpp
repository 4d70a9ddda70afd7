// Glove configurations as JSON (docs/hands.md): a layout (built-in or described), its
// calibration, and optionally the robot hand map.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "ulna/hand/glove.hpp"

namespace ulna::io {

struct GloveConfig {
  hand::GloveLayout layout;
  hand::RobotHandMap robot = hand::ulna_hand_map();
  nlohmann::json calibration;  ///< residuals, verdict, problems (as written by `ulna glove calibrate`)
};

/// Reads a glove configuration file. Throws std::runtime_error saying what is wrong.
GloveConfig read_glove_config(const std::string& path);
GloveConfig glove_config_from_json(const nlohmann::json& j);
nlohmann::json to_json(const hand::GloveLayout& layout);

}  // namespace ulna::io
