#include "programs/operator_tools.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>

#include <nlohmann/json.hpp>

#include "io/operator_json.hpp"
#include "io/session_json.hpp"
#include "io/terminal_text.hpp"
#include "sim/mujoco_model.hpp"
#include "sim/robot_context.hpp"
#include "teleop/teleop.hpp"
#include "ulna/operator.hpp"

namespace ulna::programs {
namespace {

using nlohmann::json;

std::array<ArmParams, 2> robot_arms(const std::string& model) { return sim::load_robot(model).arms; }

/// A calibration session's usable samples per arm, and what was not usable and why.
struct CalibrationInput {
  std::array<std::vector<op::CalibrationSample>, 2> samples;
  bool any_torso = false;
  long before_torso = 0;  ///< tracker samples before the first torso sample (no chest reference)
  long lines = 0, skipped = 0;
  std::vector<std::string> reasons;  ///< the reader's first reasons
};

CalibrationInput calibration_input(const std::string& session_path) {
  std::vector<std::string> errors;
  const Session s = io::read_session(session_path, &errors);
  for (const auto& e : errors)
    std::fprintf(stderr, "ulna calibrate: %s: %s (skipped)\n", session_path.c_str(), io::terminal_safe(e).c_str());
  CalibrationInput in;
  in.lines = s.lines_read;
  in.skipped = s.lines_skipped;
  in.reasons = s.skip_reasons;
  // with a chest tracker, every sample in its frame: the samples before its first are not usable
  in.any_torso =
      std::any_of(s.events.begin(), s.events.end(), [](const auto& e) { return e.type == OperatorEvent::Type::kTorso; });
  std::optional<Pose> torso;
  for (const auto& e : s.events) {
    if (e.type == OperatorEvent::Type::kTorso) {
      torso = e.torso;
    } else if (e.type == OperatorEvent::Type::kTracker) {
      if (!e.world)
        throw std::runtime_error(session_path +
                                 ": calibration needs tracker samples in the tracker's world frame (\"frame\": \"world\")");
      if (in.any_torso && !torso) {
        ++in.before_torso;
        continue;
      }
      in.samples[e.side].push_back({e.tracker.X_ST, torso});
    }
  }
  if (in.before_torso > 0) {
    in.reasons.push_back(std::to_string(in.before_torso) + " tracker samples before the first torso sample (no chest reference)");
  }
  return in;
}

/// No usable sample of either arm: an error saying what was read and why nothing was usable.
void require_samples(const std::string& path, const CalibrationInput& in) {
  if (!in.samples[0].empty() || !in.samples[1].empty()) return;
  std::string why = path + ": no usable calibration samples: " + std::to_string(in.lines) + " lines read, " +
                    std::to_string(in.skipped) + " skipped, " + std::to_string(in.before_torso) +
                    " tracker samples before the first torso sample";
  for (const auto& r : in.reasons) why += "\n  " + r;
  if (in.lines == 0) why += " (the session is empty: record the calibration sequence, docs/operators.md)";
  throw std::runtime_error(why);
}

}  // namespace

int run_calibrate(const std::string& session_path, const std::string& out_path) {
  const CalibrationInput in = calibration_input(session_path);
  require_samples(session_path, in);
  op::OperatorModel model;
  model.torso_reference = in.any_torso;
  json report = json::object();
  bool ok = true;
  for (int side = 0; side < 2; ++side) {
    const char* name = side == 0 ? "right" : "left";
    if (in.samples[side].empty()) {  // that arm's defaults are no calibration: marked failed, never used
      std::fprintf(stderr, "ulna calibrate: no %s-arm samples: that arm is not calibrated (NOT good enough)\n", name);
      report[name] = {{"samples", 0}, {"ok", false}, {"problems", {std::string("no samples of the ") + name + " arm"}}};
      ok = false;
      continue;
    }
    const op::ArmCalibration c = op::calibrate_arm(in.samples[side]);
    model.arms[side] = c.arm;
    ok = ok && c.ok;
    report[name] = {{"samples", c.samples},
                    {"rms_m", c.rms_m},
                    {"conditioning", c.conditioning},
                    {"axis_from_twists", c.axis_from_twists},
                    {"ok", c.ok},
                    {"problems", c.problems}};
    std::fprintf(stderr,
                 "ulna calibrate: %s arm, %d samples: shoulder (%.3f, %.3f, %.3f) m, upper arm %.3f m, tracker to "
                 "elbow %.3f m, tracker %.1f mm off the forearm axis; RMS %.2f mm; %s\n",
                 name, c.samples, c.arm.p_CS.x(), c.arm.p_CS.y(), c.arm.p_CS.z(), c.arm.upper_arm, c.arm.forearm(),
                 1000 * c.arm.mounting_offset(), 1000 * c.rms_m, c.ok ? "OK" : "NOT good enough:");
    for (const auto& p : c.problems) std::fprintf(stderr, "    %s\n", p.c_str());
  }
  if (in.before_torso + in.skipped > 0) {
    std::fprintf(stderr, "ulna calibrate: %ld of %ld lines skipped, %ld tracker samples before the first torso sample unused\n",
                 in.skipped, in.lines, in.before_torso);
  }
  if (const char* why = op::validate(model)) {
    std::fprintf(stderr, "ulna calibrate: the result is not a person's calibration: %s\n", why);
    ok = false;
  }
  json out = io::to_json(model);
  out["calibration"] = report;
  std::ofstream f(out_path);
  if (!f) throw std::runtime_error("cannot write " + out_path);
  f << out.dump(2) << '\n';
  return ok ? 0 : 1;
}

namespace {

/// `ulna retarget`'s exit code: 1 when no tracker sample was read or any could not be solved
/// (status invalid: its q are no joint targets), said on stderr with the counts.
int retarget_outcome(long lines, long skipped, long solved, long invalid) {
  if (invalid == 0 && solved > 0) return 0;
  std::fprintf(stderr,
               "ulna retarget: %ld of %ld tracker samples could not be solved (status invalid)%s; %ld of %ld lines skipped\n",
               invalid, invalid + solved, solved + invalid == 0 ? ": no tracker samples" : "", skipped, lines);
  return 1;
}

}  // namespace

int run_retarget(const std::string& model, const std::string& operator_path, const std::string& mode, double scale) {
  const auto arms = robot_arms(model);
  std::vector<std::string> errors;
  Session s = io::read_session(std::cin, &errors);
  for (const auto& e : errors) std::fprintf(stderr, "ulna retarget: %s (skipped)\n", io::terminal_safe(e).c_str());
  if (const long dropped = teleop::retarget_session(s, operator_path, mode, scale, arms)) {
    std::fprintf(stderr, "ulna retarget: %ld tracker samples before the first torso sample skipped\n", dropped);
  }
  long solved = 0, invalid = 0;
  std::array<ArmIkSolver, 2> ik = {ArmIkSolver(arms[0]), ArmIkSolver(arms[1])};
  std::array<double, 2> wrist = {0.0, 0.0};
  json line;
  double line_t = -1e300;
  auto flush = [&] {
    if (!line.is_null()) std::cout << line.dump() << '\n';
    line = json();
  };
  for (const auto& e : s.events) {
    if (e.type == OperatorEvent::Type::kGlove) {
      wrist[e.side] = e.glove.wrist_pitch;
      continue;
    }
    if (e.type != OperatorEvent::Type::kTracker) continue;
    if (e.t != line_t) {
      flush();
      line_t = e.t;
      line = json{{"t", e.t}};
    }
    const IkResult r = ik[e.side].solve(e.tracker.X_ST);
    ++(r.status == IkStatus::kInvalidInput ? invalid : solved);
    json q = json::array();
    for (int k = 0; k < kTrackedDof; ++k) q.push_back(r.q[k]);
    q.push_back(wrist[e.side]);
    line[e.side == 0 ? "right" : "left"] = {{"q", q}, {"status", std::string(to_string(r.status))}};
  }
  flush();
  return retarget_outcome(s.lines_read, s.lines_skipped, solved, invalid);
}

namespace {

/// Per arm, the fraction of the clip's samples that posture retargeting puts beyond the
/// robot's joint limits (clamped).
std::array<double, 2> clamped_fractions(const io::BvhImport& imp, const std::array<ArmParams, 2>& arms) {
  std::array<ArmIkSolver, 2> ik = {ArmIkSolver(arms[0]), ArmIkSolver(arms[1])};
  std::array<long, 2> clamped{}, total{};
  std::optional<Pose> chest;
  const OperatorEvent* torso = nullptr;
  for (const auto& e : imp.session.events) {
    if (e.type == OperatorEvent::Type::kTorso) {
      chest = e.torso;
      torso = &e;
      continue;
    }
    const op::RetargetResult r =
        op::retarget(imp.op, e.side, arms[e.side], e.tracker.X_ST, chest, {}, measured_shoulder(torso, e.side));
    const IkResult q = ik[e.side].solve(r.X_ST);
    ++total[e.side];
    clamped[e.side] += q.clamped_mask != 0 ? 1 : 0;
  }
  return {total[0] ? static_cast<double>(clamped[0]) / total[0] : 0.0,
          total[1] ? static_cast<double>(clamped[1]) / total[1] : 0.0};
}

json import_report(const std::string& path, const io::Bvh& bvh, const io::BvhImport& imp, const std::array<double, 2>& clamped) {
  json bones = json::object();
  for (const auto& [role, name] : imp.bones.matched) bones[role] = name;
  const Eigen::Matrix3d& C = imp.R_WC_reference;
  const auto axis = [&C](int k) { return json::array({C(0, k), C(1, k), C(2, k)}); };
  return {{"file", path},
          {"joints", bvh.joints.size()},
          {"frames", bvh.frames.size()},
          {"frame_time_s", bvh.frame_time},
          {"bones", bones},
          {"scale_m_per_unit", imp.units.scale},
          {"unit", imp.units.unit},
          {"scale_from", imp.units.from},
          {"reference_frame", imp.reference_frame},
          {"chest_axes_world", {{"forward", axis(0)}, {"left", axis(1)}, {"up", axis(2)}}},
          {"chest_bone_offset_deg", imp.chest_bone_offset * 180.0 / M_PI},
          {"chest_frame", imp.chest_frame},
          {"chest_drift_deg", imp.chest_drift * 180.0 / M_PI},
          {"up_axis", imp.up.name},
          {"up_from", imp.up.from},
          {"clamped_fraction", {{"right", clamped[0]}, {"left", clamped[1]}}}};
}

}  // namespace

int run_import_bvh(const std::string& path, const std::string& out, const std::string& op_out, const std::string& report_path,
                   const std::string& model, const io::BvhImportOptions& o) {
  const io::Bvh bvh = io::read_bvh(path);
  io::BvhImport imp;
  try {
    imp = io::import_bvh(bvh, o);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (const char* why = op::validate(imp.op)) {
    throw std::runtime_error(path + ": the skeleton does not give a person's arms (" + why +
                             "); check --scale (file units to metres) and the bone names");
  }
  std::ofstream f(out);
  if (!f) throw std::runtime_error("cannot write " + out);
  io::write_session(f, imp.session);
  std::string bones;
  for (const auto& [role, name] : imp.bones.matched)
    bones += (bones.empty() ? "" : ", ") + role + " " + io::terminal_safe(name);  // the file's names
  std::fprintf(
      stderr,
      "ulna import-bvh: %zu joints, %zu frames at %.1f Hz -> %zu samples in %s\n  bones: %s\n"
      "  units: %s (%.6g m per unit, from the %s); up: the file's %s axis (from %s)\n"
      "  chest frame: %s; at frame %zu %.1f deg from the chest bone's axes, up to %.1f deg from them carried over the clip\n",
      bvh.joints.size(), bvh.frames.size(), 1.0 / bvh.frame_time, imp.session.events.size(), out.c_str(), bones.c_str(),
      imp.units.unit.c_str(), imp.units.scale, imp.units.from.c_str(), imp.up.name.c_str(), imp.up.from.c_str(),
      imp.chest_frame == "bone" ? "carried by the chest bone" : "anatomical, from the joints in every frame", imp.reference_frame,
      imp.chest_bone_offset * 180.0 / M_PI, imp.chest_drift * 180.0 / M_PI);
  if (!op_out.empty()) {
    std::ofstream g(op_out);
    if (!g) throw std::runtime_error("cannot write " + op_out);
    g << io::to_json(imp.op).dump(2) << '\n';
    std::fprintf(stderr, "  operator calibration from the skeleton: upper arm %.3f / %.3f m, forearm %.3f / %.3f m -> %s\n",
                 imp.op.arms[0].upper_arm, imp.op.arms[1].upper_arm, imp.op.arms[0].forearm(), imp.op.arms[1].forearm(),
                 op_out.c_str());
  }
  if (!report_path.empty()) {
    const auto clamped = clamped_fractions(imp, robot_arms(model));
    std::ofstream r(report_path);
    if (!r) throw std::runtime_error("cannot write " + report_path);
    r << import_report(path, bvh, imp, clamped).dump(2) << '\n';
    std::fprintf(stderr, "  retargeted onto the robot: %.1f %% / %.1f %% of the samples clamped by its limits -> %s\n",
                 100 * clamped[0], 100 * clamped[1], report_path.c_str());
  }
  return 0;
}

}  // namespace ulna::programs
