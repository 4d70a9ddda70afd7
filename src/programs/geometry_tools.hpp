// The geometric simulator from the command line (docs/geometry.md): `ulna mass` (each arm's mass
// properties), `ulna check` (interference between the arms, hands and body) for each robot
// configuration on stdin, and `ulna geometry pairs` (how avoidance treats each pair, and why).
// Each returns its exit code: 0, or 1 when a line could not be answered (said in its output).
#pragma once

#include <string>

namespace ulna::programs {

int run_mass(const std::string& model_path);
/// Every pair closer than `margin` [m] listed per line.
int run_check(const std::string& model_path, double margin);
int run_pairs(const std::string& model_path);

}  // namespace ulna::programs
