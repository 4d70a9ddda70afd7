#include "teleop/teleop.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>

#include "io/glove_json.hpp"
#include "io/operator_json.hpp"
#include "io/session_json.hpp"
#include "io/terminal_text.hpp"
#include "sim/grasp.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

}  // namespace

long retarget_session(Session& session, const std::string& operator_path, const std::string& mode, double scale,
                      const std::array<ArmParams, 2>& arms) {
  const bool any_world = std::any_of(session.events.begin(), session.events.end(),
                                     [](const OperatorEvent& e) { return e.type == OperatorEvent::Type::kTracker && e.world; });
  if (!any_world) return 0;
  if (operator_path.empty()) {
    throw std::invalid_argument(
        "the session's tracker samples are in the tracker's world frame: give the operator "
        "calibration (--operator operator.json, from ulna calibrate or ulna import-bvh)");
  }
  if (mode != "posture" && mode != "position") throw std::invalid_argument("--retarget must be posture or position");
  const op::OperatorModel model = io::read_operator(operator_path);
  op::RetargetOptions opt;
  opt.mode = mode == "position" ? op::RetargetMode::kPosition : op::RetargetMode::kPosture;
  opt.scale = scale;
  std::optional<Pose> torso;
  std::optional<OperatorEvent> torso_event;
  long dropped = 0;
  std::vector<OperatorEvent> out;
  out.reserve(session.events.size());
  for (OperatorEvent e : session.events) {
    if (e.type == OperatorEvent::Type::kTorso) {
      torso = e.torso;
      torso_event = e;
      continue;
    }
    if (e.type == OperatorEvent::Type::kTracker && e.world) {
      if (model.torso_reference && !torso) {
        ++dropped;
        continue;
      }
      e.tracker.X_ST = op::retarget(model, e.side, arms[e.side], e.tracker.X_ST, torso, opt,
                                    measured_shoulder(torso_event ? &*torso_event : nullptr, e.side))
                           .X_ST;
      e.world = false;
    }
    out.push_back(e);
  }
  session.events = std::move(out);
  return dropped;
}

namespace {

/// Glove samples in ulna's hand (the human joint angles, one to one) onto a robot's hand.
void map_gloves(Session& s, const hand::RobotHandMap& robot_hand) {
  const hand::GloveMapper mapper(hand::builtin_layout("joint-angles"), robot_hand);
  std::array<double, hand::kHumanJoints> raw{};
  for (OperatorEvent& e : s.events) {
    if (e.type != OperatorEvent::Type::kGlove) continue;
    raw[0] = e.glove.wrist_pitch;
    raw[1] = e.glove.wrist_yaw;
    for (int k = 0; k < kHandJoints; ++k) raw[static_cast<std::size_t>(2 + k)] = e.glove.hand[static_cast<std::size_t>(k)];
    e.glove = mapper.map(e.glove.t, raw, e.side == 1);
  }
}

}  // namespace

Session load_session(const RunOptions& o, const std::array<ArmParams, 2>& arms, const hand::RobotHandMap* robot_hand) {
  if (!o.session_path.empty()) {
    std::vector<std::string> errors;
    std::unique_ptr<hand::GloveMapper> glove;
    bool mapped = false;  // the glove configuration maps onto the robot's hand itself
    if (!o.glove_config.empty()) {
      const io::GloveConfig c = io::read_glove_config(o.glove_config);
      glove = std::make_unique<hand::GloveMapper>(c.layout, c.robot);
      mapped = c.robot_given;
    }
    Session s = io::read_session(o.session_path, &errors, glove.get());
    for (const auto& e : errors) {
      std::fprintf(stderr, "ulna: %s: %s (skipped)\n", o.session_path.c_str(), io::terminal_safe(e).c_str());
    }
    if (s.events.empty()) throw std::runtime_error("session " + o.session_path + " has no samples");
    if (const long dropped = retarget_session(s, o.operator_path, o.retarget, o.retarget_scale, arms)) {
      std::fprintf(stderr, "ulna: %ld tracker samples before the first torso sample were skipped\n", dropped);
      s.lines_skipped += dropped;
      if (s.skip_reasons.size() < kSessionSkipReasons) {
        s.skip_reasons.push_back(std::to_string(dropped) + " tracker samples before the first torso sample (no chest reference)");
      }
    }
    if (robot_hand && !mapped) map_gloves(s, *robot_hand);
    return s;
  }
  Session s = make_scenario(o.scenario, arms, o.scenario_options);
  if (robot_hand) map_gloves(s, *robot_hand);
  return s;
}

namespace {
/// A headset session without --duration runs until the operator ends it, at most a day [s].
constexpr double kXrSessionLimit = 86400.0;

/// The run's session for this robot: the grasp scenario fitted to its own hand and object.
Session robot_session(const RunOptions& o, const sim::RobotContext& ctx) {
  if (o.xr) {  // the operator is the headset: nothing scripted
    Session s;
    s.name = "xr";
    s.duration = o.duration > 0 ? o.duration : kXrSessionLimit;  // without --duration: until the operator ends it
    return s;
  }
  RunOptions opts = o;
  if (o.session_path.empty() && o.scenario == "grasp" && !ctx.seed_arms()) {
    opts.scenario_options.grasp = sim::grasp_postures(ctx);  // the robot's own hand and object
  }
  return load_session(opts, ctx.arms, ctx.hand_map ? &*ctx.hand_map : nullptr);
}
}  // namespace

RunReport run_on(const RunOptions& o, const sim::RobotContext& ctx, Robot& robot) {
  const Session session = robot_session(o, ctx);
  const bool measures_contacts = robot.self_contacts() >= 0;
  RunReport report = run_loop(o, ctx, robot, session);
  if (!measures_contacts) {
    report.self_contacts = Nullable<long>();  // unknown here, not 0: the robot does not measure its contacts
    report.table_contacts = Nullable<long>();
  }
  return report;
}

RunReport run(const RunOptions& o, const std::function<void(const CycleView&)>& observer) {
  const sim::RobotContext ctx = sim::load_robot(o.model);
  sim::SimRobotOptions ro;
  ro.model_path = ctx.model_path;
  ro.control_period = o.control.period;
  sim::SimRobot robot(ro);
  const Session session = robot_session(o, ctx);
  const auto q0 = ctx.pose(o.start_pose);
  if (q0.empty()) throw std::invalid_argument("unknown start pose " + o.start_pose);
  robot.set_joint_positions(q0);
  return run_loop(o, ctx, robot, session, observer, &robot);
}

}  // namespace ulna::teleop
