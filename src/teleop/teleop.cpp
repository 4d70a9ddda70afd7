#include "teleop/teleop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include "io/glove_json.hpp"
#include "io/operator_json.hpp"
#include "io/session_json.hpp"
#include "teleop/run_metrics.hpp"
#ifdef ULNA_HAVE_VIEWER
#include "teleop/viewer_feed.hpp"
#endif
#include "ulna/robot_poses.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

}  // namespace

long retarget_session(Session& session, const std::string& operator_path, const std::string& mode, double scale,
                      const std::array<ArmParams, 2>& arms) {
  const bool any_world = std::any_of(session.events.begin(), session.events.end(), [](const OperatorEvent& e) {
    return e.type == OperatorEvent::Type::kTracker && e.world;
  });
  if (!any_world) return 0;
  if (operator_path.empty()) {
    throw std::invalid_argument("the session's tracker samples are in the tracker's world frame: give the operator "
                                "calibration (--operator operator.json, from ulna calibrate or ulna import-bvh)");
  }
  if (mode != "posture" && mode != "position") throw std::invalid_argument("--retarget must be posture or position");
  const op::OperatorModel model = io::read_operator(operator_path);
  op::RetargetOptions opt;
  opt.mode = mode == "position" ? op::RetargetMode::kPosition : op::RetargetMode::kPosture;
  opt.scale = scale;
  std::optional<Pose> torso;
  long dropped = 0;
  std::vector<OperatorEvent> out;
  out.reserve(session.events.size());
  for (OperatorEvent e : session.events) {
    if (e.type == OperatorEvent::Type::kTorso) {
      torso = e.torso;
      continue;
    }
    if (e.type == OperatorEvent::Type::kTracker && e.world) {
      if (model.torso_reference && !torso) {
        ++dropped;
        continue;
      }
      e.tracker.X_ST = op::retarget(model, e.side, arms[e.side], e.tracker.X_ST, torso, opt).X_ST;
      e.world = false;
    }
    out.push_back(e);
  }
  session.events = std::move(out);
  return dropped;
}

Session load_session(const RunOptions& o, const std::array<ArmParams, 2>& arms) {
  if (!o.session_path.empty()) {
    std::vector<std::string> errors;
    std::unique_ptr<hand::GloveMapper> glove;
    if (!o.glove_config.empty()) {
      const io::GloveConfig c = io::read_glove_config(o.glove_config);
      glove = std::make_unique<hand::GloveMapper>(c.layout, c.robot);
    }
    Session s = io::read_session(o.session_path, &errors, glove.get());
    for (const auto& e : errors) std::fprintf(stderr, "ulna: %s: %s (skipped)\n", o.session_path.c_str(), e.c_str());
    if (s.events.empty()) throw std::runtime_error("session " + o.session_path + " has no samples");
    if (const long dropped = retarget_session(s, o.operator_path, o.retarget, o.retarget_scale, arms)) {
      std::fprintf(stderr, "ulna: %ld tracker samples before the first torso sample were skipped\n", dropped);
    }
    return s;
  }
  return make_scenario(o.scenario, arms, o.scenario_options);
}

json run(const RunOptions& o, const std::function<void(const CycleView&)>& observer) {
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  ro.control_period = o.control.period;
  sim::SimRobot robot(ro);
  const mjModel* m = robot.model();
  const geometry::GeometryModel geo = sim::geometry_model_from_mujoco(m);
  std::array<sim::ArmModel, 2> arm_models = {sim::arm_model(m, Side::kRight), sim::arm_model(m, Side::kLeft)};
  const std::array<ArmParams, 2> arms = {arm_models[0].params, arm_models[1].params};
  const Session session = load_session(o, arms);
  if (o.loop && !(o.duration > 0)) throw std::invalid_argument("--loop needs --duration (how long to repeat the session)");
  const double duration = o.duration > 0 ? o.duration : session.duration;
  // a looped session starts again one sample interval after its last sample
  const double loop_period = session.duration + (session.events.size() > 1 ? session.duration / (session.events.size() - 1) : 0.01);
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw std::invalid_argument("nothing to run: the session lasts 0 s (give --duration, or a session with samples after t = 0)");
  }
  if (!o.loop && !o.session_path.empty() && duration > session.duration + o.control.stale_stop) {
    std::fprintf(stderr, "ulna run: --duration %.2f s is past the session's end (%.2f s): the arms hold, then stop safely\n",
                 duration, session.duration);
  }

  control::Controller ctl(o.control, control::make_setup(robot.info(), geo, arms, sim::default_configuration(m)));
  const auto q0 = named_pose(robot.info(), o.start_pose);
  if (q0.empty()) throw std::invalid_argument("unknown start pose " + o.start_pose);
  robot.set_joint_positions(q0);
  ctl.reset(robot.joint_positions(), robot.time());

  std::ofstream record;
  if (!o.record_path.empty()) {
    record.open(o.record_path);
    if (!record) throw std::runtime_error("cannot write " + o.record_path);
  }
  const std::size_t n = robot.info().joints.size();
  std::vector<double> tau(n, 0.0);
  OperatorSlots slots;
  std::size_t next = 0;
  double loop_offset = 0.0;  ///< the looped session's time shift [s]
  const long cycles = std::lround(duration / o.control.period);
  long deadline_misses = 0;
  RunMetrics metrics(geo, sim::default_configuration(m), robot.info(), arms, o.series_points);
  StopMeter stops(robot.info(), o.control.period);
  const int table_body = mj_name2id(m, mjOBJ_BODY, "table");
  const auto arm_index = arm_joint_indices(robot.info());
  // objects: every free body of the scene (the cube, the cylinder)
  struct Object {
    std::string name;
    int body;
    double z0, max_lift = 0.0, held_s = 0.0;
  };
  std::vector<Object> objects;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_FREE) continue;
    const int b = m->jnt_bodyid[j];
    objects.push_back({mj_id2name(m, mjOBJ_BODY, b), b, robot.data()->xpos[3 * b + 2]});
  }
#ifdef ULNA_HAVE_VIEWER
  // --- the live viewer: state at ~40 Hz of simulated time, stereo JPEGs from a render thread
  std::unique_ptr<viewer::ViewerServer> server;
  std::unique_ptr<StereoFeed> stereo;
  if (!o.serve.empty()) {
    server = start_viewer(o.serve, o.allow_control, m, "ulna run");
    if (o.on_serving) o.on_serving(server->url());
    stereo = std::make_unique<StereoFeed>(m, *server);
  }
#endif
  const auto wall0 = Clock::now();
  int progress_step = 0;

  for (long k = 0; k < cycles; ++k) {
    const double t = robot.time();
    // the operator unit: every sample due by now, into its slot (the latest one wins); a
    // viewer's pause or e-stop stops the stream (hold, then the safe stop after 0.5 s)
    bool hold_input = false;
#ifdef ULNA_HAVE_VIEWER
    hold_input = server && (server->pause_requested || server->estop_requested);
#endif
    if (o.loop && next >= session.events.size() && loop_period > 0) {  // from the top, later
      next = 0;
      loop_offset += loop_period;
    }
    while (!hold_input && next < session.events.size() && session.events[next].t + loop_offset <= t + 1e-12) {
      OperatorEvent e = session.events[next++];
      e.t += loop_offset;
      e.tracker.t += loop_offset;
      e.glove.t += loop_offset;
      if (e.type == OperatorEvent::Type::kTracker) {
        slots.tracker[e.side].write(e.tracker);
        metrics.operator_sample(e.side, e.tracker);
      } else if (e.type == OperatorEvent::Type::kGlove) {
        slots.glove[e.side].write(e.glove);
      }
      if (record.is_open()) record << io::event_line(e) << '\n';
    }
    if (o.interlock_at >= 0) ctl.set_interlock(t >= o.interlock_at - 1e-9 && t < o.interlock_at + o.interlock_for - 1e-9);
    const auto c0 = Clock::now();
    ctl.step(t, robot.joint_positions(), robot.joint_velocities(), robot.touch(), slots, tau);
    const double cycle_us = std::chrono::duration<double, std::micro>(Clock::now() - c0).count();
    stops.add(t, ctl.interlock(), t, ctl.commands(), robot.joint_velocities(), tau);
    robot.command_torques(tau);
    robot.step();

    // --- measurements (outside the cycle's timing) ---
    const auto q = robot.joint_positions();
    metrics.add({robot.time(), q, robot.self_contact_count() > 0 ? 1 : 0,
                 table_body >= 0 && robot.touches_body(table_body) ? 1 : 0, cycle_us},
                ctl);
    const geometry::GeometryData& geo_actual = metrics.actual();
    const auto targets = ctl.targets();
    for (auto& obj : objects) {
      const double lift = robot.data()->xpos[3 * obj.body + 2] - obj.z0;
      obj.max_lift = std::max(obj.max_lift, lift);
      if (lift > 0.02 && robot.touches_body(obj.body)) obj.held_s += o.control.period;  // off the table, in the hand
    }
    if (record.is_open() && k % 10 == 0) {  // force feedback sent back, logged at 100 Hz
      for (int s = 0; s < 2; ++s) {
        const auto& fb = ctl.feedback(s);
        record << json{{"t", robot.time()}, {"side", s == 0 ? "right" : "left"}, {"feedback", fb.force},
                       {"vibration", fb.vibration}}.dump() << '\n';
      }
    }
#ifdef ULNA_HAVE_VIEWER
    if (server && k % 25 == 0) {  // 40 Hz of simulated time
      const mjData* d = robot.data();
      json ghosts, fb;
      for (int s = 0; s < 2; ++s) {
        if (!ctl.has_tracker(s)) continue;
        const Pose& X = ctl.tracker_pose(s);
        const Eigen::Vector3d tr = arm_models[s].p_BS_B + X.p, el = tr + arms[s].forearm * X.R.col(2);
        ghosts[s == 0 ? "right" : "left"] = {{"tracker", {tr.x(), tr.y(), tr.z()}}, {"elbow", {el.x(), el.y(), el.z()}}};
        fb[s == 0 ? "right" : "left"] = ctl.feedback(s).force;
      }
      json state = scene_json(m, d, geo, geo_actual);
      const int el = arm_index[0][kElbow];
      state.update(json{{"t", robot.time()}, {"ghosts", ghosts},
                        {"avoidance", {ctl.avoidance_scale(0), ctl.avoidance_scale(1)}},
                        {"modes", {static_cast<int>(ctl.mode(0)), static_cast<int>(ctl.mode(1))}},
                        {"cycle_us", cycle_us}, {"joint", {{"target", targets[el]}, {"actual", q[el]}}},
                        {"feedback", {{"right", fb.value("right", json::array({0, 0, 0, 0, 0}))},
                                      {"left", fb.value("left", json::array({0, 0, 0, 0, 0}))}}}});
      server->publish_state(state.dump());
      stereo->post(d->qpos);
    }
#endif
    if (observer) observer(CycleView{robot.time(), ctl, &robot});
    if (!o.headless) {
      const auto deadline = wall0 + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>((k + 1) * o.control.period));
      if (Clock::now() > deadline) {
        ++deadline_misses;
      } else {
        std::this_thread::sleep_until(deadline);
      }
    }
    if (o.progress && cycles >= 2000) {
      const int pct = static_cast<int>(100 * (k + 1) / cycles);
      if (pct / 20 > progress_step) {
        progress_step = pct / 20;
        std::fprintf(stderr, "  %3d%%  t = %5.2f s  modes %d/%d  self contacts %ld\n", pct, robot.time(),
                     static_cast<int>(ctl.mode(0)), static_cast<int>(ctl.mode(1)), metrics.self_contact_steps());
      }
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
#ifdef ULNA_HAVE_VIEWER
  stereo.reset();
  if (server) server->stop();
#endif
  json report{{"scenario", o.session_path.empty() ? o.scenario : o.session_path},
               {"model", robot.model_path()},
               {"mode", o.headless ? "headless" : "realtime"},
               {"wall_s", wall}};
  report.update(metrics.report(ctl));
  if (!o.headless) report["deadline_misses"] = deadline_misses;
  if (stops.episodes() > 0) report["interlock_stops"] = stops.report("after_interlock_ms");
  for (const auto& obj : objects) report["objects"][obj.name] = {{"max_lift_m", obj.max_lift}, {"held_s", obj.held_s}};
  return report;
}

}  // namespace ulna::teleop
