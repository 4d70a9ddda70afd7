// `ulna ik` and `ulna fk`: the seed's arm kinematics over JSON Lines (docs/formats.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <string>

#include "commands.hpp"
#include "io/pose_json.hpp"
#include "ulna/arm_kinematics.hpp"

namespace ulna::cli {
namespace {

using nlohmann::json;

struct ArmOptions {
  double upper_arm = 0.30;
  double forearm = 0.25;
  std::string side = "right";
  std::string limits = "branch";
};

void add_arm_options(CLI::App* cmd, ArmOptions& o) {
  cmd->add_option("--upper-arm", o.upper_arm, "upper-arm length e1, shoulder to elbow centre [m]")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--forearm", o.forearm, "forearm length e2, elbow centre to tracker origin [m]")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--side", o.side, "which arm: right or left")->check(CLI::IsMember({"right", "left"}))->capture_default_str();
  cmd->add_option("--limits", o.limits,
                  "joint limits: 'branch' (the unique branch of docs/kinematics.md, clamps nothing) or 'human'")
      ->check(CLI::IsMember({"branch", "human"}))
      ->capture_default_str();
}

ArmParams make_arm(const ArmOptions& o) {
  ArmParams a;
  a.upper_arm = o.upper_arm;
  a.forearm = o.forearm;
  a.side = *io::parse_side(o.side);
  a.limits = o.limits == "human" ? JointLimits::human() : JointLimits::branch();
  return a;
}

json error_line(long line, const std::string& why) { return json{{"line", line}, {"status", "error"}, {"error", why}}; }

/// One `ulna ik` output line.
json ik_line(const IkResult& r, const std::optional<double>& t, const std::string& side) {
  json out;
  if (t) out["t"] = *t;
  out["q"] = json::array({r.q[0], r.q[1], r.q[2], r.q[3], r.q[4]});
  out["elbow"] = io::to_json(r.p_SE_S);
  out["status"] = std::string(to_string(r.status));
  out["residual"] = r.residual;
  if (r.clamped_mask) {
    json clamped = json::array();
    for (int i = 0; i < kTrackedDof; ++i) {
      if (r.clamped_mask & (1u << i)) clamped.push_back(side + "_" + std::string(kArmJointSuffix[i]));
    }
    out["clamped"] = clamped;
  }
  if (r.flags & (kFlagSingularElbow | kFlagSingularShoulder)) {
    json sing = json::array();
    if (r.flags & kFlagSingularElbow) sing.push_back("elbow_straight");
    if (r.flags & kFlagSingularShoulder) sing.push_back("upper_arm_along_y");
    out["singular"] = sing;
  }
  return out;
}

int run_ik(const ArmOptions& o, bool summary) {
  const ArmParams arm = make_arm(o);
  ArmIkSolver solver(arm);
  long failed = 0;
  std::map<std::string, long> counts;
  double max_abs_residual = 0.0, solve_ns = 0.0;
  std::ios::sync_with_stdio(false);
  io::JsonLinesReader lines(std::cin);
  json j;
  std::string why;
  long total = 0;
  while (lines.next(j, why)) {
    const long line = lines.line();
    ++total;
    if (j.is_discarded()) {
      std::cout << error_line(line, why) << '\n';
      ++failed;
      ++counts["error"];
      continue;
    }
    io::PoseSample s;
    if (auto why = io::parse_pose_sample(j, s); !why.empty()) {
      std::cout << error_line(line, why) << '\n';
      ++failed;
      ++counts["error"];
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const IkResult r = solver.solve(s.X);
    solve_ns += std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    if (!r.ok()) {  // validated above; a position whose norm overflows (1e200 m) ends here
      std::cout << error_line(line, "invalid input: the pose cannot be solved (position too large?)") << '\n';
      ++failed;
      ++counts["error"];
      continue;
    }
    const json out = ik_line(r, s.t, o.side);
    std::cout << out << '\n';
    ++counts[std::string(to_string(r.status))];
    max_abs_residual = std::max(max_abs_residual, std::abs(r.residual));
  }
  std::cout.flush();
  if (summary) {
    const long solved = total - failed;
    std::cerr << "ulna ik: " << total << " lines, " << solved << " solved, " << failed << " failed (" << o.side
              << " arm, e1 = " << o.upper_arm << " m, e2 = " << o.forearm << " m)\n";
    for (const auto& [k, v] : counts) std::cerr << "  " << k << ": " << v << "\n";
    std::cerr << "  max |residual|: " << max_abs_residual << " m\n";
    if (solved > 0) std::cerr << "  mean solve time (incl. clock): " << solve_ns / solved << " ns\n";
  }
  return failed > 0 ? 1 : 0;
}

int run_fk(const ArmOptions& o) {
  const ArmParams arm = make_arm(o);
  long failed = 0;
  io::JsonLinesReader lines(std::cin);
  json j;
  std::string why;
  while (lines.next(j, why)) {
    ArmAngles q{};
    double t = 0.0;
    if (!j.is_discarded()) why = io::parse_arm_angles(j, q);
    if (why.empty() && j.is_object()) why = io::get_finite(j, "t", t, /*required=*/false);
    if (!why.empty()) {
      std::cout << error_line(lines.line(), why) << '\n';
      ++failed;
      continue;
    }
    const ArmFrames f = forward_kinematics(arm, q);
    json out{{"p", io::to_json(f.tracker.p)}, {"R", io::to_json(f.tracker.R)}, {"elbow", io::to_json(f.elbow.p)}};
    if (j.is_object() && j.contains("t")) out["t"] = t;
    std::cout << out << '\n';
  }
  return failed > 0 ? 1 : 0;
}

/// --model, --chain, --tracker-body: any robot's arm instead of the ideal one.
void add_chain_options(CLI::App* cmd, ChainCliOptions& c) {
  cmd->add_option("--model", c.model, "a robot's description (MJCF or URDF): solve its arm chain (`ulna arm` shows it)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--chain", c.chains, "with --model: side=J1,J2,... the chain's joints, torso to forearm");
  cmd->add_option("--tracker-body", c.trackers, "with --model: side=BODY, the tracker frame's body");
}

int dispatch(const ArmOptions& o, const ChainCliOptions& c, bool summary, bool ik) {
  if (c.model.empty()) {
    if (!c.chains.empty() || !c.trackers.empty()) throw CLI::ValidationError("--chain, --tracker-body", "need --model");
    return ik ? run_ik(o, summary) : run_fk(o);
  }
#ifdef ULNA_HAVE_SIM
  ChainCliOptions with_side = c;
  with_side.side = o.side;
  return run_chain(with_side, summary, ik);
#else
  throw std::runtime_error("--model needs MuJoCo (this ulna was built without it)");
#endif
}

}  // namespace

void register_kinematics(CLI::App& app) {
  static ArmOptions ik_opts, fk_opts;
  static ChainCliOptions ik_chain, fk_chain;
  static bool summary = false;

  auto* ik = app.add_subcommand("ik", "elbow-first inverse kinematics: tracker poses in, joint angles out");
  ik->footer(
      "Reads JSON Lines on stdin, one tracker pose per line, in the shoulder frame (X forward,\n"
      "Y toward the left shoulder, Z up); R is row-major and its columns are the tracker's axes:\n"
      "  {\"t\": 0.0, \"p\": [x, y, z], \"R\": [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]]}\n"
      "  {\"p\": [x, y, z], \"quat\": [w, x, y, z]}\n"
      "Writes one line per input line:\n"
      "  {\"t\": 0.0, \"q\": [q1..q5], \"elbow\": [x, y, z], \"status\": \"ok\", \"residual\": r}\n"
      "status is ok, singular, clamped or inconsistent (|elbow| != e1; residual says by how much);\n"
      "a bad line gives {\"line\": n, \"status\": \"error\", \"error\": \"why\"} and the exit status is 1.\n\n"
      "With --model, any robot's arm (docs/arm_chains.md): the tracker frame's pose in the model's world\n"
      "(every joint outside the chain at qpos0), or an `ulna fk --model` line, in; out\n"
      "  {\"q\": [chain joints], \"status\": s, \"residual\": r, \"residuals\": {...}, \"iterations\": n, \"elbow\": [x, y, z]}\n"
      "(status not_converged where no start converged; the residual is the worst of the elbow's [m], the\n"
      "forearm direction's and, where a joint can roll the forearm, its roll's [rad]).\n\n"
      "Examples:\n"
      "  echo '{\"p\": [0.25, 0, -0.3], \"R\": [[0,0,-1],[0,1,0],[1,0,0]]}' | ulna ik --upper-arm 0.3 --forearm 0.25\n"
      "  echo '{\"q\": [0.3, -0.2, 0.1, 1.0]}' | ulna fk --model models/unitree_h1/scene.xml | ulna ik --model "
      "models/unitree_h1/scene.xml");
  add_arm_options(ik, ik_opts);
  add_chain_options(ik, ik_chain);
  ik->add_flag("--summary", summary, "print a summary (counts by status, residuals, time) on stderr");
  ik->callback([] { exit_code() = dispatch(ik_opts, ik_chain, summary, true); });

  auto* fk = app.add_subcommand("fk", "forward kinematics: joint angles in, tracker pose and elbow out");
  fk->footer(
      "Reads {\"q\": [q1, ..., q5]} (or 6 angles; q6 does not move the tracker) per line and writes\n"
      "  {\"p\": [x, y, z], \"R\": [[...], [...], [...]], \"elbow\": [x, y, z]}\n"
      "which `ulna ik` reads back.\n\n"
      "With --model, any robot's arm: {\"q\": [the chain's joints]} in, MuJoCo's pose of the tracker frame out:\n"
      "  {\"tracker\": {\"p\": [...], \"R\": [...]}, \"elbow\": [x, y, z], \"q\": [...]}\n\n"
      "Examples:\n"
      "  echo '{\"q\": [-0.5, 0.1, 0.2, -1.2, 0.3]}' | ulna fk --side left\n"
      "  echo '{\"q\": [0.3, -0.2, 0.1, 1.0, 0.2]}' | ulna fk --model models/unitree_g1/scene.xml");
  add_arm_options(fk, fk_opts);
  add_chain_options(fk, fk_chain);
  fk->callback([] { exit_code() = dispatch(fk_opts, fk_chain, false, false); });
}

}  // namespace ulna::cli
