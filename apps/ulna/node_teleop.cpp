// ulna node operator | control | recorder | viewer — the teleoperation loop across processes.
//
//   operator --tracker/glove--> control --signed JointCommand--> robot
//                                  ^  <------- RobotState ---------'  |
//                                  '---- GeometryResult <-- geometry <-'
//
// The control node wraps the same Controller and RunMetrics as `ulna run`; the transport
// is the adapter at the edge. Failure semantics (docs/distributed.md):
//   geometry lost (no result for --geometry-timeout) or interference -> interlock: both
//     arms brake to rest (Controller::set_interlock); released when results return.
//   operator lost -> the Controller's stale-input handling: hold, then safe stop.
//   robot lost (no state for --robot-timeout) -> alarm event, no more commands; when states
//     return the controller re-engages from the measured position (rejoin).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <thread>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "dds/command_auth.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "io/session_json.hpp"
#include "node_common.hpp"
#include "teleop/run_metrics.hpp"
#include "teleop/teleop.hpp"
#ifdef ULNA_HAVE_VIEWER
#include "teleop/viewer_feed.hpp"
#endif
#include "ulna/robot_poses.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ulna::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::int64_t now_ns() { return dds::wall_clock_ns(); }

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

msg::Event make_event(std::uint64_t seq, double t, const char* node, const std::string& kind, const std::string& text) {
  msg::Event e;
  e.seq(seq);
  e.t_s(t);
  e.node(node);
  e.kind(kind.substr(0, 32));
  e.text(text.substr(0, 256));
  return e;
}

json percentiles_us(const LogHistogram& h_us) {
  json p = teleop::percentiles(h_us);
  p["samples"] = h_us.count();
  return p;
}

// ------------------------------------------------------------------------------------------
// operator

struct OperatorNodeOptions {
  teleop::RunOptions run;  // scenario / session / operator calibration / glove config / model
  double wait = 30.0;      // [s] for the control node to engage
  double linger = 5.0;     // [s] at most, for the end event to be acknowledged
  int readers = 1;         // sample readers to wait for (the control node; 2 with a recorder)
  int domain = -1;
};

// The operator station: streams a session's tracker and glove samples in real time (each at
// its time stamp after the control node engaged), then announces the end.
int run_operator_node(const OperatorNodeOptions& o) {
  sim::SimRobotOptions ro;
  ro.model_path = o.run.model;
  const sim::SimRobot robot(ro);  // never stepped: the arms' geometry for retargeting
  const std::array<ArmParams, 2> arms = {sim::arm_model(robot.model(), Side::kRight).params,
                                         sim::arm_model(robot.model(), Side::kLeft).params};
  const Session session = teleop::load_session(o.run, arms);
  const double duration = o.run.duration > 0 ? o.run.duration : session.duration;

  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "operator");
  dds::Writer<msg::TrackerSamplePubSubType> trackers(p, dds::kTopicTracker, dds::stream_writer_qos(0.1, 1.0));
  dds::Writer<msg::GloveSamplePubSubType> gloves(p, dds::kTopicGlove, dds::stream_writer_qos(0.1, 1.0));
  dds::Reader<msg::ForceFeedbackPubSubType> feedback(p, dds::kTopicFeedback, dds::stream_reader_qos(1.0, 5.0, 8));
  dds::Writer<msg::EventPubSubType> events_out(p, dds::kTopicEvents, dds::reliable_writer_qos());
  dds::Reader<msg::EventPubSubType> events_in(p, dds::kTopicEvents, dds::reliable_reader_qos());
  install_stop_handlers();
  const std::string name = o.run.session_path.empty() ? o.run.scenario : o.run.session_path;
  std::fprintf(stderr, "ulna node operator: domain %d, %s (%.1f s, %zu samples); waiting for the control node\n", domain,
               name.c_str(), duration, session.events.size());

  // wait for the control node to engage (it publishes a reliable, transient-local event)
  const auto w0 = Clock::now();
  bool engaged = false;
  msg::Event ev;
  while (!engaged && !g_node_stop && seconds_since(w0) < o.wait) {
    events_in.wait(0.1);
    events_in.take_each([&](const msg::Event& e) { engaged = engaged || (e.node() == "control" && e.kind() == "engaged"); });
  }
  if (!engaged) {
    std::fprintf(stderr, "ulna node operator: no control node engaged on domain %d within %.0f s\n", domain, o.wait);
    return 1;
  }
  // the control node's readers must be matched too, or the first samples go nowhere (over a
  // lossy link discovery can take seconds)
  while (!g_node_stop && (trackers.matched() < o.readers || gloves.matched() < o.readers) && seconds_since(w0) < o.wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // ... and it must know our writers (over a lossy link the two sides of discovery can be
  // seconds apart): hello with a fresh id, streaming starts when the control node answers it
  std::uint64_t event_seq = 0;
  const std::string hello_id = std::to_string(::getpid()) + "-" + std::to_string(dds::wall_clock_ns());
  auto hello = make_event(++event_seq, 0.0, "operator", "hello", hello_id);
  events_out.write(hello);
  bool ready = false;
  while (!ready && !g_node_stop && seconds_since(w0) < o.wait) {
    events_in.wait(0.1);
    events_in.take_each([&](const msg::Event& e) {
      ready = ready || (e.node() == "control" && e.kind() == "operator_ready" && e.text() == hello_id);
    });
  }
  if (!ready) {
    std::fprintf(stderr, "ulna node operator: the control node engaged but does not read the samples within %.0f s\n", o.wait);
    return 1;
  }
  std::fprintf(stderr, "ulna node operator: streaming\n");
  auto start_ev = make_event(++event_seq, 0.0, "operator", "start", name);
  events_out.write(start_ev);

  std::uint64_t tracker_seq = 0, glove_seq = 0;
  std::array<double, hand::kFingers> fb_max{};
  long fb_received = 0;
  const auto t0 = Clock::now();
  const double t_base = std::chrono::duration<double>(t0.time_since_epoch()).count();
  for (const OperatorEvent& e : session.events) {
    if (g_node_stop || e.t > duration) break;
    std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(e.t)));
    // sample times on this host's monotonic clock: a restarted operator continues them, so
    // the controller does not take its samples for a stalled tracker
    if (e.type == OperatorEvent::Type::kTracker) {
      TrackerSample ts = e.tracker;
      ts.t += t_base;
      msg::TrackerSample m = dds::to_msg(ts, e.side, ++tracker_seq, now_ns());
      trackers.write(m);
    } else if (e.type == OperatorEvent::Type::kGlove) {
      GloveSample gs = e.glove;
      gs.t += t_base;
      msg::GloveSample m = dds::to_msg(gs, e.side, ++glove_seq, now_ns());
      gloves.write(m);
    }
    fb_received += feedback.take_each([&](const msg::ForceFeedback& f) {
      for (int k = 0; k < hand::kFingers; ++k) fb_max[k] = std::max(fb_max[k], f.finger_force_n()[k]);
    });
  }
  auto end_ev = make_event(++event_seq, seconds_since(t0), "operator", "end", name);
  events_out.write(end_ev);
  if (!events_out.wait_acknowledged(o.linger)) {
    std::fprintf(stderr, "ulna node operator: the end of the session was not acknowledged within %.0f s\n", o.linger);
  }
  const json out{{"node", "operator"}, {"scenario", name}, {"tracker_samples", tracker_seq},
                 {"glove_samples", glove_seq}, {"feedback_received", fb_received}, {"feedback_max_n", fb_max}};
  std::cout << out.dump() << std::endl;
  std::fprintf(stderr, "ulna node operator: sent %llu tracker and %llu glove samples; %ld feedback messages back\n",
               static_cast<unsigned long long>(tracker_seq), static_cast<unsigned long long>(glove_seq), fb_received);
  return 0;
}

// ------------------------------------------------------------------------------------------
// control

struct ControlNodeOptions {
  std::string key;
  std::string model;
  std::string report_path;         // the run report (JSON); empty = stdout
  double duration = 0.0;           // [s] robot time after engaging; 0 = until the operator's end event
  double geometry_timeout = 0.005; // [s] of control cycles without a newer geometry result -> interlock
  double stop_within = 0.02;       // [s] a lost geometry node stops the arms this soon (speed limited to it); 0 = off
  double robot_timeout = 0.05;     // [s] without a robot state -> alarm, stop commanding
  double wait = 30.0;              // [s] for the robot and the geometry node at start-up
  double operator_gone = 10.0;     // [s] without any operator sample (after the first): the run ends
  bool require_geometry = true;
  control::ControlConfig control;
  int domain = -1;
};

int run_control_node(const ControlNodeOptions& o) {
  const dds::CommandKey key = dds::load_key(o.key);
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  const sim::SimRobot robot(ro);  // never stepped: the model, the joints' order on the wire
  const mjModel* m = robot.model();
  const geometry::GeometryModel geo = sim::geometry_model_from_mujoco(m);
  const std::array<ArmParams, 2> arms = {sim::arm_model(m, Side::kRight).params, sim::arm_model(m, Side::kLeft).params};
  control::ControlConfig cc = o.control;
  cc.period = robot.info().control_period;
  cc.stop_within = o.require_geometry ? o.stop_within : 0.0;
  cc.stop_detection = o.geometry_timeout;
  control::Controller ctl(cc, control::make_setup(robot.info(), geo, arms, sim::default_configuration(m)));
  teleop::RunMetrics metrics(geo, sim::default_configuration(m), robot.info(), arms);
  const std::size_t n = robot.info().joints.size();

  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "control");
  dds::Reader<msg::RobotStatePubSubType> states(p, dds::kTopicState, dds::stream_reader_qos(0.1, 1.0));
  dds::Reader<msg::TrackerSamplePubSubType> trackers(p, dds::kTopicTracker, dds::stream_reader_qos(0.1, 1.0, 8));
  dds::Reader<msg::GloveSamplePubSubType> gloves(p, dds::kTopicGlove, dds::stream_reader_qos(0.1, 1.0, 8));
  dds::Reader<msg::GeometryResultPubSubType> results(p, dds::kTopicGeometry, dds::stream_reader_qos(0.1, 1.0, 4));
  dds::Reader<msg::EventPubSubType> events_in(p, dds::kTopicEvents, dds::reliable_reader_qos());
  dds::Writer<msg::JointCommandPubSubType> commands(p, dds::kTopicCommand, dds::stream_writer_qos(0.1, 1.0));
  dds::Writer<msg::ForceFeedbackPubSubType> feedback_out(p, dds::kTopicFeedback, dds::stream_writer_qos(0.1, 1.0));
  dds::Writer<msg::EventPubSubType> events_out(p, dds::kTopicEvents, dds::reliable_writer_qos());
  install_stop_handlers();
  std::fprintf(stderr, "ulna node control: domain %d, key %s; interlock after %.0f ms without geometry, alarm after %.0f ms "
               "without the robot\n", domain, o.key.c_str(), o.geometry_timeout * 1e3, o.robot_timeout * 1e3);

  std::uint64_t event_seq = 0;
  auto event = [&](double t, const std::string& kind, const std::string& text) {
    auto e = make_event(++event_seq, t, "control", kind, text);
    events_out.write(e);
    std::fprintf(stderr, "ulna node control: t = %.3f s  %s: %s\n", t, kind.c_str(), text.c_str());
  };

  // --- start-up: the robot's state and (unless --no-geometry) the geometry node's results
  msg::RobotState st;
  msg::GeometryResult gr;
  const auto w0 = Clock::now();
  auto last_geometry = w0;
  std::uint64_t result_seq = 0;  // the newest robot state the geometry node has checked
  double geometry_max_gap_s = 0.0, state_max_gap_s = 0.0;  // the largest silences seen while engaged
  bool have_state = false, have_geometry = !o.require_geometry;
  while (!(have_state && have_geometry) && !g_node_stop && seconds_since(w0) < o.wait) {
    states.wait(0.05);
    have_state = states.take_latest(st) || have_state;
    if (results.take_latest(gr)) {
      have_geometry = true;
      last_geometry = Clock::now();  // the watchdog starts from the newest result
      result_seq = gr.seq();
    }
  }
  if (!have_state || !have_geometry) {
    std::fprintf(stderr, "ulna node control: no %s on domain %d within %.0f s\n",
                 !have_state ? "robot state (is `ulna node robot` running?)" : "geometry result (is `ulna node geometry` running?)",
                 domain, o.wait);
    return 1;
  }

  OperatorSlots slots;
  std::vector<double> tau(n, 0.0);
  msg::JointCommand cmd;
  msg::ForceFeedback fb;
  LogHistogram latency_us, transport_us;  // bounded however long the run
  std::int64_t newest_stamp = 0, answered_stamp = 0;
  std::uint64_t cmd_seq = 0, state_malformed = 0, geometry_results = 0, geometry_interference = 0, robot_lost = 0,
                robot_rejoins = 0, interlock_releases = 0;
  std::uint64_t last_state_seq = 0, states_missed = 0, self_prev = 0, table_prev = 0;
  bool engaged = false, robot_alarm = false, interference = false, end_seen = false;
  std::string scenario = "(operator)";
  auto last_state = Clock::now();
  std::optional<Clock::time_point> last_sample_wall;
  std::string operator_hello;  // the id of an operator waiting for our answer
  double t_engage = 0.0, t_end = std::numeric_limits<double>::infinity(), t_offset = 0.0, t_prev = 0.0;
  // geometry loss: each interlock's stop, from the last result (the best estimate of the loss)
  teleop::StopMeter stops(robot.info(), cc.period);
  double t_last_result = 0.0;
  const auto wall0 = Clock::now();

  // the geometry node is lost when this node has run --geometry-timeout of control cycles
  // (counted in robot states it acted on) without a newer result from it, or when its
  // results fall four times that far behind the robot's states. Counted in cycles, a stall
  // of the robot, of this node or of the whole host is not taken for a lost geometry node
  // (after a stall this node acts on the newest state only, not on the backlog).
  const auto lag_limit = static_cast<std::int64_t>(std::lround(o.geometry_timeout / cc.period));
  std::int64_t unanswered = 0;  // cycles since the last newer result
  bool fresh_result = false;

  while (!g_node_stop) {
    // --- the robot's state drives the cycle
    if (!states.wait(0.002) || !states.take_latest(st)) {
      if (engaged && !robot_alarm && seconds_since(last_state) > o.robot_timeout) {
        robot_alarm = true;
        ++robot_lost;
        event(t_prev, "alarm", "robot lost: no state for " + std::to_string(std::lround(o.robot_timeout * 1e3)) +
                                     " ms; commands stopped");
      }
      events_in.take_each([&](const msg::Event& e) { end_seen = end_seen || (e.node() == "operator" && e.kind() == "end"); });
      if (robot_alarm && end_seen) break;  // the session is over and the robot is gone
      continue;
    }
    if (engaged && !robot_alarm) state_max_gap_s = std::max(state_max_gap_s, seconds_since(last_state));
    last_state = Clock::now();
    // --- everything that arrived by this state: operator samples, geometry results, events
    trackers.take_each_timed([&](const msg::TrackerSample& mt, std::int64_t received_ns) {
      if (mt.side() > 1) return;
      const TrackerSample s = dds::from_msg(mt);
      slots.tracker[mt.side()].write(s);
      metrics.operator_sample(mt.side(), s);
      newest_stamp = std::max(newest_stamp, static_cast<std::int64_t>(mt.stamp_ns()));
      last_sample_wall = Clock::now();
      transport_us.add(1e-3 * static_cast<double>(received_ns - mt.stamp_ns()));
    });
    gloves.take_each([&](const msg::GloveSample& mg) {
      if (mg.side() <= 1) slots.glove[mg.side()].write(dds::from_msg(mg));
    });
    results.take_each([&](const msg::GeometryResult& r) {
      ++geometry_results;
      if (engaged) geometry_max_gap_s = std::max(geometry_max_gap_s, seconds_since(last_geometry));
      last_geometry = Clock::now();
      fresh_result = fresh_result || r.seq() > result_seq;
      result_seq = std::max(result_seq, static_cast<std::uint64_t>(r.seq()));
      interference = r.interference();
      if (interference) ++geometry_interference;
    });
    events_in.take_each([&](const msg::Event& e) {
      if (e.node() == "operator" && e.kind() == "start") scenario = e.text();
      if (e.node() == "operator" && e.kind() == "end") end_seen = true;
      if (e.node() == "operator" && e.kind() == "hello") {
        operator_hello = e.text();
        if (!last_sample_wall) last_sample_wall = Clock::now();  // an operator that never streams ends the run too
      }
    });
    // an operator said hello: answer once its sample writers are matched here, so that its
    // first samples are not lost to discovery
    if (!operator_hello.empty() && trackers.matched_writers() > 0 && gloves.matched_writers() > 0) {
      event(t_prev, "operator_ready", operator_hello);
      operator_hello.clear();
    }

    if (st.q().size() != n || st.qd().size() != n) {
      ++state_malformed;
      continue;
    }
    // the control clock: the robot's time, continued across a robot restart (its clock starts
    // again at 0) so that the controller and the report never see time run backwards
    if (robot_alarm) t_offset = t_prev + cc.period - st.t_s();
    const double t = st.t_s() + t_offset;
    t_prev = t;
    if (!engaged || robot_alarm) {  // engage (or rejoin) from where the robot is
      if (!engaged) {
        ctl.reset(st.q(), t);
        t_engage = t;
        event(t, "engaged", "control engaged at the robot's measured position");
      } else {
        ctl.reengage(st.q(), t);
        result_seq = 0;  // the new robot counts its states from 1 again
        unanswered = 0;
        ++robot_rejoins;
        event(t, "rejoin", "robot state back; re-engaged from the measured position");
      }
      self_prev = st.self_contact_steps();  // contacts count from here (a new robot counts from 0)
      table_prev = st.table_contact_steps();
      engaged = true;
      robot_alarm = false;
    } else if (st.seq() > last_state_seq + 1) {
      states_missed += st.seq() - last_state_seq - 1;
    }
    last_state_seq = st.seq();
    if (last_sample_wall && seconds_since(*last_sample_wall) > o.operator_gone && !end_seen) {
      end_seen = true;  // no end event came (lost with the operator): end the run all the same
      event(t, "operator_gone", "no operator sample for " + std::to_string(std::lround(o.operator_gone)) + " s: run ended");
    }
    if (end_seen && !std::isfinite(t_end)) t_end = t;
    if ((o.duration > 0 && t - t_engage >= o.duration) || t >= t_end) break;

    // --- the geometry node's verdict on the measured configuration
    unanswered = fresh_result ? 0 : unanswered + 1;
    fresh_result = false;
    const bool geometry_lost =
        o.require_geometry &&
        (unanswered >= lag_limit ||
         static_cast<std::int64_t>(st.seq()) - static_cast<std::int64_t>(result_seq) >= 4 * lag_limit);
    const bool lock = geometry_lost || interference;
    if (lock && !ctl.interlock()) {
      t_last_result = t - seconds_since(last_geometry);
      event(t, "interlock", geometry_lost ? "geometry node lost: arms stopping" : "interference reported: arms stopping");
    } else if (!lock && ctl.interlock()) {
      ++interlock_releases;
      event(t, "interlock_released", "geometry results back and clear");
    }
    ctl.set_interlock(lock);

    // --- one control cycle
    const auto c0 = Clock::now();
    ctl.step(t, st.q(), st.qd(), st.touch(), slots, tau);
    const double cycle_us = std::chrono::duration<double, std::micro>(Clock::now() - c0).count();
    const auto qc = ctl.commands();
    cmd.seq(++cmd_seq);
    cmd.t_s(t);
    cmd.stamp_ns(newest_stamp);
    cmd.mode(1);
    cmd.state_seq(st.seq());
    cmd.q().assign(qc.begin(), qc.end());
    cmd.tau().assign(tau.begin(), tau.end());
    dds::sign(key, cmd);
    commands.write(cmd);
    if (newest_stamp != answered_stamp) {  // the first command that used this tracker sample
      latency_us.add(1e-3 * static_cast<double>(now_ns() - newest_stamp));
      answered_stamp = newest_stamp;
    }
    if (cmd_seq % 10 == 0) {  // force feedback to the gloves at 100 Hz
      for (int s = 0; s < 2; ++s) {
        fb.seq(cmd_seq);
        fb.t_s(t);
        fb.side(static_cast<std::uint8_t>(s));
        for (int k = 0; k < hand::kFingers; ++k) fb.finger_force_n()[k] = ctl.feedback(s).force[k];
        feedback_out.write(fb);
      }
    }
    // --- measurements (outside the cycle's timing)
    metrics.add({t, st.q(), static_cast<long>(st.self_contact_steps() - self_prev),
                 static_cast<long>(st.table_contact_steps() - table_prev), cycle_us},
                ctl);
    self_prev = st.self_contact_steps();
    table_prev = st.table_contact_steps();
    stops.add(t, ctl.interlock(), t_last_result, qc, st.qd(), tau);
  }
  const double wall = seconds_since(wall0);

  json report{{"scenario", scenario}, {"model", robot.model_path()}, {"mode", "distributed"}, {"wall_s", wall}};
  report.update(metrics.report(ctl));
  report["latency_us"] = percentiles_us(latency_us);
  report["transport_latency_us"] = percentiles_us(transport_us);
  report["nodes"] = {{"commands_sent", cmd_seq},
                     {"robot", {{"states_missed", states_missed}, {"max_gap_ms", 1e3 * state_max_gap_s}, {"malformed", state_malformed}, {"lost", robot_lost},
                                {"rejoins", robot_rejoins}}},
                     {"geometry", {{"results", geometry_results}, {"interference", geometry_interference},
                                   {"max_gap_ms", 1e3 * geometry_max_gap_s}, {"releases", interlock_releases},
                                   {"interlocks", stops.report("after_last_result_ms")}}}};
  const std::string text = report.dump(2);
  if (o.report_path.empty()) {
    std::cout << text << std::endl;
  } else {
    std::ofstream f(o.report_path);
    if (!f) throw std::runtime_error("cannot write " + o.report_path);
    f << text << '\n';
  }
  std::fprintf(stderr, "ulna node control: %.2f s, %ld cycles; self contacts %ld; safe stops %ld, interlocks %ld; "
               "latency tracker->command median %.0f us, p99 %.0f us\n",
               report["duration_s"].get<double>(), ctl.counters().cycles, report["self_contacts"].get<long>(),
               ctl.counters().safe_stops, ctl.counters().interlocks, latency_us.quantile(0.5), latency_us.quantile(0.99));
  return 0;
}

// ------------------------------------------------------------------------------------------
// recorder

struct RecorderNodeOptions {
  std::string session_out;  // operator samples as a session file (replays with ulna run --session)
  std::string log_out;      // everything else, one JSON line per message
  double duration = 0.0;    // [s] wall; 0 = until the operator's end event or Ctrl-C
  int domain = -1;
};

int run_recorder_node(const RecorderNodeOptions& o) {
  std::ofstream session(o.session_out), log;
  if (!session) throw std::runtime_error("cannot write " + o.session_out);
  if (!o.log_out.empty()) {
    log.open(o.log_out);
    if (!log) throw std::runtime_error("cannot write " + o.log_out);
  }
  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "recorder");
  // depth 256: a recorder keeps everything that arrives between two wake-ups
  dds::Reader<msg::TrackerSamplePubSubType> trackers(p, dds::kTopicTracker, dds::stream_reader_qos(1.0, 5.0, 256));
  dds::Reader<msg::GloveSamplePubSubType> gloves(p, dds::kTopicGlove, dds::stream_reader_qos(1.0, 5.0, 256));
  dds::Reader<msg::JointCommandPubSubType> commands(p, dds::kTopicCommand, dds::stream_reader_qos(1.0, 5.0, 256));
  dds::Reader<msg::RobotStatePubSubType> states(p, dds::kTopicState, dds::stream_reader_qos(1.0, 5.0, 256));
  dds::Reader<msg::GeometryResultPubSubType> results(p, dds::kTopicGeometry, dds::stream_reader_qos(1.0, 5.0, 256));
  dds::Reader<msg::ForceFeedbackPubSubType> feedback(p, dds::kTopicFeedback, dds::stream_reader_qos(1.0, 5.0, 256));
  dds::Reader<msg::EventPubSubType> events(p, dds::kTopicEvents, dds::reliable_reader_qos());
  install_stop_handlers();
  std::fprintf(stderr, "ulna node recorder: domain %d, operator samples -> %s%s%s\n", domain, o.session_out.c_str(),
               o.log_out.empty() ? "" : ", the rest -> ", o.log_out.c_str());
  std::map<std::string, std::uint64_t> counts;
  std::map<std::string, std::uint64_t> gaps;  // sequence numbers skipped per topic (lost in transit)
  std::map<std::string, std::uint64_t> last_seq;
  // counts per stream (both arms' samples apart), gaps per topic (one sequence for both arms)
  auto seen = [&](const std::string& stream, const std::string& topic, std::uint64_t seq) {
    ++counts[stream];
    auto& last = last_seq[topic];
    if (last != 0 && seq > last + 1) gaps[topic] += seq - last - 1;
    last = std::max(last, seq);
  };
  bool end_seen = false;
  // session times from the first operator sample (the operator stamps its host's clock)
  std::optional<double> t_first;
  auto rel = [&](double t) {
    if (!t_first) t_first = t;
    return t - *t_first;
  };
  const auto t0 = Clock::now();
  auto end_at = Clock::time_point::max();
  while (!g_node_stop && Clock::now() < end_at && (o.duration <= 0 || seconds_since(t0) < o.duration)) {
    states.wait(0.01);
    trackers.take_each([&](const msg::TrackerSample& m) {
      seen(m.side() == 0 ? "tracker_right" : "tracker_left", "tracker", m.seq());
      OperatorEvent e;
      e.type = OperatorEvent::Type::kTracker;
      e.side = m.side();
      e.tracker = dds::from_msg(m);
      e.t = e.tracker.t = rel(m.t_s());
      session << io::event_line(e) << '\n';
    });
    gloves.take_each([&](const msg::GloveSample& m) {
      seen(m.side() == 0 ? "glove_right" : "glove_left", "glove", m.seq());
      OperatorEvent e;
      e.type = OperatorEvent::Type::kGlove;
      e.side = m.side();
      e.glove = dds::from_msg(m);
      e.t = e.glove.t = rel(m.t_s());
      session << io::event_line(e) << '\n';
    });
    states.take_each([&](const msg::RobotState& m) {
      seen("state", "state", m.seq());
      if (log.is_open())
        log << json{{"topic", "state"}, {"seq", m.seq()}, {"t", m.t_s()}, {"q", m.q()}, {"qd", m.qd()}, {"touch", m.touch()}}.dump()
            << '\n';
    });
    commands.take_each([&](const msg::JointCommand& m) {
      seen("command", "command", m.seq());
      if (log.is_open())
        log << json{{"topic", "command"}, {"seq", m.seq()}, {"t", m.t_s()}, {"mode", m.mode()}, {"state_seq", m.state_seq()},
                    {"q", m.q()}, {"tau", m.tau()}}.dump()
            << '\n';
    });
    results.take_each([&](const msg::GeometryResult& m) {
      ++counts["geometry"];
      if (log.is_open())
        log << json{{"topic", "geometry"}, {"seq", m.seq()}, {"t", m.t_s()}, {"mass_kg", m.mass_kg()},
                    {"min_distance_m", m.min_distance_m()}, {"interference", m.interference()}}.dump()
            << '\n';
    });
    feedback.take_each([&](const msg::ForceFeedback& m) {
      ++counts["feedback"];
      if (log.is_open())
        log << json{{"topic", "feedback"}, {"t", m.t_s()}, {"side", m.side() == 0 ? "right" : "left"},
                    {"force", m.finger_force_n()}}.dump()
            << '\n';
    });
    events.take_each([&](const msg::Event& m) {
      ++counts["events"];
      if (log.is_open())
        log << json{{"topic", "event"}, {"t", m.t_s()}, {"node", m.node()}, {"kind", m.kind()}, {"text", m.text()}}.dump()
            << '\n';
      if (m.node() == "operator" && m.kind() == "end" && !end_seen) {
        end_seen = true;
        end_at = Clock::now() + std::chrono::milliseconds(500);  // the last messages in flight
      }
    });
  }
  session.flush();
  log.flush();
  const json out{{"node", "recorder"}, {"received", counts}, {"sequence_gaps", gaps}};
  std::cout << out.dump() << std::endl;
  return 0;
}

// ------------------------------------------------------------------------------------------
// viewer

#ifdef ULNA_HAVE_VIEWER
struct ViewerNodeOptions {
  std::string model;
  std::string serve = "127.0.0.1:8080";
  double duration = 0.0;  // [s] wall; 0 = until Ctrl-C
  int domain = -1;
};

// The operator's view as a node: the robot as its state says (a never-stepped copy of the
// model posed at the measured joints), the operator's trackers as ghosts, witness lines from
// its own geometric check of the measured configuration, force feedback, the stereo stream
// rendered from the same pose, and the nodes' events (interlock, alarm) as the mode. Read-only.
int run_viewer_node(const ViewerNodeOptions& o) {
  const sim::RobotContext ctx = sim::load_robot(o.model);
  sim::SimRobotOptions ro;
  ro.model_path = ctx.model_path;
  sim::SimRobot robot(ro);  // never stepped: posed at the measured joints for drawing
  const mjModel* m = robot.model();
  geometry::GeometryData gd = geometry::make_data(ctx.geometry);
  std::vector<double> config = ctx.config0;
  const int elbow = robot.info().joint_index("right_elbow");
  const std::size_t n = robot.info().joints.size();

  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "viewer");
  dds::Reader<msg::RobotStatePubSubType> states(p, dds::kTopicState, dds::stream_reader_qos(1.0, 5.0));
  dds::Reader<msg::JointCommandPubSubType> commands(p, dds::kTopicCommand, dds::stream_reader_qos(1.0, 5.0));
  dds::Reader<msg::TrackerSamplePubSubType> trackers(p, dds::kTopicTracker, dds::stream_reader_qos(1.0, 5.0, 8));
  dds::Reader<msg::ForceFeedbackPubSubType> feedback(p, dds::kTopicFeedback, dds::stream_reader_qos(1.0, 5.0, 8));
  dds::Reader<msg::EventPubSubType> events(p, dds::kTopicEvents, dds::reliable_reader_qos());
  auto server = teleop::start_viewer(o.serve, false, m, "ulna node viewer");
  teleop::StereoFeed stereo(m, *server);
  install_stop_handlers();
  std::fprintf(stderr, "ulna node viewer: domain %d, read-only%s\n", domain, o.duration > 0 ? "" : " (Ctrl-C stops)");

  msg::RobotState st;
  msg::JointCommand cmd;
  bool have_state = false, have_cmd = false;
  teleop::ViewerState v;
  std::uint64_t states_drawn = 0;
  const auto t0 = Clock::now();
  while (!g_node_stop && (o.duration <= 0 || seconds_since(t0) < o.duration)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));  // 40 Hz
    if (states.take_latest(st) && st.q().size() == n) have_state = true;
    if (commands.take_latest(cmd) && cmd.q().size() == n) have_cmd = true;
    trackers.take_each([&](const msg::TrackerSample& mt) {
      if (mt.side() <= 1) v.trackers[mt.side()] = dds::from_msg(mt.X_ST());
    });
    feedback.take_each([&](const msg::ForceFeedback& f) {
      if (f.side() <= 1)
        for (int k = 0; k < hand::kFingers; ++k) v.feedback[f.side()][k] = f.finger_force_n()[k];
    });
    events.take_each([&](const msg::Event& e) {
      const char* mode = e.kind() == "interlock" ? "interlock" : e.kind() == "alarm" ? "robot lost" : nullptr;
      if (e.kind() == "engaged" || e.kind() == "rejoin" || e.kind() == "interlock_released") mode = "tracking";
      if (e.node() == "operator" && e.kind() == "end") mode = "session ended";
      if (mode) v.modes = {mode, mode};
    });
    if (!have_state) continue;
    robot.set_joint_positions(st.q());
    ctx.write_configuration(st.q(), config);
    geometry::forward_kinematics(ctx.geometry, gd, config);
    geometry::check_interference(ctx.geometry, gd, geometry::InterferenceOptions{0.06});
    v.t = st.t_s();
    v.joint_target = have_cmd ? cmd.q()[elbow] : st.q()[elbow];
    v.joint_actual = st.q()[elbow];
    server->publish_state(teleop::viewer_state(m, robot.data(), ctx, gd, v).dump());
    stereo.post(robot.data()->qpos);
    ++states_drawn;
  }
  server->stop();
  std::cout << json{{"node", "viewer"}, {"states_drawn", states_drawn}, {"messages_sent", server->messages_sent()}}.dump()
            << std::endl;
  return 0;
}
#endif

}  // namespace

void register_node_teleop(CLI::App& node) {
  static OperatorNodeOptions oo;
  auto* op = node.add_subcommand("operator", "the operator station: a scenario or session streamed in real time");
  op->add_option("--scenario", oo.run.scenario, "named scenario (ulna run --help lists them)");
  op->add_option("--session", oo.run.session_path, "session file instead of a scenario")->check(CLI::ExistingFile);
  op->add_option("--operator", oo.run.operator_path, "operator calibration for world-frame tracker samples");
  op->add_option("--retarget", oo.run.retarget, "posture or position");
  op->add_option("--glove-config", oo.run.glove_config, "maps raw glove values in the session");
  op->add_option("--model", oo.run.model, "MJCF scene (default: the bundled scene)");
  op->add_option("--duration", oo.run.duration, "stream only this long [s]")->check(kDuration);
  op->add_option("--wait", oo.wait, "wait this long for the control node to engage [s]")->check(kPositive);
  op->add_option("--readers", oo.readers, "start streaming once this many nodes read the samples (2 with a recorder)")
      ->check(kPositive);
  add_domain_option(*op, oo.domain);
  op->callback([] { exit_code() = run_operator_node(oo); });

  static ControlNodeOptions co;
  auto* c = node.add_subcommand("control", "the control device: operator samples and robot state in, signed torques out");
  c->add_option("--key", co.key, "shared command key file (ulna node keygen)")->required()->check(CLI::ExistingFile);
  c->add_option("--model", co.model, "MJCF scene (default: the bundled scene)");
  c->add_option("--report", co.report_path, "write the run report here (default: stdout)");
  c->add_option("--duration", co.duration, "robot seconds after engaging; 0 = until the operator's end event")
      ->check(kNonNegative);
  c->add_option("--geometry-timeout", co.geometry_timeout, "interlock after this long [s] of control cycles without a newer geometry result (counted in the robot states acted on, so stalls do not count)")
      ->check(kPositive)
      ->capture_default_str();
  c->add_option("--stop-within", co.stop_within,
                 "keep each arm's speed to what the interlock stops within this long of losing the geometry node [s] "
                 "(its deceleration from the mass properties and effort limits); 0 = no limit")
      ->check(kNonNegative)
      ->capture_default_str();
  c->add_option("--robot-timeout", co.robot_timeout, "alarm and stop commanding after this long without robot state [s]")
      ->check(kPositive);
  c->add_option("--wait", co.wait, "wait this long for the robot and geometry nodes at start-up [s]")
      ->check(kPositive);
  c->add_flag("!--no-geometry", co.require_geometry, "run without a geometry node (no interlock; not safe)");
  c->add_flag("!--no-avoidance", co.control.avoidance, "disable interference avoidance");
  add_domain_option(*c, co.domain);
  c->callback([] { exit_code() = run_control_node(co); });

  static RecorderNodeOptions rc;
  auto* r = node.add_subcommand("recorder", "records every topic: operator samples as a session file, the rest as JSON lines");
  r->add_option("session", rc.session_out, "session file to write (replays with ulna run --session)")->required();
  r->add_option("--log", rc.log_out, "also write robot state, commands, geometry, feedback and events here");
  r->add_option("--duration", rc.duration, "wall seconds; 0 = until the operator's end event or Ctrl-C")
      ->check(kNonNegative);
  add_domain_option(*r, rc.domain);
  r->callback([] { exit_code() = run_recorder_node(rc); });

#ifdef ULNA_HAVE_VIEWER
  static ViewerNodeOptions vo;
  auto* v = node.add_subcommand("viewer", "the operator's view in a browser, from the robot state and the operator's samples");
  v->add_option("--model", vo.model, "MJCF scene (default: the bundled scene)");
  v->add_option("--serve", vo.serve, "ADDR:PORT to serve on (loopback by default)")->capture_default_str();
  v->add_option("--duration", vo.duration, "wall seconds; 0 = until Ctrl-C")->check(kNonNegative);
  add_domain_option(*v, vo.domain);
  v->callback([] { exit_code() = run_viewer_node(vo); });
#endif
}

}  // namespace ulna::cli
