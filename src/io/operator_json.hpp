// Operator calibrations as JSON (`ulna calibrate`, `ulna import-bvh --operator-out`).
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "ulna/operator.hpp"

namespace ulna::io {

nlohmann::json to_json(const op::OperatorModel& m);
op::OperatorModel operator_from_json(const nlohmann::json& j);
/// Throws std::runtime_error saying what is wrong.
op::OperatorModel read_operator(const std::string& path);

}  // namespace ulna::io
