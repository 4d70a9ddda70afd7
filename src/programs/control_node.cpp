#include "programs/control_node.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds/command_auth.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "nodes/control_supervisor.hpp"
#include "programs/node_common.hpp"
#include "sim/robot_context.hpp"
#include "teleop/loop_priority.hpp"
#include "teleop/run_metrics.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ulna::programs {
namespace {

using nlohmann::json;
using Clock = NodeClock;

/// The control node's DDS side: it moves bytes between the topics and the supervisor, the
/// controller and the metrics (src/nodes/control_supervisor.hpp has the logic).
class ControlNode {
 public:
  ControlNode(const ControlNodeOptions& o, const sim::RobotContext& ctx, control::Controller& ctl, teleop::RunMetrics& metrics)
      : key_(dds::load_key(o.key)),
        ctl_(ctl),
        metrics_(metrics),
        domain_(node_domain(o.domain)),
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
    if (command_watch_.writers().conflicts() > 0)
      return dds::conflict_text(command_watch_.writers(), dds::kTopicCommand, "controllers");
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
      latency_us.add(1e-3 * static_cast<double>(dds::wall_clock_ns() - newest_stamp_));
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

teleop::RunReport control_report(const ControlNode& node, const nodes::ControlSupervisor& sup, const teleop::RunMetrics& metrics,
                                 const control::Controller& ctl, const teleop::StopMeter& stops, const std::string& model,
                                 double wall) {
  const auto& c = sup.counts();
  teleop::RunReport report;
  report.scenario = sup.scenario(), report.model = model, report.mode = "distributed", report.wall_s = wall;
  metrics.report(ctl, report);
  report.add_section("latency_us") = percentiles_us(node.latency_us);
  report.add_section("transport_latency_us") = percentiles_us(node.transport_us_);
  report.add_section("nodes") = {{"commands_sent", node.commands_sent()},
                                 {"robot",
                                  {{"states_missed", c.states_missed},
                                   {"max_gap_ms", 1e3 * c.state_max_gap_s},
                                   {"malformed", c.state_malformed},
                                   {"lost", c.robot_lost},
                                   {"rejoins", c.robot_rejoins}}},
                                 {"geometry",
                                  {{"results", c.geometry_results},
                                   {"interference", c.geometry_interference},
                                   {"max_gap_ms", 1e3 * c.geometry_max_gap_s},
                                   {"releases", c.interlock_releases},
                                   {"interlocks", stops.report("after_last_result_ms")}}}};
  return report;
}

}  // namespace

int run_control_node(const ControlNodeOptions& o) {
  const sim::RobotContext ctx = sim::load_robot(o.model);  // vetted and loaded at the priority it was started with
  const teleop::LoopPriority priority;                     // the control loop is real time; DDS's threads inherit it
  control::ControlConfig cc = o.control;
  cc.period = ctx.info.control_period;
  cc.interlock.stop_within = o.require_geometry ? o.stop_within : 0.0;
  cc.interlock.stop_detection = o.geometry_timeout;
  const control::ControlSetup setup = ctx.control_setup();
  control::Controller ctl(cc, setup);
  teleop::RunMetrics metrics(ctx.geometry, ctx.config0, setup);
  teleop::StopMeter stops(setup, cc.period);
  ControlNode node(o, ctx, ctl, metrics);
  nodes::ControlSupervisor sup(
      {cc.period, o.geometry_timeout, o.robot_timeout, o.operator_gone, o.wait, o.duration, o.require_geometry});
  install_stop_handlers();
  std::fprintf(stderr,
               "ulna node control: domain %d, key %s; interlock after %.0f ms without geometry, alarm after %.0f ms "
               "without the robot\n",
               node.domain(), o.key.c_str(), o.geometry_timeout * 1e3, o.robot_timeout * 1e3);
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
  teleop::RunReport report = control_report(node, sup, metrics, ctl, stops, ctx.model_path, seconds_since(wall0));
  report.add_section("alarm") = alarm.empty() ? json(nullptr) : json(alarm);
  report.loop_priority = priority.got();
  mark_node_end(report, !alarm.empty(), !done);
  write_report(teleop::to_json(report), o.report_path);
  std::fprintf(stderr,
               "ulna node control: %.2f s, %ld cycles; self contacts %ld; safe stops %ld, interlocks %ld; "
               "latency tracker->command median %.0f us, p99 %.0f us\n",
               report.duration_s.value_or(0.0), ctl.counters().cycles, metrics.self_contact_steps(), ctl.counters().safe_stops,
               ctl.counters().interlocks, node.latency_us.quantile(0.5), node.latency_us.quantile(0.99));
  return node_exit_code(!alarm.empty(), !done);
}

}  // namespace ulna::programs
