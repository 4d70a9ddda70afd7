#include "programs/operator_node.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <iostream>
#include <set>
#include <string>
#include <thread>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "programs/node_common.hpp"
#include "sim/robot_context.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ulna::programs {
namespace {

using nlohmann::json;
using Clock = NodeClock;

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

}  // namespace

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
      msg::TrackerSample m = dds::to_msg(ts, e.side, ++tracker_seq, dds::wall_clock_ns());
      io.trackers.write(m);
    } else if (e.type == OperatorEvent::Type::kGlove) {
      GloveSample gs = e.glove;
      gs.t += t_base;
      msg::GloveSample m = dds::to_msg(gs, e.side, ++glove_seq, dds::wall_clock_ns());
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
  json report{{"node", "operator"},
              {"scenario", name},
              {"tracker_samples", tracker_seq},
              {"glove_samples", glove_seq},
              {"feedback_received", fb_received},
              {"feedback_max_n", fb_max}};
  mark_node_end(report, false, stopped);
  std::cout << report.dump() << std::endl;
  std::fprintf(stderr, "ulna node operator: sent %llu tracker and %llu glove samples; %ld feedback messages back\n",
               static_cast<unsigned long long>(tracker_seq), static_cast<unsigned long long>(glove_seq), fb_received);
  return node_exit_code(false, stopped);
}

}  // namespace ulna::programs
