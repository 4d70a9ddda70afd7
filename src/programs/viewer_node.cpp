#include "programs/viewer_node.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "programs/node_common.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"
#include "taps/viewer_feed.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ulna::programs {
namespace {

using nlohmann::json;
using Clock = NodeClock;

/// What the nodes' events say the loop is doing, for the viewer (null: nothing new).
const char* viewer_mode(const msg::Event& e) {
  if (e.kind() == "engaged" || e.kind() == "rejoin" || e.kind() == "interlock_released") return "tracking";
  if (e.kind() == "interlock") return "interlock";
  if (e.kind() == "alarm") return "robot lost";
  if (e.node() == "operator" && e.kind() == "end") return "session ended";
  return nullptr;
}

}  // namespace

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

}  // namespace ulna::programs
