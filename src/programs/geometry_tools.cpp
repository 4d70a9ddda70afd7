#include "programs/geometry_tools.hpp"

#include <cstdio>
#include <iostream>
#include <random>

#include <nlohmann/json.hpp>

#include "io/json_input.hpp"
#include "io/pose_json.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/mujoco_model.hpp"
#include "sim/robot_context.hpp"
#include "ulna/control/avoidance.hpp"
#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::programs {
namespace {

using nlohmann::json;
namespace geo = ulna::geometry;

json matrix_json(const Eigen::MatrixXd& M) {
  json rows = json::array();
  for (int r = 0; r < M.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < M.cols(); ++c) row.push_back(M(r, c));
    rows.push_back(row);
  }
  return rows;
}

json vector_json(const Eigen::VectorXd& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

/// The loaded model, its geometric model and a configuration parser.
struct Loaded {
  sim::ModelPtr mj;
  geo::GeometryModel model;
  std::vector<double> qpos0;

  explicit Loaded(const std::string& path) : mj(sim::load_model(path.empty() ? sim::default_model_path() : path)) {
    model = sim::geometry_model_from_mujoco(mj.get());
    qpos0 = sim::default_configuration(mj.get());
  }

  /// {"qpos": [nq numbers]} or {"joints": {"right_elbow": -1.0, ...}} (robot joints not
  /// named are 0; objects stay where the model puts them).
  std::string parse(const json& j, std::vector<double>& q) const {
    if (!j.is_object()) return "expected a JSON object with \"qpos\" or \"joints\"";
    if (auto it = j.find("qpos"); it != j.end()) {
      q.assign(static_cast<std::size_t>(model.nq), 0.0);
      return io::read_vector(*it, "qpos", q.data(), q.size());
    }
    if (auto it = j.find("joints"); it != j.end()) {
      if (!it->is_object()) return "\"joints\" must be an object {\"right_elbow\": -1.0, ...}";
      q = qpos0;
      for (const auto& jt : model.joints) q[jt.qpos] = 0.0;
      for (const auto& [name, value] : it->items()) {
        const int k = model.joint_index(name);
        if (k < 0) return "unknown robot joint \"" + name + "\"";
        if (!value.is_number() || !std::isfinite(value.get<double>())) return "joint \"" + name + "\" is not a finite number";
        q[model.joints[k].qpos] = value.get<double>();
      }
      return {};
    }
    return "missing \"qpos\" (the model's qpos order) or \"joints\" (by name)";
  }
};

template <class Fn>
int for_each_line(const Loaded& L, Fn&& fn) {
  long failed = 0;
  std::vector<double> q;
  io::JsonLinesReader lines(std::cin);
  json j;
  std::string why;
  while (lines.next(j, why)) {
    if (!j.is_discarded()) why = L.parse(j, q);
    if (!why.empty()) {
      std::cout << json{{"line", lines.line()}, {"status", "error"}, {"error", why}} << '\n';
      ++failed;
      continue;
    }
    std::cout << fn(q) << '\n';
  }
  return failed > 0 ? 1 : 0;
}

}  // namespace

int run_mass(const std::string& model_path) {
  const Loaded L(model_path);
  geo::GeometryData data = geo::make_data(L.model);
  return for_each_line(L, [&](const std::vector<double>& q) {
    geo::forward_kinematics(L.model, data, q);
    json out;
    for (Side side : {Side::kRight, Side::kLeft}) {
      const geo::ArmMassProperties mp = geo::arm_mass_properties(L.model, data, side);
      json names = json::array();
      for (int k = 0; k < kArmDof; ++k) {  // null: the arm has no such joint (a virtual joint, docs/arm_chains.md)
        const int j = L.model.arms[side == Side::kRight ? 0 : 1].joints[k];
        names.push_back(j >= 0 ? json(L.model.joints[static_cast<std::size_t>(j)].name) : json(nullptr));
      }
      out[std::string(to_string(side))] = json{{"mass", mp.mass},
                                               {"com", io::to_json(mp.com)},
                                               {"inertia_shoulder", io::to_json(mp.inertia_shoulder)},
                                               {"inertia_com", io::to_json(mp.inertia_com)},
                                               {"joints", names},
                                               {"M", matrix_json(mp.M)},
                                               {"gravity", vector_json(mp.gravity)}};
    }
    return out;
  });
}

int run_check(const std::string& model_path, double margin) {
  const Loaded L(model_path);
  geo::GeometryData data = geo::make_data(L.model);
  const geo::InterferenceOptions opt{margin};
  return for_each_line(L, [&](const std::vector<double>& q) {
    geo::forward_kinematics(L.model, data, q);
    geo::check_interference(L.model, data, opt);
    json mins, pairs = json::array();
    for (int c = 0; c < geo::kCategories; ++c) {
      const double d = data.min_distance[c];
      mins[std::string(geo::to_string(static_cast<geo::Category>(c)))] = std::isfinite(d) ? json(d) : json(nullptr);
    }
    bool colliding = false;
    for (std::size_t i = 0; i < L.model.pairs.size(); ++i) {
      const auto& r = data.pairs[i];
      if (!r.exact || r.distance >= margin) continue;
      const auto& p = L.model.pairs[i];
      colliding = colliding || r.distance < 0;
      pairs.push_back(json{{"a", L.model.geoms[p.a].name},
                           {"b", L.model.geoms[p.b].name},
                           {"category", std::string(geo::to_string(p.category))},
                           {"distance", r.distance},
                           {"p_a", io::to_json(r.p_a)},
                           {"p_b", io::to_json(r.p_b)}});
    }
    return json{{"min", mins}, {"pairs", pairs}, {"colliding", colliding}};
  });
}

namespace {

/// The controller's avoidance for the model (its rest: config0 and the joints' ranges; the
/// neck's head its own group) and each pair's decision.
}  // namespace

int run_pairs(const std::string& model_path) {
  const sim::RobotContext ctx = sim::load_robot(model_path.empty() ? sim::default_model_path() : model_path);
  const geo::GeometryModel& G = ctx.geometry;
  const auto n = static_cast<std::size_t>(G.nq);
  control::AvoidanceRest rest{ctx.config0, std::vector<double>(n, -INFINITY), std::vector<double>(n, INFINITY)};
  rest.config.resize(n, 0.0);
  for (std::size_t i = 0; i < ctx.robot_to_config.size() && i < ctx.info.joints.size(); ++i) {
    rest.lower[static_cast<std::size_t>(ctx.robot_to_config[i])] = ctx.info.joints[i].lower;
    rest.upper[static_cast<std::size_t>(ctx.robot_to_config[i])] = ctx.info.joints[i].upper;
  }
  const control::ControlSetup setup = ctx.control_setup();
  int neck_body = -1;
  if (setup.neck.chain.n > 0) {
    const int j = G.joint_index(ctx.info.joints[static_cast<std::size_t>(setup.neck.joints[0])].name);
    if (j >= 0) neck_body = G.joints[static_cast<std::size_t>(j)].body;
  }
  const control::Avoidance av(G, neck_body, rest);
  json pairs = json::array(), counts = {{"scaled", 0}, {"guarded", 0}, {"excluded", 0}};
  auto finite = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  for (std::size_t p = 0; p < G.pairs.size(); ++p) {
    const geo::PairDecision& d = av.decisions()[p];
    const std::string rule(geo::to_string(d.rule));
    counts[rule] = counts[rule].get<int>() + 1;
    pairs.push_back(json{{"a", G.geoms[static_cast<std::size_t>(G.pairs[p].a)].name},
                         {"b", G.geoms[static_cast<std::size_t>(G.pairs[p].b)].name},
                         {"category", std::string(geo::to_string(G.pairs[p].category))},
                         {"rule", rule},
                         {"why", std::string(geo::to_string(d.reason))},
                         {"rest_distance", d.rest_distance},
                         {"min_over_joints", finite(d.min_over_joints)},
                         {"joints_between", d.joints_between},
                         {"limit", d.rule == geo::PairRule::kGuarded ? json(d.limit) : json(nullptr)}});
  }
  std::cout << json{{"model", model_path.empty() ? sim::default_model_path() : model_path}, {"counts", counts}, {"pairs", pairs}}
                   .dump(1)
            << '\n';
  return 0;
}

}  // namespace ulna::programs
