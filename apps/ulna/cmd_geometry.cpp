// `ulna mass`, `ulna check`, `ulna geometry pairs`: the geometric simulator (the seed's model
// of the robot for mass properties and interference); the programs are in
// src/programs/geometry_tools.cpp, this parses. (`ulna bench geometry`: cmd_bench.cpp.)
#include <string>

#include "commands.hpp"
#include "programs/geometry_tools.hpp"

namespace ulna::cli {

void register_geometry(CLI::App& app) {
  static std::string mass_model, check_model;
  static double margin = 0.05;
  const char* config_help =
      "Reads JSON Lines on stdin, one robot configuration per line:\n"
      "  {\"qpos\": [...]}                      the model's qpos order (all of it), or\n"
      "  {\"joints\": {\"right_elbow\": -1.0}}    by name; robot joints not named are 0\n";
  auto* mass = app.add_subcommand("mass", "mass properties of each arm (the geometric simulator)");
  mass->footer(std::string(config_help) +
               "Writes per line, for \"right\" and \"left\": mass [kg], com [m], inertia_shoulder and\n"
               "inertia_com [kg m^2] (base frame), joints (q1..q6), M (6x6 joint-space inertia, armature\n"
               "included) and gravity (6 holding torques [N m]).\n\n"
               "Example:\n  echo '{\"joints\": {\"right_elbow\": -1.2}}' | ulna mass --model models/scene.xml");
  mass->add_option("--model", mass_model, "MJCF scene (default: models/scene.xml)");
  mass->callback([] { exit_code() = programs::run_mass(mass_model); });

  auto* check = app.add_subcommand("check", "interference between the arms, hands and body");
  check->footer(std::string(config_help) +
                "Writes per line {\"min\": {\"arm_arm\": d, \"arm_hand\": d, \"hand_hand\": d, \"body\": d},\n"
                "\"pairs\": [{\"a\", \"b\", \"category\", \"distance\", \"p_a\", \"p_b\"}], \"colliding\": bool}:\n"
                "signed distances [m] (negative = penetration), witness points in the base frame, every\n"
                "pair closer than the margin.\n\n"
                "Example:\n  echo '{\"joints\": {\"right_shoulder_roll\": 0.8}}' | ulna check --margin 0.1");
  check->add_option("--model", check_model, "MJCF scene (default: models/scene.xml)");
  check->add_option("--margin", margin, "list pairs closer than this [m] (0 to 10)")
      ->check(finite_number(0.0, false, 10.0))
      ->capture_default_str();
  check->callback([] { exit_code() = programs::run_check(check_model, margin); });

  static std::string pairs_model;
  auto* geometry = app.add_subcommand("geometry", "the geometric model's decisions");
  geometry->require_subcommand(1);
  auto* pairs = geometry->add_subcommand("pairs", "how avoidance treats each pair of the robot's geoms, and why");
  pairs->footer(
      "Writes one JSON object: counts per rule and, per pair, {\"a\", \"b\", \"category\", \"rule\"\n"
      "(scaled: the seed's pairs, slowed within the band; guarded: the robot against itself, held at\n"
      "\"limit\" [m] and retreating inside it; excluded: cannot touch), \"why\", \"rest_distance\" [m],\n"
      "\"min_over_joints\" [m] (the closest over the joints between the bodies, null: on different\n"
      "branches), \"joints_between\"} (docs/geometry.md, \"Pair decisions\").\n\n"
      "Example:\n  ulna geometry pairs --model models/unitree_g1/scene.xml");
  pairs->add_option("--model", pairs_model, "MJCF scene (default: models/scene.xml)");
  pairs->callback([] { exit_code() = programs::run_pairs(pairs_model); });
}

}  // namespace ulna::cli
