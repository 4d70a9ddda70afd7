#include "programs/chain_tools.hpp"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>

#include <nlohmann/json.hpp>

#include "io/pose_json.hpp"
#include "sim/arm_chain_mujoco.hpp"
#include "sim/mujoco_model.hpp"
#include "sim/robot_context.hpp"

namespace ulna::programs {
namespace {

using nlohmann::json;

std::array<sim::ChainSpec, 2> specs_of(const std::vector<std::string>& chains, const std::vector<std::string>& trackers) {
  std::array<sim::ChainSpec, 2> specs;
  for (const auto& c : chains) sim::parse_chain_option(c, specs, false);
  for (const auto& t : trackers) sim::parse_chain_option(t, specs, true);
  return specs;
}

/// One side's chain (a one-armed robot has only that one). A --chain or --tracker-body that is
/// not a chain of the model throws sim::ChainSpecError naming the option (a usage error).
ArmChain chain_of(const mjModel* m, const std::string& side, const std::vector<std::string>& chains,
                  const std::vector<std::string>& trackers) {
  const int s = side == "right" ? 0 : 1;
  return sim::read_arm_chain(m, s == 0 ? Side::kRight : Side::kLeft, specs_of(chains, trackers)[static_cast<std::size_t>(s)]);
}

json joint_json(const ChainJoint& j) {
  return {{"name", j.name},  {"axis", io::to_json(j.axis)}, {"point", io::to_json(j.point)}, {"q0", j.q0}, {"lower", j.lower},
          {"upper", j.upper}};
}

const char* how_solved(ChainClass c) {
  switch (c) {
    case ChainClass::kSeed:
      return "closed form (the seed's elbow-first decomposition on these axes)";
    case ChainClass::kNearSeed:
      return "the nearest ideal arm's closed form, then Levenberg-Marquardt on the elbow, the forearm's direction, its roll";
    case ChainClass::kNoRoll:
      return "the elbow exact, then the forearm's direction; no joint can roll the forearm";
    case ChainClass::kGeneral:
      return "Levenberg-Marquardt from the previous solution, the closed-form starts and the zero configuration";
  }
  return "";
}

json chain_json(const ArmChain& c) {
  json joints = json::array(), wrist = json::array();
  for (const auto& j : c.joints) joints.push_back(joint_json(j));
  for (const auto& j : c.wrist) wrist.push_back(joint_json(j));
  return {{"class", std::string(to_string(c.cls))},
          {"solved_by", how_solved(c.cls)},
          {"joints", joints},
          {"elbow", c.joints[static_cast<std::size_t>(c.elbow)].name},
          {"roll", c.roll >= 0 ? json(c.joints[static_cast<std::size_t>(c.roll)].name) : json(nullptr)},
          {"wrist", wrist},
          {"tracker_body", c.tracker_body},
          {"tracker_site", c.tracker_site.empty() ? json(nullptr) : json(c.tracker_site)},
          {"tracker_at_zero", {{"p", io::to_json(c.X_WT0.p)}, {"R", io::to_json(c.X_WT0.R)}}},
          {"elbow_in_tracker", io::to_json(c.p_TE)},
          {"forearm_direction_in_tracker", io::to_json(c.f_T)},
          {"shoulder_centre", io::to_json(c.p_WC0)},
          {"upper_arm_m", c.upper_arm},
          {"forearm_m", c.forearm},
          {"shoulder_axes_miss_m", c.shoulder_miss},
          {"elbow_off_upper_arm_axis_m", c.elbow_offset},
          {"roll_off_elbow_m", c.roll_offset}};
}

json error_line(long line, const std::string& why) { return json{{"line", line}, {"status", "error"}, {"error", why}}; }

}  // namespace

int run_arm(const std::string& model, const std::vector<std::string>& chains, const std::vector<std::string>& trackers) {
  const sim::ModelPtr m = sim::load_model(model);
  json out{{"model", model}, {"frame", "the model's world; every joint outside the chains at qpos0"}};
  int found = 0;
  for (const char* side : {"right", "left"}) {  // each arm on its own: a one-armed robot has one
    try {
      out[side] = chain_json(chain_of(m.get(), side, chains, trackers));
      ++found;
    } catch (const sim::ChainSpecError&) {
      throw;  // a --chain that is not a chain: a usage error, not an arm the model lacks
    } catch (const std::runtime_error& e) {
      out[side] = {{"error", e.what()}};
      std::fprintf(stderr, "ulna arm: %s arm: %s\n", side, e.what());
    }
  }
  // the neck a headset aims, where the robot has one (docs/xr.md): its joints from the torso out
  out["neck"] = nullptr;
  if (found == 2) {
    try {
      const sim::RobotContext ctx = sim::load_robot(model);
      const control::NeckSetup neck = ctx.control_setup().neck;
      if (!neck.problem.empty()) {
        out["neck"] = {{"error", neck.problem}};
      } else if (neck.chain.n > 0) {
        json joints = json::array();
        for (int k = 0; k < neck.chain.n; ++k) {
          const auto& a = neck.chain.axis_B[static_cast<std::size_t>(k)];
          joints.push_back({{"name", ctx.info.joints[static_cast<std::size_t>(neck.joints[static_cast<std::size_t>(k)])].name},
                            {"axis", {a.x(), a.y(), a.z()}},
                            {"lower", neck.chain.lower[static_cast<std::size_t>(k)]},
                            {"upper", neck.chain.upper[static_cast<std::size_t>(k)]}});
        }
        out["neck"] = {{"joints", joints}, {"follows", neck.chain.n == 3 ? "the head's orientation" : "the head's forward axis"}};
      }
    } catch (const std::exception& e) {
      out["neck"] = {{"error", e.what()}};
    }
  }
  std::cout << out.dump(2) << '\n';
  return found > 0 ? 0 : 1;
}

int run_chain_fk(const ChainOptions& o) {
  const sim::ModelPtr m = sim::load_model(o.model);
  const ArmChain c = chain_of(m.get(), o.side, o.chains, o.trackers);
  mjData* d = mj_makeData(m.get());
  long failed = 0;
  io::JsonLinesReader lines(std::cin);
  json j;
  std::string why;
  while (lines.next(j, why)) {
    ChainAngles q{};
    if (!j.is_discarded()) {
      const json& qj = j.is_object() && j.contains("q") ? j["q"] : j;
      if (!qj.is_array() || static_cast<int>(qj.size()) != c.size()) {
        why = "expected {\"q\": [" + std::to_string(c.size()) + " angles]} (the " + o.side + " chain's joints in order)";
      } else {
        why = io::read_vector(qj, "q", q.data(), static_cast<std::size_t>(c.size()));
      }
    }
    if (!why.empty()) {
      std::cout << error_line(lines.line(), why) << '\n';
      ++failed;
      continue;
    }
    const sim::MujocoChainPose X = sim::mujoco_chain_pose(m.get(), d, c, q);
    json qs = json::array(), outside = json::array();
    for (int i = 0; i < c.size(); ++i) {
      qs.push_back(q[i]);
      const ChainJoint& cj = c.joints[static_cast<std::size_t>(i)];
      if (q[i] < cj.lower || q[i] > cj.upper) outside.push_back(cj.name);
    }
    json out{
        {"tracker", {{"p", io::to_json(X.X_WT.p)}, {"R", io::to_json(X.X_WT.R)}}}, {"elbow", io::to_json(X.p_WE)}, {"q", qs}};
    if (!outside.empty()) out["outside_limits"] = outside;
    if (j.is_object() && j.contains("t")) out["t"] = j["t"];
    std::cout << out << '\n';
  }
  mj_deleteData(d);
  return failed > 0 ? 1 : 0;
}

namespace {

/// One `ulna ik --model` answer line.
json chain_ik_line(const ArmChain& c, const ChainIkResult& r, const std::optional<double>& t) {
  json q = json::array();
  for (int i = 0; i < c.size(); ++i) q.push_back(r.q[i]);
  const double residual = std::max({r.residual_elbow, r.residual_direction, c.size() > c.elbow + 1 ? r.residual_roll : 0.0});
  json out{{"q", q},
           {"status", std::string(to_string(r.status))},
           {"residual", residual},
           {"residuals", {{"elbow_m", r.residual_elbow}, {"direction_rad", r.residual_direction}, {"roll_rad", r.residual_roll}}},
           {"iterations", r.iterations},
           {"elbow", io::to_json(r.p_WE)}};
  if (r.clamped_mask) {
    json clamped = json::array();
    for (int i = 0; i < c.size(); ++i) {
      if (r.clamped_mask & (1u << i)) clamped.push_back(c.joints[static_cast<std::size_t>(i)].name);
    }
    out["clamped"] = clamped;
  }
  if (t) out["t"] = *t;
  return out;
}

/// Why an answer is no answer: not solved (a position of 1000 km and more ends here), or an
/// `ok` that MuJoCo's own kinematics of the joints do not reproduce (docs/arm_chains.md).
std::string chain_ik_failure(const mjModel* m, mjData* d, const ArmChain& c, const ChainIkResult& r, const Pose& X) {
  if (r.status == IkStatus::kInvalidInput) return "invalid input: the pose cannot be solved (a position over 1e6 m?)";
  if (r.status != IkStatus::kOk) return {};
  const double miss = sim::mujoco_chain_miss(m, d, c, r.q, X);
  if (miss <= sim::kChainReproduceTolerance) return {};
  return "the solution does not reproduce the pose through the model's kinematics (off by " + std::to_string(miss) + ")";
}

}  // namespace

int run_chain_ik(const ChainOptions& o, bool summary) {
  const sim::ModelPtr m = sim::load_model(o.model);
  const ArmChain c = chain_of(m.get(), o.side, o.chains, o.trackers);
  const sim::DataPtr d(mj_makeData(m.get()));
  ChainIkSolver ik(c);
  long failed = 0, total = 0;
  std::map<std::string, long> counts;
  double solve_ns = 0;
  io::JsonLinesReader lines(std::cin);
  json j;
  std::string why;
  while (lines.next(j, why)) {
    ++total;
    io::PoseSample s;
    if (!j.is_discarded()) why = io::parse_pose_sample(j.is_object() && j.contains("tracker") ? j["tracker"] : j, s);
    if (why.empty() && j.is_object() && j.contains("t") && !j["t"].is_number()) why = "\"t\" must be a number";
    ChainIkResult r;
    if (why.empty()) {
      if (j.is_object() && j.contains("t") && j["t"].is_number()) s.t = j["t"].get<double>();
      const auto t0 = std::chrono::steady_clock::now();
      r = ik.solve(s.X);
      solve_ns += std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
      why = chain_ik_failure(m.get(), d.get(), c, r, s.X);
    }
    if (!why.empty()) {
      std::cout << error_line(lines.line(), why) << '\n';
      ++failed;
      ++counts["error"];
      continue;
    }
    ++counts[std::string(to_string(r.status))];
    std::cout << chain_ik_line(c, r, s.t) << '\n';
  }
  if (summary) {
    std::cerr << "ulna ik: " << total << " lines (" << o.side << " arm of " << o.model << ", " << to_string(c.cls) << ", "
              << c.size() << " joints)\n";
    for (const auto& [k, v] : counts) std::cerr << "  " << k << ": " << v << "\n";
    if (total > failed)
      std::cerr << "  mean solve time (incl. clock): " << solve_ns / static_cast<double>(total - failed) << " ns\n";
  }
  return failed > 0 ? 1 : 0;
}

}  // namespace ulna::programs
