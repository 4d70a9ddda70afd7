// Scripted operators (include/ulna/scenarios.hpp). Each scenario is keyframes of the
// operator's joint angles per arm, joined by minimum-jerk segments; the tracker samples are
// the forward kinematics of that motion, the glove samples its wrist and hand closure.
#include "ulna/scenarios.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>

namespace ulna {
namespace {

/// Operator joint angles for one arm: q1..q6, wrist yaw; and the hand closure.
struct Key {
  double t;
  std::array<double, 7> q;
  double closure;
};

using Track = std::vector<Key>;

// The operator starts and ends in the robot's "ready" posture (forearms forward over the
// table), where the robot starts too.
constexpr std::array<double, 7> kReady = {-0.35, -0.05, 0.0, -1.25, 0.0, 0.15, 0.0};

double min_jerk(double s) noexcept {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

Key sample(const Track& track, double t) {
  if (t <= track.front().t) return track.front();
  if (t >= track.back().t) return track.back();
  auto it = std::upper_bound(track.begin(), track.end(), t, [](double x, const Key& k) { return x < k.t; });
  const Key& b = *it;
  const Key& a = *(it - 1);
  const double s = min_jerk((t - a.t) / (b.t - a.t));
  Key k{t, {}, a.closure + s * (b.closure - a.closure)};
  for (int i = 0; i < 7; ++i) k.q[i] = a.q[i] + s * (b.q[i] - a.q[i]);
  return k;
}

std::array<double, 7> pose(double q1, double q2, double q3, double q4, double q5 = 0.0, double q6 = 0.0) {
  return {q1, q2, q3, q4, q5, q6, 0.0};
}

/// The operator's right-arm posture for a grasp from above: the palm down, the fingers
/// forward, the hand's grasp point (`kGraspPoint`, in the hand frame: under the palm, between
/// the thumb's base and the fingers' bases) at p_S (in the right shoulder frame). Closing
/// curls the fingers down in front of the object and swings the thumb down behind it. The wrist pitch q6 is the one
/// for which the forearm reaches the wrist exactly (|elbow| = e1); then the elbow-first IK
/// gives q1..q5. Throws std::logic_error when no posture reaches p_S.
const Eigen::Vector3d kGraspPoint(-0.040, 0.004, -0.060);

std::array<double, 7> grasp_posture(const ArmParams& arm, const Eigen::Vector3d& p_S) {
  Eigen::Matrix3d R_hand;  // columns: the hand's x (palm normal, reversed) up, y left, z backward
  R_hand << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  const Eigen::Vector3d wrist = p_S - R_hand * kGraspPoint;
  // R_hand = R_forearm Ry(q6) Rx(q7): for each wrist yaw q7, the wrist pitch q6 for which the
  // forearm reaches the wrist exactly (|elbow| = e1); of those, the posture whose elbow is
  // furthest out from the body (as a person keeps the arm clear of the torso).
  std::array<double, 7> best{};
  double best_out = -1e9;
  for (double q7 = 0.50; q7 >= -0.30; q7 -= 0.05) {
    auto forearm = [&](double q6) { return Eigen::Matrix3d(R_hand * rot_x(-q7) * rot_y(-q6)); };
    auto residual = [&](double q6) { return (wrist + arm.forearm * forearm(q6).col(2)).norm() - arm.upper_arm; };
    for (double a = -1.0; a < 1.0; a += 0.01) {
      if (residual(a) * residual(a + 0.01) > 0) continue;
      double lo = a, hi = a + 0.01;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (residual(lo) * residual(mid) <= 0 ? hi : lo) = mid;
      }
      const double q6 = 0.5 * (lo + hi);
      Pose X;
      X.R = forearm(q6);
      X.p = wrist;
      ArmParams limited = arm;
      limited.limits = JointLimits::human();
      const IkResult r = solve_ik(limited, X, ArmAngles{-0.5, 0.0, 0.0, -1.0, 0.0, 0.0});
      if (r.status != IkStatus::kOk) continue;  // outside a person's joint limits
      const double out = -r.p_SE_S.y();         // the right elbow, away from the body
      if (out > best_out) {
        best_out = out;
        best = {r.q[0], r.q[1], r.q[2], r.q[3], r.q[4], q6, q7};
      }
    }
  }
  if (best_out > -1e9) return best;
  throw std::logic_error("the grasp point is out of the operator's reach");
}

struct Script {
  std::array<Track, 2> tracks;
  double duration;
};

Script script_reach(const std::array<ArmParams, 2>&, const ScenarioOptions&) {
  Script s;
  auto& R = s.tracks[0];
  auto& L = s.tracks[1];
  // both arms reach down and forward to points on the table, then come back
  R = {{0.0, kReady, 0},
       {1.0, kReady, 0},
       {2.5, pose(-0.95, 0.10, 0.10, -0.75, 0.0, 0.35), 0.1},
       {3.5, pose(-0.80, -0.15, 0.35, -1.05, 0.3, 0.2), 0.1},
       {4.8, kReady, 0},
       {6.0, kReady, 0}};
  L = {{0.0, kReady, 0},
       {1.2, kReady, 0},
       {2.7, pose(-0.85, -0.05, -0.20, -0.90, -0.2, 0.3), 0.1},
       {3.7, pose(-1.00, 0.15, 0.10, -0.65, 0.0, 0.4), 0.1},
       {5.0, kReady, 0},
       {6.0, kReady, 0}};
  s.duration = 6.5;
  return s;
}

Script script_wave(const std::array<ArmParams, 2>&, const ScenarioOptions&) {
  Script s;
  auto& R = s.tracks[0];
  auto& L = s.tracks[1];
  R = {{0.0, kReady, 0}, {1.2, pose(-0.30, -1.20, 0.0, -1.55, 0.0, 0.0), 0}};
  for (int k = 0; k < 6; ++k) {
    R.push_back({1.7 + 0.5 * k, pose(-0.30, -1.20, 0.0, k % 2 ? -1.95 : -1.15, 0.0, 0.0), 0});
  }
  R.push_back({5.5, pose(-0.30, -1.20, 0.0, -1.55, 0.0, 0.0), 0});
  R.push_back({6.5, kReady, 0});
  L = {{0.0, kReady, 0}, {6.5, kReady, 0}};
  s.duration = 7.0;
  return s;
}

Script script_cross_arms(const std::array<ArmParams, 2>&, const ScenarioOptions&) {
  Script s;
  auto& R = s.tracks[0];
  auto& L = s.tracks[1];
  // the operator crosses the forearms in front of the chest: the robot's would collide
  const auto crossed = pose(-0.60, 0.15, 1.40, -1.57);
  R = {{0.0, kReady, 0}, {1.2, kReady, 0}, {2.8, crossed, 0}, {3.8, crossed, 0}, {5.2, kReady, 0}, {6.2, kReady, 0}};
  L = R;
  s.duration = 6.5;
  return s;
}

Script script_clap(const std::array<ArmParams, 2>&, const ScenarioOptions&) {
  Script s;
  auto& R = s.tracks[0];
  auto& L = s.tracks[1];
  // the hands meet in front of the body, twice
  const auto open = pose(-0.90, 0.10, 0.0, -1.40);
  const auto meet = pose(-0.90, 0.60, 0.0, -1.40);
  R = {{0.0, kReady, 0}, {1.2, open, 0}, {2.0, meet, 0}, {2.6, open, 0}, {3.4, meet, 0}, {4.0, open, 0}, {5.2, kReady, 0}};
  L = R;
  s.duration = 5.5;
  return s;
}

Script script_fast_reach(const std::array<ArmParams, 2>&, const ScenarioOptions&) {
  Script s;
  auto& R = s.tracks[0];
  auto& L = s.tracks[1];
  // quick, large motions (0.5 s each) for judging control; the left arm half a move behind
  const std::array<std::array<double, 7>, 5> seq = {pose(-1.60, 0.10, 0.0, -0.40), pose(-0.30, -1.20, 0.5, -1.00),
                                                    pose(-0.80, 0.25, -0.4, -1.80), pose(-1.20, -0.50, 0.3, -0.60), kReady};
  R = {{0.0, kReady, 0}, {1.0, kReady, 0}};
  L = {{0.0, kReady, 0}, {1.25, kReady, 0}};
  for (int rep = 0; rep < 2; ++rep) {
    for (std::size_t k = 0; k < seq.size(); ++k) {
      const double t = 1.0 + 0.5 * (rep * seq.size() + k + 1);
      R.push_back({t, seq[k], 0});
      L.push_back({t + 0.25, seq[k], 0});
    }
  }
  R.push_back({R.back().t + 0.8, kReady, 0});
  L.push_back({L.back().t + 0.8, kReady, 0});
  s.duration = L.back().t + 0.5;
  return s;
}

Script script_grasp(const std::array<ArmParams, 2>& arms, const ScenarioOptions& o) {
  Script s;
  auto& R = s.tracks[0];
  auto& L = s.tracks[1];
  // The right hand reaches for the cube (default scene: its centre at (0.38, -0.04, -0.375)
  // in the right shoulder frame), closes, lifts it 12 cm, holds it 2 s, puts it back.
  // (another robot's hand and scene: the postures given, ScenarioOptions::grasp)
  const Eigen::Vector3d cube(0.38, -0.04, -0.375);
  const bool given = o.grasp.size() == 3;
  const auto above = given ? o.grasp[0] : grasp_posture(arms[0], cube + Eigen::Vector3d(0.0, 0.0, 0.07));
  const auto at = given ? o.grasp[1] : grasp_posture(arms[0], cube);
  const auto lift = given ? o.grasp[2] : grasp_posture(arms[0], cube + Eigen::Vector3d(0.0, 0.0, 0.12));
  R = {{0.0, kReady, 0}, {1.0, kReady, 0},  {2.5, above, 0}, {3.5, at, 0},  {5.0, at, 1.0},   {5.5, at, 1.0},
       {7.5, lift, 1.0}, {10.0, lift, 1.0}, {11.5, at, 1.0}, {12.3, at, 0}, {13.0, above, 0}, {14.0, kReady, 0}};
  L = {{0.0, kReady, 0}, {14.0, kReady, 0}};
  s.duration = 14.5;
  return s;
}

Script script_glitch(const std::array<ArmParams, 2>&, const ScenarioOptions&) {
  Script s;
  auto& R = s.tracks[0];
  auto& L = s.tracks[1];
  // a slow reach; the faults are injected by make_scenario
  R = {
      {0.0, kReady, 0}, {1.5, kReady, 0}, {3.5, pose(-0.80, 0.05, 0.2, -1.0, 0.2, 0.2), 0.3}, {5.5, kReady, 0}, {7.0, kReady, 0}};
  L = {{0.0, kReady, 0},
       {1.5, kReady, 0},
       {4.0, pose(-0.70, 0.0, -0.2, -1.1, 0.0, 0.2), 0.3},
       {5.5, kReady, 0.2},
       {7.0, kReady, 0}};
  s.duration = 7.5;
  return s;
}

/// Each scenario's script, by name (scenario_names() lists them in this order).
constexpr std::array<std::pair<std::string_view, Script (*)(const std::array<ArmParams, 2>&, const ScenarioOptions&)>, 7>
    kScripts = {{{"reach", script_reach},
                 {"wave", script_wave},
                 {"cross-arms", script_cross_arms},
                 {"clap", script_clap},
                 {"fast-reach", script_fast_reach},
                 {"grasp", script_grasp},
                 {"glitch", script_glitch}}};

Script script(std::string_view name, const std::array<ArmParams, 2>& arms, const ScenarioOptions& o) {
  for (const auto& [n, fn] : kScripts) {
    if (n == name) return fn(arms, o);
  }
  std::string names;
  for (const auto& [n, fn] : kScripts) names += (names.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("unknown scenario \"" + std::string(name) + "\" (" + names + ")");
}

}  // namespace

std::vector<std::string> scenario_names() {
  std::vector<std::string> names;
  for (const auto& [n, fn] : kScripts) names.emplace_back(n);
  return names;
}

std::string scenario_description(std::string_view name) {
  if (name == "reach") return "both arms reach to points on the table and come back";
  if (name == "wave") return "the right arm raised to the side, the forearm waving";
  if (name == "cross-arms") return "the operator crosses the forearms in front of the chest (the robot would collide)";
  if (name == "clap") return "the hands meet in front of the body, twice (the robot's hands would collide)";
  if (name == "fast-reach") return "quick, large motions of both arms (0.5 s each) for judging control";
  if (name == "grasp") return "the right hand reaches for the cube, closes, lifts it 10 cm, holds 2 s, puts it back";
  if (name == "glitch")
    return "a slow reach with tracker dropouts, NaN samples, 20 cm jumps, frozen samples and a glove unplugged";
  return {};
}

std::array<double, kHandJoints> hand_closure(double c) noexcept {
  c = std::clamp(c, 0.0, 1.0);
  std::array<double, kHandJoints> h{};
  // thumb: cmc_abduction, cmc_flexion, mcp, ip (flexion swings it down behind an object
  // under the palm)
  h[0] = 0.0;
  h[1] = 1.50 * c;
  h[2] = 0.30 * c;
  h[3] = 0.30 * c;
  for (int f = 1; f < 5; ++f) {  // mcp_abduction, mcp_flexion, pip, dip: curl down in front
    h[4 * f + 0] = 0.0;
    h[4 * f + 1] = 1.50 * c;
    h[4 * f + 2] = 1.30 * c;
    h[4 * f + 3] = 0.90 * c;
  }
  return h;
}

Session make_scenario(std::string_view name, const std::array<ArmParams, 2>& arms, const ScenarioOptions& o) {
  const Script sc = script(name, arms, o);
  Session session;
  session.name = std::string(name);
  session.description = scenario_description(name);
  session.duration = sc.duration;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const bool glitch = name == "glitch";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int side = 0; side < 2; ++side) {
    const int n_tracker = static_cast<int>(std::floor(sc.duration * o.tracker_rate)) + 1;
    TrackerSample frozen;
    for (int k = 0; k < n_tracker; ++k) {
      const double t = k / o.tracker_rate;
      const Key key = sample(sc.tracks[side], t);
      ArmAngles q{};
      for (int i = 0; i < kArmDof; ++i) q[i] = key.q[i];
      OperatorEvent e;
      e.t = t;
      e.type = OperatorEvent::Type::kTracker;
      e.side = side;
      e.tracker.t = t;
      e.tracker.X_ST = tracker_pose(arms[side], q);
      if (o.position_noise > 0) {
        for (int i = 0; i < 3; ++i) e.tracker.X_ST.p[i] += o.position_noise * normal(rng);
      }
      if (o.rotation_noise > 0) {
        const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
        e.tracker.X_ST.R = Eigen::AngleAxisd(o.rotation_noise * normal(rng), axis).toRotationMatrix() * e.tracker.X_ST.R;
      }
      if (glitch && side == 0) {
        // right tracker faults: NaN at 1.0 s, a 20 cm spike at 1.5 s, a 100 ms dropout at
        // 2.0 s (hold), 200 ms of frozen samples at 2.5 s (hold), an 800 ms dropout at 3.2 s
        // (safe stop), a non-rotation at 4.5 s, a 20 cm jump for 3 samples at 5.0 s.
        if (std::abs(t - 1.0) < 1e-9) e.tracker.X_ST.p.x() = nan;
        if (std::abs(t - 1.5) < 1e-9) e.tracker.X_ST.p.z() += 0.20;
        if (t > 2.0 - 1e-9 && t < 2.1 - 1e-9) continue;
        if (std::abs(t - 2.5) < 1e-9) frozen = e.tracker;
        if (t > 2.5 - 1e-9 && t < 2.7 - 1e-9) e.tracker = frozen;
        if (t > 3.2 - 1e-9 && t < 4.0 - 1e-9) continue;
        if (std::abs(t - 4.5) < 1e-9) e.tracker.X_ST.R *= 1.3;
        if (t > 5.0 - 1e-9 && t < 5.03 - 1e-9) e.tracker.X_ST.p.y() += 0.20;
      }
      session.events.push_back(e);
    }
    const int n_glove = static_cast<int>(std::floor(sc.duration * o.glove_rate)) + 1;
    for (int k = 0; k < n_glove; ++k) {
      const double t = k / o.glove_rate;
      if (glitch && side == 1 && t > 4.2) break;  // the left glove is unplugged at 4.2 s
      const Key key = sample(sc.tracks[side], t);
      OperatorEvent e;
      e.t = t;
      e.type = OperatorEvent::Type::kGlove;
      e.side = side;
      e.glove.t = t;
      e.glove.wrist_pitch = key.q[kWristPitch];
      e.glove.wrist_yaw = key.q[6];
      e.glove.hand = hand_closure(key.closure);
      if (glitch && side == 1 && std::abs(t - 3.0) < 1e-9) e.glove.hand[5] = nan;
      session.events.push_back(e);
    }
  }
  std::stable_sort(session.events.begin(), session.events.end(),
                   [](const OperatorEvent& a, const OperatorEvent& b) { return a.t < b.t; });
  return session;
}

}  // namespace ulna
