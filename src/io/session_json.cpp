#include "io/session_json.hpp"

#include "io/json_input.hpp"
#include "io/pose_json.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace ulna::io {
namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string seconds(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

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

/// A rotation as 3 rows of 3 numbers (null: NaN).
std::string rotation_rows(const json& R, const char* name, Eigen::Matrix3d& out) {
  if (!R.is_array() || R.size() != 3) return std::string("\"") + name + "\" must be 3 rows of 3 numbers";
  for (int r = 0; r < 3; ++r) {
    double row[3];
    if (auto err = numbers(R[r], "R row", row, 3); !err.empty()) return err;
    for (int c = 0; c < 3; ++c) out(r, c) = row[c];
  }
  return {};
}

/// A rotation from a unit quaternion [w, x, y, z]. The same rule as every pose reader
/// (io/pose_json.hpp): its norm must be 1 within 1e-3. A zero, non-unit or broken quaternion
/// gives a NaN rotation, which the controller rejects and counts (never the identity).
std::string rotation_quat(const json& jq, Eigen::Matrix3d& out) {
  double q[4];
  if (auto err = numbers(jq, "quat", q, 4); !err.empty()) return err;
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!std::isfinite(n) || std::abs(n - 1.0) > kUnitQuaternionTolerance) {
    out.setConstant(kNaN);
    return {};
  }
  out = Eigen::Quaterniond(q[0] / n, q[1] / n, q[2] / n, q[3] / n).toRotationMatrix();
  return {};
}

/// The shoulder centres measured in the chest frame: {"right": [x, y, z], "left": [x, y, z]}.
std::string parse_shoulders(const json& sh, OperatorEvent& e) {
  if (!sh.is_object()) return "\"torso.shoulders_C\" must be an object {\"right\": [x, y, z], \"left\": [x, y, z]}";
  for (int s = 0; s < 2; ++s) {
    double v[3];
    const char* name = s == 0 ? "torso.shoulders_C.right" : "torso.shoulders_C.left";
    if (auto err = numbers(member(sh, s == 0 ? "right" : "left"), name, v, 3); !err.empty()) return err;
    e.shoulders_C[static_cast<std::size_t>(s)] = Eigen::Vector3d(v[0], v[1], v[2]);
    if (!(e.shoulders_C[static_cast<std::size_t>(s)].norm() <= 1.0))
      return std::string("\"") + name + "\" is over 1 m from the chest reference";
  }
  e.has_shoulders = true;
  return {};
}

/// A torso sample: the chest reference, for both arms.
std::string parse_torso(const json& torso, OperatorEvent& e) {
  if (!torso.is_object()) return "\"torso\" must be an object {\"p\": [...], \"R\": [[...], ...]}";
  e.type = OperatorEvent::Type::kTorso;
  double p[3];
  if (auto err = numbers(member(torso, "p"), "torso.p", p, 3); !err.empty()) return err;
  e.torso.p = Eigen::Vector3d(p[0], p[1], p[2]);
  if (const json& sh = member(torso, "shoulders_C"); !sh.is_null()) {
    if (auto err = parse_shoulders(sh, e); !err.empty()) return err;
  }
  // a torso reference that is no rotation would make every later arm sample unusable: refuse the line
  std::string err = torso.contains("quat") ? rotation_quat(member(torso, "quat"), e.torso.R)
                                           : rotation_rows(member(torso, "R"), "torso.R", e.torso.R);
  if (err.empty() && (!e.torso.R.allFinite() || validate_pose(e.torso, 1e-3) != nullptr)) {
    err = torso.contains("quat") ? "\"torso.quat\" is not a unit quaternion" : "\"torso.R\" is not a rotation (within 1e-3)";
  }
  return err;
}

/// A tracker sample (tr) of the line j, in the shoulder frame or the world's.
std::string parse_tracker(const json& j, const json& tr, OperatorEvent& e) {
  if (!tr.is_object()) return "\"tracker\" must be an object {\"p\": [...], \"R\" or \"quat\": ...}";
  e.type = OperatorEvent::Type::kTracker;
  e.tracker.t = e.t;
  std::string frame = "shoulder";
  if (auto err = get_string(j, "frame", frame, false); !err.empty() || (frame != "shoulder" && frame != "world")) {
    return "\"frame\" must be \"shoulder\" or \"world\"";
  }
  e.world = frame == "world";
  double p[3];
  if (auto err = numbers(member(tr, "p"), "p", p, 3); !err.empty()) return err;
  e.tracker.X_ST.p = Eigen::Vector3d(p[0], p[1], p[2]);
  if (tr.contains("R")) return rotation_rows(member(tr, "R"), "R", e.tracker.X_ST.R);
  if (tr.contains("quat")) return rotation_quat(member(tr, "quat"), e.tracker.X_ST.R);
  return "a tracker sample needs \"R\" or \"quat\"";
}

/// A glove sample in joint angles: the wrist's and the hand's.
std::string parse_glove(const json& g, OperatorEvent& e) {
  if (!g.is_object()) return "\"glove\" must be an object {\"wrist_pitch\": ..., \"hand\": [...]}";
  e.type = OperatorEvent::Type::kGlove;
  e.glove.t = e.t;
  auto get = [&](const char* k, double missing, double& out) -> std::string {
    const json& v = member(g, k);
    if (v.is_null()) {
      out = g.contains(k) ? kNaN : missing;
    } else if (v.is_number()) {
      out = v.get<double>();
    } else {
      return std::string("\"glove.") + k + "\" must be a number";
    }
    return {};
  };
  if (auto err = get("wrist_pitch", kNaN, e.glove.wrist_pitch); !err.empty()) return err;
  if (auto err = get("wrist_yaw", 0.0, e.glove.wrist_yaw); !err.empty()) return err;
  return numbers(member(g, "hand"), "hand", e.glove.hand.data(), kHandJoints);
}

/// A glove sample in raw sensor values, mapped by the glove configuration.
std::string parse_glove_raw(const json& raw_j, OperatorEvent& e, const hand::GloveMapper* glove) {
  if (!glove) return "raw glove values need a glove configuration (ulna run --glove FILE)";
  if (!raw_j.is_array()) return "\"glove_raw\" must be an array";
  if (raw_j.size() != glove->layout().sensors.size()) {
    return "\"glove_raw\" has " + std::to_string(raw_j.size()) + " values; the " + glove->layout().name + " has " +
           std::to_string(glove->layout().sensors.size()) + " sensors";
  }
  std::vector<double> raw;
  raw.reserve(raw_j.size());
  for (const auto& v : raw_j) raw.push_back(v.is_number() ? v.get<double>() : kNaN);
  e.type = OperatorEvent::Type::kGlove;
  e.glove = glove->map(e.t, raw, e.side == 1);
  return {};
}

std::string parse_event(const json& j, OperatorEvent& e, const hand::GloveMapper* glove) {
  if (!j.is_object()) return "expected an object";
  if (auto err = get_finite(j, "t", e.t); !err.empty()) return err + " (the sample's time [s])";
  if (e.t < 0.0 || e.t > kMaxSessionSeconds) {
    return "\"t\" = " + seconds(e.t) + " s is outside [0, " + seconds(kMaxSessionSeconds) + "] s";
  }
  if (const json& torso = member(j, "torso"); !torso.is_null()) return parse_torso(torso, e);
  std::string side;
  if (auto err = get_string(j, "side", side); !err.empty() || (side != "right" && side != "left")) {
    return "\"side\" must be \"right\" or \"left\"";
  }
  e.side = side == "left" ? 1 : 0;
  if (const json& tr = member(j, "tracker"); !tr.is_null()) return parse_tracker(j, tr, e);
  if (const json& g = member(j, "glove"); !g.is_null()) return parse_glove(g, e);
  if (const json& raw_j = member(j, "glove_raw"); !raw_j.is_null()) return parse_glove_raw(raw_j, e, glove);
  if (j.contains("feedback")) return "skip";  // force feedback logged by a run: output, not input
  return "a line needs \"tracker\", \"glove\", \"glove_raw\" or \"torso\"";
}

}  // namespace

Session read_session(std::istream& in, std::vector<std::string>* errors, const hand::GloveMapper* glove) {
  Session s;
  JsonLinesReader lines(in);
  json j;
  std::string why;
  long skipped = 0;
  std::vector<std::pair<double, long>> stamps;  // each sample's time and line, for the checks below
  while (lines.next(j, why)) {
    OperatorEvent e;
    if (!j.is_discarded()) {
      try {
        why = parse_event(j, e, glove);
      } catch (const json::exception& ex) {  // a type the checks above missed: this line only
        why = std::string("unexpected value: ") + ex.what();
      }
    }
    if (why == "skip") continue;
    ++s.lines_read;
    if (!why.empty()) {
      // the first kMaxSessionErrors messages (each cut to 300 characters), then only a count
      const std::string message = "line " + std::to_string(lines.line()) + ": " + why.substr(0, 300);
      if (errors && skipped < static_cast<long>(kMaxSessionErrors)) errors->push_back(message);
      if (s.skip_reasons.size() < kSessionSkipReasons) s.skip_reasons.push_back(message);
      ++skipped;
      continue;
    }
    if (s.events.size() >= kMaxSessionEvents) {
      throw std::runtime_error("line " + std::to_string(lines.line()) + ": more than " + std::to_string(kMaxSessionEvents) +
                               " samples (the limit of one session)");
    }
    s.events.push_back(e);
    stamps.emplace_back(e.t, lines.line());
  }
  s.lines_skipped = skipped;
  if (errors && skipped > static_cast<long>(kMaxSessionErrors)) {
    errors->push_back("... and " + std::to_string(skipped - static_cast<long>(kMaxSessionErrors)) + " more bad lines");
  }
  // in time order; a time stamp far after the one before it (or the first far after t = 0) is
  // a broken clock, not a pause
  std::stable_sort(stamps.begin(), stamps.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t k = 0; k < stamps.size(); ++k) {
    const double before = k == 0 ? 0.0 : stamps[k - 1].first;
    if (stamps[k].first - before > kMaxSessionGap) {
      throw std::runtime_error("line " + std::to_string(stamps[k].second) + ": t = " + seconds(stamps[k].first) + " s is " +
                               seconds(stamps[k].first - before) + " s after " +
                               (k == 0 ? "the session's start" : "the sample before it") + " (more than " +
                               seconds(kMaxSessionGap) + " s: a broken time stamp?)");
    }
  }
  std::stable_sort(s.events.begin(), s.events.end(), [](const auto& a, const auto& b) { return a.t < b.t; });
  s.duration = s.events.empty() ? 0.0 : s.events.back().t;
  return s;
}

Session read_session(const std::string& path, std::vector<std::string>* errors, const hand::GloveMapper* glove) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open session file " + path);
  Session s;
  try {
    s = read_session(f, errors, glove);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  s.name = path;
  return s;
}

std::string event_line(const OperatorEvent& e) {
  json j{{"t", e.t}, {"side", e.side == 0 ? "right" : "left"}};
  if (e.type == OperatorEvent::Type::kTorso) {
    json R = json::array();
    for (int r = 0; r < 3; ++r) R.push_back(json::array({num(e.torso.R(r, 0)), num(e.torso.R(r, 1)), num(e.torso.R(r, 2))}));
    json torso{{"p", json::array({num(e.torso.p.x()), num(e.torso.p.y()), num(e.torso.p.z())})}, {"R", R}};
    if (e.has_shoulders) {
      auto v = [&](int s) {
        const Eigen::Vector3d& c = e.shoulders_C[static_cast<std::size_t>(s)];
        return json::array({num(c.x()), num(c.y()), num(c.z())});
      };
      torso["shoulders_C"] = {{"right", v(0)}, {"left", v(1)}};
    }
    return json{{"t", e.t}, {"torso", torso}}.dump();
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
