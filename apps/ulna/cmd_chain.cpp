// `ulna arm` and `ulna ik|fk --model`: any robot's arm chains (docs/arm_chains.md); the
// programs are in src/programs/chain_tools.cpp, this parses their options.
#include <string>
#include <vector>

#include "commands.hpp"
#include "programs/chain_tools.hpp"
#include "sim/arm_chain_mujoco.hpp"

namespace ulna::cli {
namespace {

/// `f()`, a --chain or --tracker-body that is not a chain of the model a usage error (exit 2).
template <class F>
int with_usage_errors(F f) {
  try {
    return f();
  } catch (const sim::ChainSpecError& e) {
    throw CLI::ValidationError(e.what());
  }
}

}  // namespace

int run_chain(const ChainCliOptions& o, bool summary, bool ik) {
  return with_usage_errors([&] { return ik ? programs::run_chain_ik(o, summary) : programs::run_chain_fk(o); });
}

void register_chain(CLI::App& app) {
  static std::string model;
  static std::vector<std::string> chains, trackers;
  auto* arm = app.add_subcommand("arm", "a robot's arm chains, read from its description (MJCF or URDF), as JSON");
  arm->footer(
      "Finds each arm by name (the elbow: a hinge joint of that side named like one; the chain: every\n"
      "hinge joint from where the arms part down to it, then the forearm roll; the tracker frame: the\n"
      "forearm body or its {side}_tracker site) and prints its joints (axes and points in the model's\n"
      "world, every other joint at qpos0), class, lengths, offsets, limits and how the IK solves it\n"
      "(docs/arm_chains.md).\n\n"
      "Examples:\n  ulna arm --model models/unitree_g1/scene.xml\n"
      "  ulna arm --model models/unitree_h1/scene.xml --chain right=right_shoulder_pitch,right_shoulder_roll,"
      "right_shoulder_yaw,right_elbow --tracker-body right=right_elbow_link   # given, not found by name");
  arm->add_option("--model", model, "MJCF or URDF")->required()->check(CLI::ExistingFile);
  arm->add_option("--chain", chains, "side=J1,J2,...: the chain's joints, torso to forearm (repeat per side)");
  arm->add_option("--tracker-body", trackers, "side=BODY: the body whose frame is the tracker frame");
  arm->callback([] { exit_code() = with_usage_errors([] { return programs::run_arm(model, chains, trackers); }); });
}

}  // namespace ulna::cli
