#include "io/session_json.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace ulna::io {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// Reads n numbers, null meaning NaN (a broken sample is kept, for the controller to reject).
std::string numbers(const json& j, const char* name, double* out, std::size_t n) {
  if (!j.is_array() || j.size() != n) return std::string("\"") + name + "\" must have " + std::to_string(n) + " numbers";
  for (std::size_t i = 0; i < n; ++i) {
    if (j[i].is_null()) {
      out[i] = kNaN;
    } else if (j[i].is_number()) {
      out[i] = j[i].get<double>();
    } else {
      return std::string("\"") + name + "\" has a non-number";
    }
  }
  return {};
}

std::string parse_event(const json& j, OperatorEvent& e, const hand::GloveMapper* glove) {
  if (!j.is_object()) return "expected an object";
  if (!j.contains("t") || !j["t"].is_number()) return "missing \"t\" [s]";
  e.t = j["t"].get<double>();
  if (auto it = j.find("torso"); it != j.end()) {  // the chest reference, for both arms
    e.type = OperatorEvent::Type::kTorso;
    double p[3];
    if (auto err = numbers(it->value("p", json()), "p", p, 3); !err.empty()) return err;
    e.torso.p = Eigen::Vector3d(p[0], p[1], p[2]);
    const json& R = (*it)["R"];
    if (!R.is_array() || R.size() != 3) return "\"torso.R\" must be 3 rows of 3 numbers";
    for (int r = 0; r < 3; ++r) {
      double row[3];
      if (auto err = numbers(R[r], "R row", row, 3); !err.empty()) return err;
      for (int c = 0; c < 3; ++c) e.torso.R(r, c) = row[c];
    }
    return {};
  }
  const std::string side = j.value("side", "");
  if (side != "right" && side != "left" && !j.contains("torso")) return "\"side\" must be \"right\" or \"left\"";
  e.side = side == "left" ? 1 : 0;
  if (auto it = j.find("tracker"); it != j.end()) {
    e.type = OperatorEvent::Type::kTracker;
    e.tracker.t = e.t;
    e.world = j.value("frame", "shoulder") == "world";
    double p[3];
    if (auto err = numbers(it->value("p", json()), "p", p, 3); !err.empty()) return err;
    e.tracker.X_ST.p = Eigen::Vector3d(p[0], p[1], p[2]);
    if (it->contains("R")) {
      const json& R = (*it)["R"];
      if (!R.is_array() || R.size() != 3) return "\"R\" must be 3 rows of 3 numbers";
      for (int r = 0; r < 3; ++r) {
        double row[3];
        if (auto err = numbers(R[r], "R row", row, 3); !err.empty()) return err;
        for (int c = 0; c < 3; ++c) e.tracker.X_ST.R(r, c) = row[c];
      }
    } else if (it->contains("quat")) {
      double q[4];
      if (auto err = numbers((*it)["quat"], "quat", q, 4); !err.empty()) return err;
      e.tracker.X_ST.R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    } else {
      return "a tracker sample needs \"R\" or \"quat\"";
    }
    return {};
  }
  if (auto it = j.find("glove"); it != j.end()) {
    e.type = OperatorEvent::Type::kGlove;
    e.glove.t = e.t;
    const json& g = *it;
    auto get = [&](const char* k) { return g.contains(k) && g[k].is_number() ? g[k].get<double>() : kNaN; };
    e.glove.wrist_pitch = get("wrist_pitch");
    e.glove.wrist_yaw = g.contains("wrist_yaw") ? get("wrist_yaw") : 0.0;
    if (auto err = numbers(g.value("hand", json()), "hand", e.glove.hand.data(), kHandJoints); !err.empty()) return err;
    return {};
  }
  if (auto it = j.find("glove_raw"); it != j.end()) {
    if (!glove) return "raw glove values need a glove configuration (ulna run --glove FILE)";
    if (!it->is_array()) return "\"glove_raw\" must be an array";
    std::vector<double> raw;
    for (const auto& v : *it) raw.push_back(v.is_number() ? v.get<double>() : kNaN);
    if (raw.size() != glove->layout().sensors.size()) {
      return "\"glove_raw\" has " + std::to_string(raw.size()) + " values; the " + glove->layout().name + " has " +
             std::to_string(glove->layout().sensors.size()) + " sensors";
    }
    e.type = OperatorEvent::Type::kGlove;
    e.glove = glove->map(e.t, raw);
    return {};
  }
  if (j.contains("feedback")) return "skip";  // force feedback logged by a run: output, not input
  return "a line needs \"tracker\", \"glove\" or \"glove_raw\"";
}

}  // namespace

Session read_session(std::istream& in, std::vector<std::string>* errors, const hand::GloveMapper* glove) {
  Session s;
  std::string text;
  long line = 0;
  while (std::getline(in, text)) {
    ++line;
    if (text.find_first_not_of(" \t\r") == std::string::npos || text[0] == '#') continue;
    const json j = json::parse(text, nullptr, false);
    OperatorEvent e;
    const std::string why = j.is_discarded() ? "malformed JSON" : parse_event(j, e, glove);
    if (why == "skip") continue;
    if (!why.empty()) {
      if (errors) errors->push_back("line " + std::to_string(line) + ": " + why);
      continue;
    }
    s.events.push_back(e);
    s.duration = std::max(s.duration, e.t);
  }
  std::stable_sort(s.events.begin(), s.events.end(), [](const auto& a, const auto& b) { return a.t < b.t; });
  return s;
}

Session read_session(const std::string& path, std::vector<std::string>* errors, const hand::GloveMapper* glove) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open session file " + path);
  Session s = read_session(f, errors, glove);
  s.name = path;
  return s;
}

std::string event_line(const OperatorEvent& e) {
  json j{{"t", e.t}, {"side", e.side == 0 ? "right" : "left"}};
  if (e.type == OperatorEvent::Type::kTorso) {
    json R = json::array();
    for (int r = 0; r < 3; ++r) R.push_back(json::array({num(e.torso.R(r, 0)), num(e.torso.R(r, 1)), num(e.torso.R(r, 2))}));
    return json{{"t", e.t}, {"torso", {{"p", json::array({num(e.torso.p.x()), num(e.torso.p.y()), num(e.torso.p.z())})}, {"R", R}}}}.dump();
  }
  if (e.type == OperatorEvent::Type::kTracker && e.world) j["frame"] = "world";
  if (e.type == OperatorEvent::Type::kTracker) {
    const auto& X = e.tracker.X_ST;
    json R = json::array();
    for (int r = 0; r < 3; ++r) R.push_back(json::array({num(X.R(r, 0)), num(X.R(r, 1)), num(X.R(r, 2))}));
    j["tracker"] = json{{"p", json::array({num(X.p.x()), num(X.p.y()), num(X.p.z())})}, {"R", R}};
  } else {
    json hand = json::array();
    for (double v : e.glove.hand) hand.push_back(num(v));
    j["glove"] = json{{"wrist_pitch", num(e.glove.wrist_pitch)}, {"wrist_yaw", num(e.glove.wrist_yaw)}, {"hand", hand}};
  }
  return j.dump();
}

void write_session(std::ostream& out, const Session& session) {
  for (const auto& e : session.events) out << event_line(e) << '\n';
}

}  // namespace ulna::io
