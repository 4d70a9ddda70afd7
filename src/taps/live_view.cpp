#include "taps/live_view.hpp"

#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::teleop {

using nlohmann::json;

LiveViewTap::LiveViewTap(const RunOptions& o, const sim::RobotContext& ctx, sim::SimRobot& robot, int elbow,
                         const MetricsTap& metrics, XrSource* xr, const XrLatencyTap* latency)
    : ctx_(ctx), robot_(robot), elbow_(elbow), metrics_(metrics), xr_(xr), latency_(latency), on_finished_(o.on_finished) {
  std::function<void(std::uint64_t, bool, std::string_view)> on_message;
  if (xr)
    on_message = [xr](std::uint64_t session, bool control, std::string_view text) { xr->on_message(session, control, text); };
  std::function<void(std::uint64_t)> on_closed;
  if (xr) on_closed = [xr](std::uint64_t session) { xr->on_closed(session); };
  server_ = start_viewer(o.serve, o.allow_control, robot.model(), "ulna run", std::move(on_message),
                         ServeTls{o.tls, o.tls_cert, o.tls_key}, std::move(on_closed), o.xr);
  if (o.on_serving) o.on_serving(server_->url());
  const int w = o.stream_width > 0 ? o.stream_width : o.xr ? 480 : 640;
  const int h = o.stream_height > 0 ? o.stream_height : o.xr ? 360 : 480;
  stereo_ = std::make_unique<StereoFeed>(robot.model(), *server_, w, h);
}

LiveViewTap::~LiveViewTap() {
  stereo_.reset();
  server_->stop();
}

void LiveViewTap::on_cycle(const CycleView& v) {
  if (v.k % (v.k - v.last_miss < 1000 ? 100 : 25) == 0) publish(v);
}

void LiveViewTap::publish(const CycleView& cv) {
  const control::Controller& ctl = cv.controller;
  ViewerState v;
  v.t = robot_.time();
  v.deadline_misses = cv.deadline_misses;
  v.cycles = cv.k + 1;
  for (int s = 0; s < 2; ++s) {
    if (ctl.has_tracker(s)) v.trackers[s] = ctl.tracker_pose(s);
    v.feedback[s] = ctl.feedback(s).force;
    v.avoidance[s] = ctl.avoidance_scale(s);
    v.modes[s] = to_string(ctl.mode(s));
  }
  v.cycle_us = cv.cycle_us;
  v.joint_target = ctl.targets()[elbow_];
  v.joint_actual = robot_.joint_positions()[elbow_];
  last_ = viewer_state(robot_.model(), robot_.data(), ctx_, metrics_.actual(), v);
  json resume = json::array();  // what a side in its safe stop waits for (docs/xr.md, "Recovery")
  for (int s = 0; s < 2; ++s) {
    const control::ResumeNeed need = ctl.resume_need(s);
    resume.push_back({{"need_s", need.seconds}, {"need_samples", need.samples}, {"latched", ctl.latched(s)}});
  }
  last_["resume"] = resume;
  if (xr_) {
    last_["xr"] = {{"calibrated", xr_->calibrated()},
                   {"frames", xr_->frames()},
                   {"rejected", xr_->rejected()},
                   {"input_to_command_ms", latency_ ? latency_->last_ms() : -1.0}};
    last_["xr"].update(xr_->status());
    // --record-hands: the glove calibration's poses, for the page to prompt in order
    if (xr_->recording_hand_poses()) last_["xr"]["hand_poses"] = xr_->hand_pose_names();
  }
  server_->publish_state(last_.dump());
  stereo_->post(robot_.data()->qpos);
}

void LiveViewTap::on_finished(const RunReport& finished) {
  const json report = to_json(finished);
  json state = last_.is_null() ? json::object() : last_;
  json summary = json::object();
  for (const char* k : {"scenario", "duration_s", "self_contacts", "safe_stops", "nan_commands", "deadline_misses", "cycles",
                        "tracking", "min_distance", "objects", "input", "avoidance"}) {
    if (report.contains(k)) summary[k] = report[k];
  }
  state["finished"] = true;
  state["summary"] = summary;
  server_->publish_state(state.dump());
  if (on_finished_) on_finished_(finished);
}

}  // namespace ulna::teleop
