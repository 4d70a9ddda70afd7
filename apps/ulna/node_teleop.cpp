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
#include <deque>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>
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
#include "nodes/control_supervisor.hpp"
#include "teleop/loop_priority.hpp"
#include "teleop/run_metrics.hpp"
#include "teleop/teleop.hpp"
#ifdef ULNA_HAVE_VIEWER
#include "taps/episode_recorder.hpp"
#include "taps/viewer_feed.hpp"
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

/// A node's report: to the file, or stdout when none is given.
void write_report(const json& report, const std::string& path) {
  const std::string text = report.dump(2);
  if (path.empty()) {
    std::cout << text << std::endl;
    return;
  }
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << text << '\n';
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
/// The operator station's DDS side.
struct OperatorEndpoints {
  explicit OperatorEndpoints(int domain)
      : p(domain, "operator"),
        trackers(p, dds::kTopicTracker, dds::stream_writer_qos(0.1, 1.0)),
        gloves(p, dds::kTopicGlove, dds::stream_writer_qos(0.1, 1.0)),
        feedback(p, dds::kTopicFeedback, dds::stream_reader_qos(1.0, 5.0, 8)),
        events_out(p, dds::kTopicEvents, dds::reliable_writer_qos()),
        events_in(p, dds::kTopicEvents, dds::reliable_reader_qos()) {}
  void event(double t, const char* kind, const std::string& text) {
    auto e = make_event(++event_seq, t, "operator", kind, text);
    events_out.write(e);
  }
  dds::Participant p;
  dds::Writer<msg::TrackerSamplePubSubType> trackers;
  dds::Writer<msg::GloveSamplePubSubType> gloves;
  dds::Reader<msg::ForceFeedbackPubSubType> feedback;
  dds::Writer<msg::EventPubSubType> events_out;
  dds::Reader<msg::EventPubSubType> events_in;
  std::uint64_t event_seq = 0;
};

/// The sample readers matched, and the control node answered our hello (over a lossy link the
/// two sides of discovery can be seconds apart): only then are no samples lost. The answer is
/// all we wait for: the control node gives it once it is up (engaged), and it is new, whereas
/// its "engaged" event can have left its event history (64 deep) by the time a restarted
/// operator joins (docs/distributed.md, "Start-up").
std::string handshake(OperatorEndpoints& io, const OperatorNodeOptions& o, int domain) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.wait));
  while (!g_node_stop && (io.trackers.matched() < o.readers || io.gloves.matched() < o.readers) && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (io.trackers.matched() == 0 || io.gloves.matched() == 0) return "no control node on domain " + std::to_string(domain);
  const std::string hello_id = std::to_string(::getpid()) + "-" + std::to_string(dds::wall_clock_ns());
  io.event(0.0, "hello", hello_id);
  // every reader of the samples (the control node, a recorder) answers once it has matched our
  // writers: a sample sent before that would be lost to it
  std::set<std::string> ready;
  while (!g_node_stop && static_cast<int>(ready.size()) < o.readers && Clock::now() < deadline) {
    io.events_in.wait(0.1);
    io.events_in.take_each([&](const msg::Event& e) {
      if (e.kind() == "operator_ready" && e.text() == hello_id) ready.insert(e.node().to_string());
    });
  }
  if (!ready.count("control")) return "the control node did not answer (no robot state or geometry result there?)";
  if (static_cast<int>(ready.size()) < o.readers) return "not every sample reader (--readers) answered";
  return {};
}

int run_operator_node(const OperatorNodeOptions& o) {
  const sim::RobotContext ctx = sim::load_robot(o.run.model);  // the arms, for retargeting
  const Session session = teleop::load_session(o.run, ctx.arms, ctx.hand_map ? &*ctx.hand_map : nullptr);
  const double duration = o.run.duration > 0 ? o.run.duration : session.duration;
  const int domain = node_domain(o.domain);
  OperatorEndpoints io(domain);
  install_stop_handlers();
  const std::string name = o.run.session_path.empty() ? o.run.scenario : o.run.session_path;
  std::fprintf(stderr, "ulna node operator: domain %d, %s (%.1f s, %zu samples); waiting for the control node\n", domain,
               name.c_str(), duration, session.events.size());
  if (const std::string why = handshake(io, o, domain); !why.empty()) {
    std::fprintf(stderr, "ulna node operator: %s within %.0f s\n", why.c_str(), o.wait);
    return 1;
  }
  std::fprintf(stderr, "ulna node operator: streaming\n");
  io.event(0.0, "start", name);
  std::uint64_t tracker_seq = 0, glove_seq = 0;
  std::array<double, hand::kFingers> fb_max{};
  long fb_received = 0;
  const auto t0 = Clock::now();
  const double t_base = std::chrono::duration<double>(t0.time_since_epoch()).count();
  bool stopped = false;  // by a stop signal, before the session's end
  for (const OperatorEvent& e : session.events) {
    if ((stopped = g_node_stop != 0) || e.t > duration) break;
    std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(e.t)));
    // sample times on this host's monotonic clock: a restarted operator continues them, so
    // the controller does not take its samples for a stalled tracker
    if (e.type == OperatorEvent::Type::kTracker) {
      TrackerSample ts = e.tracker;
      ts.t += t_base;
      msg::TrackerSample m = dds::to_msg(ts, e.side, ++tracker_seq, now_ns());
      io.trackers.write(m);
    } else if (e.type == OperatorEvent::Type::kGlove) {
      GloveSample gs = e.glove;
      gs.t += t_base;
      msg::GloveSample m = dds::to_msg(gs, e.side, ++glove_seq, now_ns());
      io.gloves.write(m);
    }
    fb_received += io.feedback.take_each([&](const msg::ForceFeedback& f) {
      for (int k = 0; k < hand::kFingers; ++k) fb_max[k] = std::max(fb_max[k], f.finger_force_n()[k]);
    });
  }
  io.event(seconds_since(t0), "end", name);
  if (!io.events_out.wait_acknowledged(o.linger)) {
    std::fprintf(stderr, "ulna node operator: the end of the session was not acknowledged within %.0f s\n", o.linger);
  }
  json report{{"node", "operator"}, {"scenario", name}, {"tracker_samples", tracker_seq}, {"glove_samples", glove_seq},
              {"feedback_received", fb_received}, {"feedback_max_n", fb_max}};
  mark_node_end(report, false, stopped);
  std::cout << report.dump() << std::endl;
  std::fprintf(stderr, "ulna node operator: sent %llu tracker and %llu glove samples; %ld feedback messages back\n",
               static_cast<unsigned long long>(tracker_seq), static_cast<unsigned long long>(glove_seq), fb_received);
  return node_exit_code(false, stopped);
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

/// The control node's DDS side: it moves bytes between the topics and the supervisor, the
/// controller and the metrics (src/nodes/control_supervisor.hpp has the logic).
class ControlNode {
 public:
  ControlNode(const ControlNodeOptions& o, const sim::RobotContext& ctx, control::Controller& ctl, teleop::RunMetrics& metrics)
      : key_(dds::load_key(o.key)), ctl_(ctl), metrics_(metrics), domain_(node_domain(o.domain)),
        p_(domain_, "control"),
        states_(p_, dds::kTopicState, dds::stream_reader_qos(0.1, 1.0)),
        trackers_(p_, dds::kTopicTracker, dds::stream_reader_qos(0.1, 1.0, 8)),
        gloves_(p_, dds::kTopicGlove, dds::stream_reader_qos(0.1, 1.0, 8)),
        results_(p_, dds::kTopicGeometry, dds::stream_reader_qos(0.1, 1.0, 4)),
        events_in_(p_, dds::kTopicEvents, dds::reliable_reader_qos()),
        commands_(p_, dds::kTopicCommand, dds::stream_writer_qos(0.1, 1.0)),
        feedback_out_(p_, dds::kTopicFeedback, dds::stream_writer_qos(0.1, 1.0)),
        events_out_(p_, dds::kTopicEvents, dds::reliable_writer_qos()),
        command_watch_(p_, dds::kTopicCommand, dds::stream_reader_qos(0.1, 1.0, 8)),
        tau_(ctx.info.joints.size(), 0.0) {
    command_watch_.writers().ignore(commands_.key());
  }

  /// One writer per topic: another controller's commands, or another robot's states, is an
  /// alarm (its words; "" none).
  std::string second_writer() {
    command_watch_.take_each([](const msg::JointCommand&) {});
    if (command_watch_.writers().conflicts() > 0) return dds::conflict_text(command_watch_.writers(), dds::kTopicCommand, "controllers");
    if (states_.writers().conflicts() > 0) return dds::conflict_text(states_.writers(), dds::kTopicState, "robots");
    return "";
  }

  int domain() const { return domain_; }

  /// What arrived: the newest robot state (within 2 ms) and, with it, the operator's samples
  /// (into the slots) and the geometry results; events always.
  nodes::SupervisorInput gather() {
    nodes::SupervisorInput in;
    if (states_.wait(0.002) && states_.take_latest(st_)) {
      in.state = true;
      in.state_sized = st_.q().size() == tau_.size() && st_.qd().size() == tau_.size();
      in.state_seq = st_.seq();
      in.state_t = st_.t_s();
      in.self_contact_steps = st_.self_contact_steps();
      in.table_contact_steps = st_.table_contact_steps();
      trackers_.take_each_timed([&](const msg::TrackerSample& mt, std::int64_t received_ns) {
        if (mt.side() > 1) return;
        const TrackerSample s = dds::from_msg(mt);
        slots_.tracker[mt.side()].write(s);
        metrics_.operator_sample(mt.side(), s);
        newest_stamp_ = std::max(newest_stamp_, static_cast<std::int64_t>(mt.stamp_ns()));
        transport_us_.add(1e-3 * static_cast<double>(received_ns - mt.stamp_ns()));
        in.operator_sample = true;
      });
      gloves_.take_each([&](const msg::GloveSample& mg) {
        if (mg.side() <= 1) slots_.glove[mg.side()].write(dds::from_msg(mg));
      });
      results_.take_each([&](const msg::GeometryResult& r) {
        ++in.results;
        in.result_seq = std::max(in.result_seq, static_cast<std::uint64_t>(r.seq()));
        in.interference = r.interference();
        in.interference_results += r.interference() ? 1 : 0;
      });
      in.operator_writers_matched = trackers_.matched_writers() > 0 && gloves_.matched_writers() > 0;
    }
    events_in_.take_each([&](const msg::Event& e) {
      if (e.node() != "operator") return;
      if (e.kind() == "start") in.operator_start = e.text();
      if (e.kind() == "end") in.operator_end = true;
      if (e.kind() == "hello") in.operator_hello = e.text();
    });
    in.now = std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
    return in;
  }

  void publish(const nodes::SupervisorOutput& out, double t) {
    for (int i = 0; i < out.event_count; ++i) {
      const auto& ev = out.events[static_cast<std::size_t>(i)];
      auto e = make_event(++event_seq_, t, "control", ev.kind, ev.text);
      events_out_.write(e);
      std::fprintf(stderr, "ulna node control: t = %.3f s  %s: %s\n", t, ev.kind.c_str(), ev.text.c_str());
    }
  }

  void publish_alarm(double t, const std::string& text) {
    auto e = make_event(++event_seq_, t, "control", "alarm", text);
    events_out_.write(e);
    std::fprintf(stderr, "ulna node control: t = %.3f s  ALARM: %s\n", t, text.c_str());
  }

  /// One control cycle on the state: the controller, the signed command, the feedback.
  void cycle(const nodes::SupervisorOutput& out, teleop::StopMeter& stops) {
    if (out.engage) ctl_.reset(st_.q(), out.t);
    if (out.reengage) ctl_.reengage(st_.q(), out.t);
    ctl_.set_interlock(out.interlock);
    const auto c0 = Clock::now();
    ctl_.step(out.t, st_.q(), st_.qd(), st_.touch(), slots_, tau_);
    const double cycle_us = std::chrono::duration<double, std::micro>(Clock::now() - c0).count();
    send_command(out.t);
    metrics_.add({out.t, st_.q(), out.self_contact_steps, out.table_contact_steps, cycle_us}, ctl_);
    stops.add(out.t, ctl_.interlock(), out.t_last_result, ctl_.commands(), st_.qd(), tau_);
  }

  LogHistogram latency_us, transport_us_;
  std::uint64_t commands_sent() const { return cmd_seq_; }

 private:
  void send_command(double t) {
    const auto qc = ctl_.commands();
    cmd_.seq(++cmd_seq_);
    cmd_.t_s(t);
    cmd_.stamp_ns(newest_stamp_);
    cmd_.mode(1);
    cmd_.state_seq(st_.seq());
    cmd_.q().assign(qc.begin(), qc.end());
    cmd_.tau().assign(tau_.begin(), tau_.end());
    dds::sign(key_, cmd_);
    commands_.write(cmd_);
    if (newest_stamp_ != answered_stamp_) {  // the first command that used this tracker sample
      latency_us.add(1e-3 * static_cast<double>(now_ns() - newest_stamp_));
      answered_stamp_ = newest_stamp_;
    }
    if (cmd_seq_ % 10 == 0) {  // force feedback to the gloves at 100 Hz
      for (int s = 0; s < 2; ++s) {
        fb_.seq(cmd_seq_);
        fb_.t_s(t);
        fb_.side(static_cast<std::uint8_t>(s));
        for (int k = 0; k < hand::kFingers; ++k) fb_.finger_force_n()[k] = ctl_.feedback(s).force[k];
        feedback_out_.write(fb_);
      }
    }
  }

  dds::CommandKey key_;
  control::Controller& ctl_;
  teleop::RunMetrics& metrics_;
  int domain_;
  dds::Participant p_;
  dds::Reader<msg::RobotStatePubSubType> states_;
  dds::Reader<msg::TrackerSamplePubSubType> trackers_;
  dds::Reader<msg::GloveSamplePubSubType> gloves_;
  dds::Reader<msg::GeometryResultPubSubType> results_;
  dds::Reader<msg::EventPubSubType> events_in_;
  dds::Writer<msg::JointCommandPubSubType> commands_;
  dds::Writer<msg::ForceFeedbackPubSubType> feedback_out_;
  dds::Writer<msg::EventPubSubType> events_out_;
  dds::Reader<msg::JointCommandPubSubType> command_watch_;  ///< every writer on the command topic, ours ignored
  OperatorSlots slots_;
  std::vector<double> tau_;
  msg::RobotState st_;
  msg::JointCommand cmd_;
  msg::ForceFeedback fb_;
  std::int64_t newest_stamp_ = 0, answered_stamp_ = 0;
  std::uint64_t cmd_seq_ = 0, event_seq_ = 0;
};

json control_report(const ControlNode& node, const nodes::ControlSupervisor& sup, const teleop::RunMetrics& metrics,
                    const control::Controller& ctl, const teleop::StopMeter& stops, const std::string& model, double wall) {
  const auto& c = sup.counts();
  json report{{"scenario", sup.scenario()}, {"model", model}, {"mode", "distributed"}, {"wall_s", wall}};
  report.update(metrics.report(ctl));
  report["latency_us"] = percentiles_us(node.latency_us);
  report["transport_latency_us"] = percentiles_us(node.transport_us_);
  report["nodes"] = {{"commands_sent", node.commands_sent()},
                     {"robot", {{"states_missed", c.states_missed}, {"max_gap_ms", 1e3 * c.state_max_gap_s},
                                {"malformed", c.state_malformed}, {"lost", c.robot_lost}, {"rejoins", c.robot_rejoins}}},
                     {"geometry", {{"results", c.geometry_results}, {"interference", c.geometry_interference},
                                   {"max_gap_ms", 1e3 * c.geometry_max_gap_s}, {"releases", c.interlock_releases},
                                   {"interlocks", stops.report("after_last_result_ms")}}}};
  return report;
}

int run_control_node(const ControlNodeOptions& o) {
  const sim::RobotContext ctx = sim::load_robot(o.model);  // vetted and loaded at the priority it was started with
  const teleop::LoopPriority priority;  // the control loop is real time; DDS's threads inherit it
  control::ControlConfig cc = o.control;
  cc.period = ctx.info.control_period;
  cc.interlock.stop_within = o.require_geometry ? o.stop_within : 0.0;
  cc.interlock.stop_detection = o.geometry_timeout;
  const control::ControlSetup setup = ctx.control_setup();
  control::Controller ctl(cc, setup);
  teleop::RunMetrics metrics(ctx.geometry, ctx.config0, setup);
  teleop::StopMeter stops(setup, cc.period);
  ControlNode node(o, ctx, ctl, metrics);
  nodes::ControlSupervisor sup({cc.period, o.geometry_timeout, o.robot_timeout, o.operator_gone, o.wait, o.duration,
                                o.require_geometry});
  install_stop_handlers();
  std::fprintf(stderr, "ulna node control: domain %d, key %s; interlock after %.0f ms without geometry, alarm after %.0f ms "
               "without the robot\n", node.domain(), o.key.c_str(), o.geometry_timeout * 1e3, o.robot_timeout * 1e3);
  const auto wall0 = Clock::now();
  double t = 0.0;
  std::string alarm;
  bool done = false;  // the session's end (else a stop signal ended the loop)
  while (!g_node_stop) {
    const nodes::SupervisorOutput out = sup.step(node.gather());
    if (out.action == nodes::SupervisorOutput::Action::kCycle) t = out.t;
    node.publish(out, t);
    if (alarm = node.second_writer(); !alarm.empty()) {  // no more commands: the robot holds
      node.publish_alarm(t, alarm);
      break;
    }
    if (out.action == nodes::SupervisorOutput::Action::kFailed) {
      std::fprintf(stderr, "ulna node control: %s on domain %d within %.0f s\n", out.failure.c_str(), node.domain(), o.wait);
      return 1;
    }
    if ((done = out.action == nodes::SupervisorOutput::Action::kDone)) break;
    if (out.action == nodes::SupervisorOutput::Action::kCycle) node.cycle(out, stops);
  }
  json report = control_report(node, sup, metrics, ctl, stops, ctx.model_path, seconds_since(wall0));
  report["alarm"] = alarm.empty() ? json(nullptr) : json(alarm);
  report["loop_priority"] = priority.got();
  mark_node_end(report, !alarm.empty(), !done);
  write_report(report, o.report_path);
  std::fprintf(stderr, "ulna node control: %.2f s, %ld cycles; self contacts %ld; safe stops %ld, interlocks %ld; "
               "latency tracker->command median %.0f us, p99 %.0f us\n",
               report["duration_s"].get<double>(), ctl.counters().cycles, report["self_contacts"].get<long>(),
               ctl.counters().safe_stops, ctl.counters().interlocks, node.latency_us.quantile(0.5),
               node.latency_us.quantile(0.99));
  return node_exit_code(!alarm.empty(), !done);
}

// ------------------------------------------------------------------------------------------
// recorder

struct RecorderNodeOptions {
  std::string session_out;  // operator samples as a session file (replays with ulna run --session)
  std::string log_out;      // everything else, one JSON line per message
  double duration = 0.0;    // [s] wall; 0 = until the operator's end event or Ctrl-C
  int domain = -1;
  teleop::EpisodeOptions episode;  // --record-episode: the loop as a demonstration episode (docs/episodes.md)
  std::string model;               // the robot's description (the episode's joints, cameras)
};

/// The recorder's readers and files: operator samples to the session file, the rest to the
/// log; counts per stream, sequence gaps per topic.
class Recorder {
 public:
  Recorder(const RecorderNodeOptions& o)
      : session_(o.session_out), domain_(node_domain(o.domain)), p_(domain_, "recorder"),
        // depth 256: a recorder keeps everything that arrives between two wake-ups
        trackers_(p_, dds::kTopicTracker, dds::stream_reader_qos(1.0, 5.0, 256)),
        gloves_(p_, dds::kTopicGlove, dds::stream_reader_qos(1.0, 5.0, 256)),
        commands_(p_, dds::kTopicCommand, dds::stream_reader_qos(1.0, 5.0, 256)),
        states_(p_, dds::kTopicState, dds::stream_reader_qos(1.0, 5.0, 256)),
        results_(p_, dds::kTopicGeometry, dds::stream_reader_qos(1.0, 5.0, 256)),
        feedback_(p_, dds::kTopicFeedback, dds::stream_reader_qos(1.0, 5.0, 256)),
        events_(p_, dds::kTopicEvents, dds::reliable_reader_qos()),
        events_out_(p_, dds::kTopicEvents, dds::reliable_writer_qos()) {
    if (!session_) throw std::runtime_error("cannot write " + o.session_out);
    if (!o.episode.path.empty()) {
      ctx_ = std::make_unique<sim::RobotContext>(sim::load_robot(o.model));
      teleop::EpisodeMeta meta;
      meta.source = "ulna node recorder, DDS domain " + std::to_string(domain_);
      meta.is_session = true;
      meta.control_json = json{{"recorded_by", "ulna node recorder"}}.dump();
      episode_ = std::make_unique<teleop::EpisodeRecorder>(o.episode, ctx_->model.get(), *ctx_, ctx_->info.control_period, meta);
      const std::size_t n = ctx_->info.joints.size();
      unknown_.assign(n, std::numeric_limits<double>::quiet_NaN());
      effort_.assign(n, 0.0);
    }
    if (!o.log_out.empty()) {
      log_.open(o.log_out);
      if (!log_) throw std::runtime_error("cannot write " + o.log_out);
    }
  }
  int domain() const { return domain_; }

  /// Everything that arrived within 10 ms; true when the operator's end event came.
  bool take() {
    states_.wait(0.01);
    take_operator();
    states_.take_each([&](const msg::RobotState& m) {
      seen("state", "state", m.seq());
      if (episode_) {
        recent_.push_back(m);
        if (recent_.size() > 512) recent_.pop_front();
      }
      line(json{{"topic", "state"}, {"seq", m.seq()}, {"t", m.t_s()}, {"q", m.q()}, {"qd", m.qd()}, {"touch", m.touch()}});
    });
    commands_.take_each([&](const msg::JointCommand& m) {
      seen("command", "command", m.seq());
      if (episode_) episode_cycle(m);
      line(json{{"topic", "command"}, {"seq", m.seq()}, {"t", m.t_s()}, {"mode", m.mode()}, {"state_seq", m.state_seq()},
                {"q", m.q()}, {"tau", m.tau()}});
    });
    results_.take_each([&](const msg::GeometryResult& m) {
      ++counts_["geometry"];
      line(json{{"topic", "geometry"}, {"seq", m.seq()}, {"t", m.t_s()}, {"mass_kg", m.mass_kg()},
                {"min_distance_m", m.min_distance_m()}, {"interference", m.interference()}});
    });
    feedback_.take_each([&](const msg::ForceFeedback& m) {
      ++counts_["feedback"];
      if (m.side() <= 1) {
        for (int f = 0; f < hand::kFingers; ++f) feedback_last_[m.side()][f] = m.finger_force_n()[f];
      }
      line(json{{"topic", "feedback"}, {"t", m.t_s()}, {"side", m.side() == 0 ? "right" : "left"}, {"force", m.finger_force_n()}});
    });
    bool end = false;
    events_.take_each([&](const msg::Event& m) {
      ++counts_["events"];
      line(json{{"topic", "event"}, {"t", m.t_s()}, {"node", m.node()}, {"kind", m.kind()}, {"text", m.text()}});
      end = end || (m.node() == "operator" && m.kind() == "end");
      if (m.node() == "operator" && m.kind() == "hello") hello_ = m.text();
    });
    // an operator's hello is answered once its sample writers are matched here (its first
    // samples would be lost to the recorder otherwise)
    if (!hello_.empty() && trackers_.matched_writers() > 0 && gloves_.matched_writers() > 0) {
      auto e = make_event(++event_seq_, 0.0, "recorder", "operator_ready", hello_);
      events_out_.write(e);
      hello_.clear();
    }
    return end;
  }

  /// `interrupted`: a stop signal ended the recording (the episode's `ended` says so).
  json report(bool interrupted) {
    session_.flush();
    log_.flush();
    json r{{"node", "recorder"}, {"received", counts_}, {"sequence_gaps", gaps_}};
    mark_node_end(r, false, interrupted);
    if (episode_) {
      r["episode"] = episode_->close(nullptr, interrupted ? "interrupted" : "input_done");
      r["episode"]["commands_without_state"] = unmatched_;
      episode_.reset();
    }
    return r;
  }

 private:
  void take_operator() {
    trackers_.take_each([&](const msg::TrackerSample& m) {
      seen(m.side() == 0 ? "tracker_right" : "tracker_left", "tracker", m.seq());
      OperatorEvent e;
      e.type = OperatorEvent::Type::kTracker;
      e.side = m.side();
      e.tracker = dds::from_msg(m);
      e.t = e.tracker.t = rel(m.t_s());
      session_ << io::event_line(e) << '\n';
      if (e.side <= 1) {
        tracker_last_[e.side] = e.tracker;
        have_tracker_[e.side] = true;
      }
    });
    gloves_.take_each([&](const msg::GloveSample& m) {
      seen(m.side() == 0 ? "glove_right" : "glove_left", "glove", m.seq());
      OperatorEvent e;
      e.type = OperatorEvent::Type::kGlove;
      e.side = m.side();
      e.glove = dds::from_msg(m);
      e.t = e.glove.t = rel(m.t_s());
      session_ << io::event_line(e) << '\n';
      if (e.side <= 1) {
        glove_last_[e.side] = e.glove;
        have_glove_[e.side] = true;
      }
    });
  }
  /// One command and the state it was computed from: a cycle of the episode (its action the
  /// command's positions, its effort the previous command's torques, the scene from the state).
  void episode_cycle(const msg::JointCommand& c) {
    const auto it = std::find_if(recent_.rbegin(), recent_.rend(), [&](const msg::RobotState& s) { return s.seq() == c.state_seq(); });
    const std::size_t n = ctx_->info.joints.size();
    if (it == recent_.rend() || it->q().size() != n || c.q().size() != n || it->qd().size() != n) {
      ++unmatched_;
      return;
    }
    const msg::RobotState& st = *it;
    const mjModel* m = ctx_->model.get();
    const bool scene = st.scene_qpos().size() == static_cast<std::size_t>(m->nq) && st.scene_qvel().size() == static_cast<std::size_t>(m->nv);
    teleop::CycleRecord r;
    r.t = st.t_s();
    r.q = st.q();
    r.qd = st.qd();
    r.effort = effort_;
    r.tau = c.tau().size() == n ? std::span<const double>(c.tau()) : std::span<const double>(unknown_);
    r.touch = st.touch();
    r.q_cmd = c.q();
    r.v_cmd = r.a_cmd = r.target = unknown_;
    r.feedback = feedback_last_;
    for (int s = 0; s < 2; ++s) {
      r.tracker[s] = have_tracker_[s] ? &tracker_last_[s] : nullptr;
      r.glove[s] = have_glove_[s] ? &glove_last_[s] : nullptr;
    }
    r.mj_qpos = scene ? st.scene_qpos().data() : nullptr;
    r.mj_qvel = scene ? st.scene_qvel().data() : nullptr;
    episode_->on_cycle(r);
    if (c.tau().size() == n) effort_.assign(c.tau().begin(), c.tau().end());
  }
  // counts per stream (both arms' samples apart), gaps per topic (one sequence for both arms)
  void seen(const std::string& stream, const std::string& topic, std::uint64_t seq) {
    ++counts_[stream];
    auto& last = last_seq_[topic];
    if (last != 0 && seq > last + 1) gaps_[topic] += seq - last - 1;
    last = std::max(last, seq);
  }
  void line(const json& j) {
    if (log_.is_open()) log_ << j.dump() << '\n';
  }
  /// Session times from the first operator sample (the operator stamps its host's clock).
  double rel(double t) {
    if (!t_first_) t_first_ = t;
    return t - *t_first_;
  }

  std::ofstream session_, log_;
  int domain_;
  dds::Participant p_;
  dds::Reader<msg::TrackerSamplePubSubType> trackers_;
  dds::Reader<msg::GloveSamplePubSubType> gloves_;
  dds::Reader<msg::JointCommandPubSubType> commands_;
  dds::Reader<msg::RobotStatePubSubType> states_;
  dds::Reader<msg::GeometryResultPubSubType> results_;
  dds::Reader<msg::ForceFeedbackPubSubType> feedback_;
  dds::Reader<msg::EventPubSubType> events_;
  dds::Writer<msg::EventPubSubType> events_out_;
  std::string hello_;
  std::uint64_t event_seq_ = 0;
  std::map<std::string, std::uint64_t> counts_, gaps_, last_seq_;
  std::optional<double> t_first_;
  // the episode (--record-episode)
  std::unique_ptr<sim::RobotContext> ctx_;
  std::unique_ptr<teleop::EpisodeRecorder> episode_;
  std::deque<msg::RobotState> recent_;  ///< the last 512 states, for the commands computed from them
  std::vector<double> unknown_, effort_;
  std::array<std::array<double, hand::kFingers>, 2> feedback_last_{};
  std::array<TrackerSample, 2> tracker_last_{};
  std::array<GloveSample, 2> glove_last_{};
  std::array<bool, 2> have_tracker_{false, false}, have_glove_{false, false};
  long unmatched_ = 0;
};

int run_recorder_node(const RecorderNodeOptions& o) {
  Recorder rec(o);
  install_stop_handlers();
  std::fprintf(stderr, "ulna node recorder: domain %d, operator samples -> %s%s%s\n", rec.domain(), o.session_out.c_str(),
               o.log_out.empty() ? "" : ", the rest -> ", o.log_out.c_str());
  const auto t0 = Clock::now();
  auto end_at = Clock::time_point::max();
  while (!g_node_stop && Clock::now() < end_at && (o.duration <= 0 || seconds_since(t0) < o.duration)) {
    if (rec.take() && end_at == Clock::time_point::max()) end_at = Clock::now() + std::chrono::milliseconds(500);  // the last messages in flight
  }
  std::cout << rec.report(g_node_stop != 0).dump() << std::endl;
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
/// What the nodes' events say the loop is doing, for the viewer (null: nothing new).
const char* viewer_mode(const msg::Event& e) {
  if (e.kind() == "engaged" || e.kind() == "rejoin" || e.kind() == "interlock_released") return "tracking";
  if (e.kind() == "interlock") return "interlock";
  if (e.kind() == "alarm") return "robot lost";
  if (e.node() == "operator" && e.kind() == "end") return "session ended";
  return nullptr;
}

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
      if (f.side() <= 1) std::copy_n(f.finger_force_n().begin(), hand::kFingers, v.feedback[f.side()].begin());
    });
    events.take_each([&](const msg::Event& e) {
      if (const char* mode = viewer_mode(e)) v.modes = {mode, mode};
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
  json report{{"node", "viewer"}, {"states_drawn", states_drawn}, {"messages_sent", server->messages_sent()}};
  mark_node_end(report, false, g_node_stop != 0);
  std::cout << report.dump() << std::endl;
  return 0;
}
#endif

}  // namespace

void register_node_teleop(CLI::App& node) {
  static OperatorNodeOptions oo;
  auto* op = node.add_subcommand("operator", "the operator station: a scenario or session streamed in real time");
  op->add_option("--scenario", oo.run.scenario, "named scenario (ulna run --help lists them)")->check(scenario_name());
  op->add_option("--session", oo.run.session_path, "session file instead of a scenario")->check(CLI::ExistingFile);
  op->add_option("--operator", oo.run.operator_path, "operator calibration for world-frame tracker samples")->check(CLI::ExistingFile);
  op->add_option("--retarget", oo.run.retarget, "posture or position")->check(CLI::IsMember({"posture", "position"}));
  op->add_option("--glove-config", oo.run.glove_config, "maps raw glove values in the session")->check(CLI::ExistingFile);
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
  c->add_flag("!--no-avoidance", co.control.avoidance.enabled, "disable interference avoidance");
  add_domain_option(*c, co.domain);
  c->callback([] { exit_code() = run_control_node(co); });

  static RecorderNodeOptions rc;
  auto* r = node.add_subcommand("recorder", "records every topic: operator samples as a session file, the rest as JSON lines");
  r->add_option("session", rc.session_out, "session file to write (replays with ulna run --session)")->required();
  r->add_option("--log", rc.log_out, "also write robot state, commands, geometry, feedback and events here");
  r->add_option("--duration", rc.duration, "wall seconds; 0 = until the operator's end event or Ctrl-C")
      ->check(kNonNegative);
  add_domain_option(*r, rc.domain);
  r->add_option("--record-episode", rc.episode.path,
                "also write the loop as a demonstration episode (HDF5, docs/episodes.md): states, commands, operator "
                "samples, the stereo pair rendered from the robot node's scene state");
  r->add_option("--model", rc.model, "with --record-episode: the robot's description (default: models/scene.xml)");
  r->add_option("--episode-rate", rc.episode.rate, "the episode's steps per second [Hz]")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e6));
  r->add_flag("!--no-episode-images", rc.episode.images, "an episode without the stereo pair");
  static std::string rc_image = "640x480";
  r->add_option("--episode-image", rc_image, "each camera's image in the episode, WIDTHxHEIGHT [px]")->capture_default_str();
  r->callback([] {
    parse_image_size(rc_image, rc.episode.image_width, rc.episode.image_height);
    check_episode_rate(rc.episode.rate, 0.001);  // the robot node's control period (docs/distributed.md)
    exit_code() = run_recorder_node(rc);
  });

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
