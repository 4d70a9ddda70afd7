// Any robot's arm chains (docs/arm_chains.md): `ulna arm` (the chain each side's joints make,
// and how it is solved) and `ulna ik|fk --model` (JSON lines in and out). Each returns its exit
// code: 0, or 1 when a line could not be answered (said in its output line). A --chain or
// --tracker-body that is not a chain of the model throws sim::ChainSpecError (a usage error).
#pragma once

#include <string>
#include <vector>

namespace ulna::programs {

/// Any robot's arm chain for `ulna ik|fk --model`.
struct ChainOptions {
  std::string model;  ///< MJCF or URDF
  std::string side = "right";
  std::vector<std::string> chains;    ///< --chain side=J1,J2,...
  std::vector<std::string> trackers;  ///< --tracker-body side=BODY
};

/// `ulna arm`: both sides' chains of `model` described (JSON on stdout); 1 when none was found.
int run_arm(const std::string& model, const std::vector<std::string>& chains, const std::vector<std::string>& trackers);
/// Poses on stdin, joint angles on stdout (`summary`: counts on stderr too).
int run_chain_ik(const ChainOptions& o, bool summary);
/// Joint angles on stdin, poses on stdout.
int run_chain_fk(const ChainOptions& o);

}  // namespace ulna::programs
