// `ulna calibrate`, `ulna retarget`, `ulna import-bvh`: real operators (docs/operators.md); the
// programs are in src/programs/operator_tools.cpp, this parses their options.
#include <string>

#include "commands.hpp"
#include "io/bvh.hpp"
#include "programs/operator_tools.hpp"

namespace ulna::cli {

namespace {

void register_calibrate(CLI::App& app) {
  static std::string cal_session, cal_out;
  auto* cal = app.add_subcommand("calibrate", "calibrate the operator: shoulder centres, tracker mounting, arm lengths");
  cal->footer(
      "Reads a session of tracker samples in the tracker's world frame (\"frame\": \"world\"; ulna's\n"
      "axes: X forward, Y left, Z up), with torso samples if a chest tracker is worn, recorded while\n"
      "the operator: starts with the arm hanging straight, palm facing backward; raises it forward\n"
      "and sideways; bends the elbow; twists the forearm. Writes operator.json; exits 1 with the\n"
      "reasons when the sequence is not good enough.\n\nExample:\n  ulna calibrate --session calib.jsonl --out operator.json");
  cal->add_option("--session", cal_session, "calibration session")->required()->check(CLI::ExistingFile);
  cal->add_option("--out", cal_out, "operator calibration to write")->required();
  cal->callback([] { exit_code() = programs::run_calibrate(cal_session, cal_out); });
}

void register_retarget(CLI::App& app) {
  static std::string rt_model, rt_operator, rt_mode = "posture";
  static double rt_scale = 0.0;
  auto* rt = app.add_subcommand("retarget", "robot joint targets for a session, without simulating");
  rt->footer(
      "Reads a session on stdin; writes one line per tracker time stamp:\n"
      "  {\"t\": t, \"right\": {\"q\": [q1, ..., q6], \"status\": s}, \"left\": {...}}\n"
      "(a side without a sample at that time is omitted; q6 is the glove's wrist pitch).\n\n"
      "Example:\n  ulna retarget --operator operator.json --retarget position < session.jsonl");
  rt->add_option("--model", rt_model, "MJCF scene (default: models/scene.xml)");
  rt->add_option("--operator", rt_operator, "operator calibration (for world-frame samples)")->check(CLI::ExistingFile);
  rt->add_option("--retarget", rt_mode, "posture or position")
      ->check(CLI::IsMember({"posture", "position"}))
      ->capture_default_str();
  rt->add_option("--scale", rt_scale, "position mode scale (default: the arm-length ratio)")->check(kNonNegative);
  rt->callback([] { exit_code() = programs::run_retarget(rt_model, rt_operator, rt_mode, rt_scale); });
}

void register_import_bvh(CLI::App& app) {
  static std::string bvh_path, bvh_out, bvh_op, bvh_report, bvh_model;
  static io::BvhImportOptions bo;
  auto* bvh = app.add_subcommand("import-bvh", "motion capture (BVH) to a session and the skeleton's calibration");
  bvh->footer(
      "Turns the skeleton's forearm bones into tracker samples on the wrists (world frame), its\n"
      "anatomical chest frame (up along the spine, left along the shoulders, measured in every frame;\n"
      "--chest-frame bone: at the reference frame, then carried by the chest bone) and its shoulder\n"
      "centres into torso samples, and with --operator-out writes the calibration the skeleton\n"
      "implies; any rest pose and bone-axis convention imports to the same motion. The file's up\n"
      "axis comes from the spine unless --up is given. The bones are found by structure (the pelvis where the legs and\n"
      "the spine branch, the shoulder joint past collars and twist bones) and their names' common schemes (CMU,\n"
      "mixamorig:, UpperArm_R, rShldr, Bip01_R_UpperArm, ...) and printed; the flags below override the arms and chest.\n"
      "The units come from the skeleton's bone lengths (its height along them, or its arm) unless --scale is given.\n\n"
      "Example:\n  ulna import-bvh data/bvh/test_arms.bvh --out arms.jsonl --operator-out operator.json --report import.json\n"
      "  ulna run --headless --session arms.jsonl --operator operator.json --retarget posture");
  bvh->add_option("file", bvh_path, "BVH file")->required()->check(CLI::ExistingFile);
  bvh->add_option("--out", bvh_out, "session file to write")->required();
  bvh->add_option("--operator-out", bvh_op, "write the skeleton's operator calibration here");
  bvh->add_option("--report", bvh_report,
                  "write what was matched, the units, the chest frame and the clamped fractions here (JSON)");
  bvh->add_option("--model", bvh_model, "the robot for --report's clamped fractions (default: the bundled scene)");
  bvh->add_option("--scale", bo.scale, "file units to metres (default: from the skeleton's size)")->check(kPositive);
  bvh->add_option("--reference-frame", bo.reference_frame,
                  "the frame that defines the anatomical frames (negative: from the end)")
      ->capture_default_str();
  bvh->add_option("--up", bo.up, "the file's up axis: auto (from the spine), y, z, x, -y, -z, -x")
      ->check(CLI::IsMember({"auto", "y", "z", "x", "-y", "-z", "-x", "+y", "+z", "+x"}))
      ->capture_default_str();
  bvh->add_option("--chest-frame", bo.chest_frame,
                  "torso reference: joints (the anatomical frame in every frame) or bone (carried by the chest bone)")
      ->check(CLI::IsMember({"joints", "bone"}))
      ->capture_default_str();
  bvh->add_option("--chest", bo.chest, "chest bone (default: where the arms meet)");
  bvh->add_option("--right-arm", bo.right_arm, "right upper-arm bone");
  bvh->add_option("--right-forearm", bo.right_forearm, "right forearm bone");
  bvh->add_option("--right-hand", bo.right_hand, "right hand bone");
  bvh->add_option("--left-arm", bo.left_arm, "left upper-arm bone");
  bvh->add_option("--left-forearm", bo.left_forearm, "left forearm bone");
  bvh->add_option("--left-hand", bo.left_hand, "left hand bone");
  bvh->callback([] { exit_code() = programs::run_import_bvh(bvh_path, bvh_out, bvh_op, bvh_report, bvh_model, bo); });
}

}  // namespace

void register_operator(CLI::App& app) {
  register_calibrate(app);
  register_retarget(app);
  register_import_bvh(app);
}

}  // namespace ulna::cli
