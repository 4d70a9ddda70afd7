#include "teleop/teleop.hpp"
#include "teleop/xr_source.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "io/glove_json.hpp"
#include "io/json_input.hpp"
#include "io/operator_json.hpp"
#include "io/session_json.hpp"
#include "io/terminal_text.hpp"
#include "teleop/object_meter.hpp"
#include "teleop/taps/episode_recorder.hpp"
#include "teleop/run_metrics.hpp"
#ifdef ULNA_HAVE_VIEWER
#include "teleop/taps/viewer_feed.hpp"
#endif
#include "ulna/robot_poses.hpp"
#include "sim/geometry_from_mujoco.hpp"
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
                                    measured_shoulder(torso_event ? &*torso_event : nullptr, e.side)).X_ST;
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

/// A session's samples, delivered when the run's clock reaches them; a looped session starts
/// again one sample interval after its last sample.
class SessionPlayer {
 public:
  SessionPlayer(const Session& s, bool loop) : s_(s), loop_(loop) {
    period_ = s.duration + (s.events.size() > 1 ? s.duration / static_cast<double>(s.events.size() - 1) : 0.01);
  }
  /// Every sample due by t, in order; `deliver` gets each (its times shifted when looped).
  template <class Fn>
  void due(double t, Fn&& deliver) {
    if (loop_ && next_ >= s_.events.size() && period_ > 0) {  // from the top, later
      next_ = 0;
      offset_ += period_;
    }
    while (next_ < s_.events.size() && s_.events[next_].t + offset_ <= t + 1e-12) {
      OperatorEvent e = s_.events[next_++];
      e.t += offset_;
      e.tracker.t += offset_;
      e.glove.t += offset_;
      deliver(e);
    }
  }

 private:
  const Session& s_;
  bool loop_;
  std::size_t next_ = 0;
  double offset_ = 0.0, period_ = 0.0;  ///< the looped session's time shift, its period [s]
};

void record_feedback(std::ofstream& record, double t, const control::Controller& ctl) {
  for (int s = 0; s < 2; ++s) {
    const auto& fb = ctl.feedback(s);
    record << json{{"t", t}, {"side", s == 0 ? "right" : "left"}, {"feedback", fb.force}, {"vibration", fb.vibration}}.dump()
           << '\n';
  }
}

/// A headset's sample as a session line (docs/formats.md), stamped when the run took it: the
/// tracker in the robot's shoulder frame (retargeted), the glove already mapped to the robot's
/// hand, so that `ulna run --session` replays what the controller took.
void record_xr(std::ofstream& record, int side, const TrackerSample* tracker, const GloveSample* glove) {
  OperatorEvent e{};  // value-initialised: GCC 12 at -O1 warned its default Pose maybe uninitialized (the ASan build)
  e.side = side;
  if (tracker) {
    e.type = OperatorEvent::Type::kTracker;
    e.t = tracker->t;
    e.tracker = *tracker;
  } else {
    e.type = OperatorEvent::Type::kGlove;
    e.t = glove->t;
    e.glove = *glove;
  }
  record << io::event_line(e) << '\n';
}

#ifdef ULNA_HAVE_VIEWER
/// The live viewer of a run: the state at 40 Hz of the run's time, the stereo stream.
class LiveView {
 public:
  /// `elbow`: the robot joint whose target and measurement the page plots (the right elbow).
  /// `xr`: the headset's input source (its control session's messages go there), or null.
  LiveView(const RunOptions& o, const sim::RobotContext& ctx, sim::SimRobot& robot, int elbow, XrSource* xr = nullptr)
      : ctx_(ctx), robot_(robot), elbow_(elbow), xr_(xr) {
    std::function<void(std::uint64_t, bool, std::string_view)> on_message;
    if (xr) on_message = [xr](std::uint64_t session, bool control, std::string_view text) { xr->on_message(session, control, text); };
    std::function<void(std::uint64_t)> on_closed;
    if (xr) on_closed = [xr](std::uint64_t session) { xr->on_closed(session); };
    server_ = start_viewer(o.serve, o.allow_control, robot.model(), "ulna run", std::move(on_message), ServeTls{o.tls, o.tls_cert, o.tls_key},
                           std::move(on_closed), o.xr);
    if (o.on_serving) o.on_serving(server_->url());
    const int w = o.stream_width > 0 ? o.stream_width : o.xr ? 480 : 640;
    const int h = o.stream_height > 0 ? o.stream_height : o.xr ? 360 : 480;
    stereo_ = std::make_unique<StereoFeed>(robot.model(), *server_, w, h);
  }
  ~LiveView() {
    stereo_.reset();
    server_->stop();
  }
  bool holds_input() const { return server_->pause_requested || server_->estop_requested; }
  void publish(const control::Controller& ctl, const geometry::GeometryData& actual, double cycle_us, long misses,
               long cycles) {
    ViewerState v;
    v.t = robot_.time();
    v.deadline_misses = misses;
    v.cycles = cycles;
    for (int s = 0; s < 2; ++s) {
      if (ctl.has_tracker(s)) v.trackers[s] = ctl.tracker_pose(s);
      v.feedback[s] = ctl.feedback(s).force;
      v.avoidance[s] = ctl.avoidance_scale(s);
      v.modes[s] = to_string(ctl.mode(s));
    }
    v.cycle_us = cycle_us;
    v.joint_target = ctl.targets()[elbow_];
    v.joint_actual = robot_.joint_positions()[elbow_];
    last_ = viewer_state(robot_.model(), robot_.data(), ctx_, actual, v);
    json resume = json::array();  // what a side in its safe stop waits for (docs/xr.md, "Recovery")
    for (int s = 0; s < 2; ++s) {
      const control::ResumeNeed need = ctl.resume_need(s);
      resume.push_back({{"need_s", need.seconds}, {"need_samples", need.samples}, {"latched", ctl.latched(s)}});
    }
    last_["resume"] = resume;
    if (xr_) {
      last_["xr"] = {{"calibrated", xr_->calibrated()}, {"frames", xr_->frames()}, {"rejected", xr_->rejected()},
                     {"input_to_command_ms", xr_latency_ms}};
      last_["xr"].update(xr_->status());
      // --record-hands: the glove calibration's poses, for the page to prompt in order
      if (xr_->recording_hand_poses()) last_["xr"]["hand_poses"] = xr_->hand_pose_names();
    }
    server_->publish_state(last_.dump());
    stereo_->post(robot_.data()->qpos);
  }
  /// The run is done: the last state again, marked finished, with the report's headline numbers
  /// (every page, also one opened later, shows them: the server keeps the latest state).
  void finish(const json& report) {
    json state = last_.is_null() ? json::object() : last_;
    json summary = json::object();
    for (const char* k : {"scenario", "duration_s", "self_contacts", "safe_stops", "nan_commands", "deadline_misses", "cycles",
                          "tracking", "min_distance", "objects", "input", "avoidance"}) {
      if (report.contains(k)) summary[k] = report[k];
    }
    state["finished"] = true;
    state["summary"] = summary;
    server_->publish_state(state.dump());
  }

  double xr_latency_ms = -1.0;  ///< the last XR sample's input to joint command (the loop sets it)

 private:
  const sim::RobotContext& ctx_;
  sim::SimRobot& robot_;
  int elbow_;
  XrSource* xr_ = nullptr;
  std::unique_ptr<viewer::ViewerServer> server_;
  std::unique_ptr<StereoFeed> stereo_;
  json last_;  ///< the latest state published
};
#endif

/// The report's `input` completed: the session's lines read and skipped (with the first
/// reasons), the head's rejected samples beside the trackers' and the gloves', and their sum.
void add_input_counts(json& report, const Session& s) {
  json& in = report["input"];
  in["session_lines"] = s.lines_read;
  in["session_lines_skipped"] = s.lines_skipped;
  in["session_skip_reasons"] = s.skip_reasons;
  const long head = report.contains("neck") && report["neck"].is_object() ? report["neck"].value("head_rejected", 0L) : 0L;
  in["head_rejected"] = head;
  in["rejected_total"] = in.value("rejected", 0L) + in.value("glove_rejected", 0L) + head;
}

/// The real-time loop's thread at a real-time priority while it runs, where the system allows
/// it: SCHED_FIFO 20, else nice -10, else as it was (said in the report). Restored after.
class LoopPriority {
 public:
  LoopPriority() {
    ::pthread_getschedparam(::pthread_self(), &policy_, &param_);
    sched_param fifo{};
    fifo.sched_priority = 20;
    if (::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &fifo) == 0) {
      got_ = "SCHED_FIFO 20";
      return;
    }
    tid_ = static_cast<id_t>(::syscall(SYS_gettid));
    nice_ = ::getpriority(PRIO_PROCESS, tid_);
    if (::setpriority(PRIO_PROCESS, tid_, -10) == 0) {
      got_ = "nice -10";
      return;
    }
    got_ = "none (no permission for SCHED_FIFO or a negative nice)";
  }
  ~LoopPriority() {
    if (got_ == "SCHED_FIFO 20") ::pthread_setschedparam(::pthread_self(), policy_, &param_);
    if (got_ == "nice -10") ::setpriority(PRIO_PROCESS, tid_, nice_);
  }
  LoopPriority(const LoopPriority&) = delete;
  LoopPriority& operator=(const LoopPriority&) = delete;
  const std::string& got() const { return got_; }

 private:
  int policy_ = SCHED_OTHER;
  sched_param param_{};
  id_t tid_ = 0;
  int nice_ = 0;
  std::string got_;
};

/// The run's stop, said on stderr when the loop sees it (the signal handler says nothing).
void say_stopped(const StopRequest& stop, double t) {
  const char* name = stop_signal_name(stop.signal.load());
  std::fprintf(stderr, "ulna run: %s at t = %.2f s: the run ends here as at its end; the report (and episode) are "
               "written\n", name ? name : "a stop request", t);
}

/// A file the run wrote, closed: a failed write is the run's error (the first one kept).
void close_output(std::ofstream& f, const std::string& path, RunEnd& end) {
  f.close();
  if (!f && end.how != RunEnd::kError) {
    end.how = RunEnd::kError;
    end.error = "could not write " + path;
  }
}

/// The episode closed complete, marked how the run ended, the report stored in it; a failed
/// write is the run's error and the report's `episode.error` (naming the file).
void close_episode(EpisodeRecorder& episode, const std::string& path, json& report, RunEnd& end, const StopRequest* stop) {
  write_run_end(report, end, stop);  // the report stored in the episode says it too
  try {
    report["episode"] = episode.close(report, to_string(end.how));
  } catch (const std::exception& e) {
    report["episode"] = {{"path", path}, {"error", e.what()}};
    if (end.how != RunEnd::kError) {
      end.how = RunEnd::kError;
      end.error = e.what();
    }
  }
}

}  // namespace

const char* to_string(RunEnd::How how) noexcept {
  switch (how) {
    case RunEnd::kInterrupted: return "interrupted";
    case RunEnd::kFault: return "fault";
    case RunEnd::kError: return "error";
    case RunEnd::kOperatorEnded: return "operator_ended";
    case RunEnd::kInputDone: break;
  }
  return "input_done";
}

void write_run_end(json& report, const RunEnd& end, const StopRequest* stop) {
  report["ended"] = to_string(end.how);
  report.erase("signal");
  report.erase("error");
  if (end.how == RunEnd::kInterrupted) {
    const char* name = stop ? stop_signal_name(stop->signal.load()) : nullptr;
    report["signal"] = name ? json(name) : json(nullptr);
  }
  if (end.how == RunEnd::kError) report["error"] = end.error;
}

/// The headset as the operator (--xr): its control session's samples; a tracked hand is a glove
/// of the "webxr-hand" layout (a --glove-config of it: calibrated), onto the robot's hand.
static std::unique_ptr<XrSource> make_xr_source(const RunOptions& o, const sim::RobotContext& ctx) {
  if (o.serve.empty() || !o.allow_control) {
    throw std::invalid_argument("the headset as the operator (--xr) needs --serve and --allow-control (its page "
                                "sends on a control session, with the token)");
  }
  hand::GloveLayout layout = hand::builtin_layout("webxr-hand");
  hand::RobotHandMap robot_hand = ctx.hand_map ? *ctx.hand_map : hand::ulna_hand_map();
  if (!o.glove_config.empty()) {
    io::GloveConfig c = io::read_glove_config(o.glove_config);
    if (c.layout.name != "webxr-hand") {
      throw std::invalid_argument("--glove " + o.glove_config + " is a " + c.layout.name +
                                  " glove's; the headset's hands need a webxr-hand configuration (ulna glove calibrate --layout webxr-hand)");
    }
    layout = std::move(c.layout);
    if (c.robot_given) robot_hand = std::move(c.robot);
  }
  return std::make_unique<XrSource>(o.xr_operator, ctx.arms, hand::GloveMapper(std::move(layout), std::move(robot_hand)));
}

json run_loop(const RunOptions& o, const sim::RobotContext& ctx, Robot& robot, const Session& session,
              const std::function<void(const CycleView&)>& observer, sim::SimRobot* sim) {
  if (o.loop && !(o.duration > 0)) throw std::invalid_argument("--loop needs --duration (how long to repeat the session)");
  const double duration = o.duration > 0 ? o.duration : session.duration;
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw std::invalid_argument("nothing to run: the session lasts 0 s (give --duration, or a session with samples after t = 0)");
  }
  if (!o.loop && !o.session_path.empty() && duration > session.duration + o.control.mode.stale_stop) {
    std::fprintf(stderr, "ulna run: --duration %.2f s is past the session's end (%.2f s): the arms hold, then stop safely\n",
                 duration, session.duration);
  }
  const control::ControlSetup setup = ctx.control_setup();
  if (!setup.neck.problem.empty()) std::fprintf(stderr, "ulna run: the neck is not driven: %s\n", setup.neck.problem.c_str());
  control::Controller ctl(o.control, setup);
  ctl.reset(robot.joint_positions(), robot.time());  // engaged where the robot is
  std::ofstream record;
  if (!o.record_path.empty()) {
    record.open(o.record_path);
    if (!record) throw std::runtime_error("cannot write " + o.record_path);
  }
  std::vector<double> tau(robot.info().joints.size(), 0.0);
  const bool motors = robot.takes_motor_commands();
  std::vector<double> motor_kp(tau.size(), 0.0), motor_kd(tau.size(), 0.0), motor_ff(tau.size(), 0.0);
  OperatorSlots slots;
  SessionPlayer player(session, o.loop);
  // a session file without --duration runs until its last samples (at its end: the duration is
  // their time) are taken: the cycle at or after that time is the last
  const long cycles = o.duration > 0 || o.session_path.empty()
                          ? std::lround(duration / o.control.period)
                          : static_cast<long>(std::ceil(duration / o.control.period - 1e-9)) + 1;
  long deadline_misses = 0;
  long last_miss = -1000000;  // the cycle of the last missed deadline
  RunMetrics metrics(ctx.geometry, ctx.config0, setup, o.series_points);
  StopMeter stops(setup, o.control.period);
  ObjectMeter objects(robot);
  // the headset as the operator: its samples from the viewer's control session
  std::unique_ptr<XrSource> xr;
  LogHistogram xr_input_to_command, xr_receipt_to_command;  // [ms]
  double xr_last_ms = -1.0;
  struct XrStamp {
    std::chrono::steady_clock::time_point received;
    double t_page = 0.0;
  };
  // per side, the newest sample a cycle delivered: the one its controller takes (docs/xr.md)
  std::array<XrStamp, 2> xr_stamps{};  std::array<bool, 2> xr_stamped{};
  long xr_unmeasured = 0, xr_superseded = 0;  // no latency value (a foreign page clock); superseded in a cycle
  // ... and where the elbows went: the target (the retargeted tracker's elbow) and the robot's
  // (its elbow joint's anchor), in the world, at 10 Hz while the arm tracks (at most 4000 rows)
  std::vector<std::array<double, 8>> xr_elbows;
  std::array<double, 2> xr_elbow_sq{0.0, 0.0};
  std::array<long, 2> xr_elbow_n{0, 0};
  // ... and the hands: the glove's targets and the robot's joints in the 20 hand slots, at 10 Hz
  // while a hand is tracked (at most 4000 rows: t, side, 20 targets, 20 actual)
  std::vector<std::array<double, 2 + 2 * kHandJoints>> xr_hands;
  std::array<double, 2> xr_glove_t{-1.0, -1.0};
  std::ofstream hand_poses_out;  // --record-hands: the calibration poses' raw hands (between cycles)
  long hand_poses_written = 0;
  if (o.xr) {
    xr = make_xr_source(o, ctx);
    xr_elbows.reserve(4000);
    xr_hands.reserve(4000);
    if (!o.xr_record_hands.empty()) {
      hand_poses_out.open(o.xr_record_hands);
      if (!hand_poses_out) throw std::runtime_error("cannot write " + o.xr_record_hands);
      xr->record_hand_poses(true);
    }
  } else if (!o.xr_record_hands.empty()) {
    throw std::invalid_argument("--record-hands records a headset's tracked hands: it needs --xr");
  }
#ifdef ULNA_HAVE_VIEWER
  std::unique_ptr<LiveView> view;
  if (!o.serve.empty()) {
    if (!sim) throw std::invalid_argument("the live viewer (--serve) needs the simulated robot");
    view = std::make_unique<LiveView>(o, ctx, *sim, setup.joints[0][kElbow], xr.get());
  }
#else
  if (xr) throw std::invalid_argument("--xr needs the viewer (this build has none)");
#endif
  // the demonstration episode: the cycle hands each row to its writer thread
  std::unique_ptr<EpisodeRecorder> episode;
  std::array<TrackerSample, 2> last_tracker{};
  std::array<GloveSample, 2> last_glove{};
  std::array<bool, 2> have_tracker{false, false}, have_glove{false, false};
  std::vector<double> effort(tau.size(), 0.0);  // the torques acting while a cycle runs (the previous command)
  if (!o.episode.path.empty()) {
    if (!sim) throw std::invalid_argument("an episode (--record-episode) needs the simulated robot");
    EpisodeOptions eo = o.episode;
    eo.block_when_full = o.headless;
    EpisodeMeta meta;
    meta.source = o.session_path.empty() ? o.scenario : o.session_path;
    meta.is_session = !o.session_path.empty();
    if (!o.operator_path.empty()) meta.operator_json = io::read_json_file(o.operator_path, "operator calibration").dump();
    meta.control_json = json{{"period_s", o.control.period},
                             {"gains", o.control.torque.gains == control::Gains::kScheduled ? "scheduled" : "fixed"},
                             {"avoidance", o.control.avoidance.enabled},
                             {"retarget", o.retarget},
                             {"start_pose", o.start_pose}}.dump();
    episode = std::make_unique<EpisodeRecorder>(eo, sim->model(), ctx, o.control.period, meta);
  }
  std::unique_ptr<LoopPriority> priority;
  if (!o.headless) priority = std::make_unique<LoopPriority>();  // real time: the loop first
  const auto wall0 = Clock::now();
  int progress_step = 0;
  // how the run ends (docs/teleoperation.md, "How a run ends"): its input done, a stop request,
  // or an error in the loop, after which the robot holds where it is and the report is still made
  RunEnd end;
  try {
    for (long k = 0; k < cycles; ++k) {
      if (o.stop && o.stop->requested()) {  // a stop request: the run ends here, as at its end
        end.how = RunEnd::kInterrupted;
        if (o.progress) say_stopped(*o.stop, robot.time());
        break;
      }
      if (robot.faulted_and_released()) {  // a real robot's fault, the arms handed back: nothing left to command
        end.how = RunEnd::kFault;
        break;
      }
      if (xr && xr->end_requested()) {  // the headset's operator ended the session (docs/xr.md)
        end.how = RunEnd::kOperatorEnded;
        if (o.progress) std::fprintf(stderr, "ulna run: the operator ended the session at t = %.2f s\n", robot.time());
        break;
      }
      const double t = robot.time();
      // the operator unit: every sample due by now, into its slot (the latest one wins); a
      // viewer's pause or e-stop stops the stream (hold, then the safe stop after 0.5 s)
      bool hold_input = false;
#ifdef ULNA_HAVE_VIEWER
      hold_input = view && view->holds_input();
#endif
      if (!hold_input) {
        player.due(t, [&](const OperatorEvent& e) {
          if (e.type == OperatorEvent::Type::kTracker) {
            slots.tracker[e.side].write(e.tracker);
            metrics.operator_sample(e.side, e.tracker);
            last_tracker[e.side] = e.tracker;
            have_tracker[e.side] = true;
          } else if (e.type == OperatorEvent::Type::kGlove) {
            slots.glove[e.side].write(e.glove);
            last_glove[e.side] = e.glove;
            have_glove[e.side] = true;
          }
          if (record.is_open()) record << io::event_line(e) << '\n';
        });
      }
      // the headset's samples (stamped now: received by the run at t)
      xr_stamped = {false, false};
      if (xr && !hold_input) {
        xr->due(
            t,
            [&](int side, const TrackerSample& s, std::chrono::steady_clock::time_point received, double t_page) {
              slots.tracker[side].write(s);
              if (record.is_open()) record_xr(record, side, &s, nullptr);
              metrics.operator_sample(side, s);
              last_tracker[side] = s;
              have_tracker[side] = true;
              if (xr_stamped[side]) ++xr_superseded;
              xr_stamps[side] = {received, t_page};
              xr_stamped[side] = true;
            },
            [&](int side, const GloveSample& g) {
              slots.glove[side].write(g);
              if (record.is_open()) record_xr(record, side, nullptr, &g);
              last_glove[side] = g;
              have_glove[side] = true;
              xr_glove_t[side] = t;
            },
            [&](const HeadSample& h) { slots.head.write(h); },
            [&](int side, std::string_view pose, const std::array<double, hand::kHumanJoints>& raw) {
              if (!hand_poses_out.is_open()) return;
              char buf[64];
              std::snprintf(buf, sizeof buf, "{\"t\": %.4f, \"side\": \"%s\", \"pose\": \"", t, side == 0 ? "right" : "left");
              hand_poses_out << buf << pose << "\", \"glove_raw\": [";
              for (std::size_t i = 0; i < raw.size(); ++i) {
                std::snprintf(buf, sizeof buf, "%s%.6f", i ? ", " : "", raw[i]);
                hand_poses_out << buf;
              }
              hand_poses_out << "]}\n";
              ++hand_poses_written;
            });
      }
      if (o.interlock_at >= 0) ctl.set_interlock(t >= o.interlock_at - 1e-9 && t < o.interlock_at + o.interlock_for - 1e-9);
      if (episode) {
        episode->wait_for_room();  // headless: the simulation waits for the episode's writer (not timed)
        std::copy(tau.begin(), tau.end(), effort.begin());
      }
      const auto c0 = Clock::now();
      ctl.step(t, robot.joint_positions(), robot.joint_velocities(), robot.touch(), slots, tau);
      if (episode) {  // inside the cycle's timing: the hand-off is the cycle's cost
        CycleRecord rec = CycleRecord::of(robot, sim->data(), effort, tau, ctl);
        for (int s = 0; s < 2; ++s) {
          rec.tracker[s] = have_tracker[s] ? &last_tracker[s] : nullptr;
          rec.glove[s] = have_glove[s] ? &last_glove[s] : nullptr;
        }
        episode->on_cycle(rec);
      }
      const double cycle_us = std::chrono::duration<double, std::micro>(Clock::now() - c0).count();
      if (xr_stamped[0] || xr_stamped[1]) {
        // XR input to joint command, for every sample this cycle took: the page's clock (epoch
        // seconds; the same machine's clock on loopback) to now, when this cycle's commands exist;
        // and the server's share alone
        const auto now_steady = std::chrono::steady_clock::now();
        const double now_epoch = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
        for (std::size_t i = 0; i < 2; ++i) {
          if (!xr_stamped[i]) continue;
          const double ms = 1e3 * (now_epoch - xr_stamps[i].t_page);
          if (!is_xr_latency_ms(ms)) {  // a page clock that is not this machine's: no latency value
            ++xr_unmeasured;
            continue;
          }
          xr_last_ms = ms;
          xr_input_to_command.add(xr_last_ms);
          xr_receipt_to_command.add(std::chrono::duration<double, std::milli>(now_steady - xr_stamps[i].received).count());
        }
#ifdef ULNA_HAVE_VIEWER
        if (view) view->xr_latency_ms = xr_last_ms;
#endif
      }
      stops.add(t, ctl.interlock(), t, ctl.commands(), robot.joint_velocities(), tau);
      if (motors) {  // the robot's motors close their own PD loop: gains and feed-forward
        ctl.motor_commands(robot.joint_positions(), robot.joint_velocities(), tau, motor_kp, motor_kd, motor_ff);
        robot.command_motors(MotorCommands{ctl.commands(), ctl.command_velocities(), motor_kp, motor_kd, motor_ff});
      } else {
        robot.command_torques(tau);
      }
      robot.step();

      // --- measurements (outside the cycle's timing) ---
      metrics.add({robot.time(), robot.joint_positions(), robot.self_contacts() > 0 ? 1 : 0, robot.table_contacts() > 0 ? 1 : 0,
                   cycle_us},
                  ctl);
      objects.add(robot, o.control.period);
      if (xr && sim && k % 100 == 0) {
        for (int s = 0; s < 2; ++s) {
          if (xr_glove_t[s] >= 0 && t - xr_glove_t[s] < 0.1 && xr_hands.size() < xr_hands.capacity()) {
            std::array<double, 2 + 2 * kHandJoints> row;
            row[0] = robot.time();
            row[1] = s;
            const auto q = robot.joint_positions();
            for (int h = 0; h < kHandJoints; ++h) {
              const int j = setup.joints[s][kArmDof + 1 + h];
              row[2 + h] = last_glove[s].hand[static_cast<std::size_t>(h)];
              row[2 + kHandJoints + h] = j >= 0 && j < static_cast<int>(q.size()) ? q[static_cast<std::size_t>(j)] : std::nan("");
            }
            xr_hands.push_back(row);
          }
          const int elbow_joint = ctx.arm_models[s].joint_ids[kElbow];
          if (elbow_joint < 0 || ctl.mode(s) != control::SideMode::kTracking || !ctl.has_tracker(s)) continue;
          const Pose& X = ctl.tracker_pose(s);
          const Eigen::Vector3d target = ctx.arm_models[s].p_BS_B + X.p + ctx.arms[s].forearm * X.R.col(2);
          const Eigen::Vector3d actual = Eigen::Map<const Eigen::Vector3d>(sim->data()->xanchor + 3 * elbow_joint);
          xr_elbow_sq[s] += (target - actual).squaredNorm();
          ++xr_elbow_n[s];
          if (xr_elbows.size() < xr_elbows.capacity()) {
            xr_elbows.push_back({robot.time(), static_cast<double>(s), target.x(), target.y(), target.z(), actual.x(), actual.y(), actual.z()});
          }
        }
      }
      if (record.is_open() && k % 10 == 0) record_feedback(record, robot.time(), ctl);  // force feedback at 100 Hz
#ifdef ULNA_HAVE_VIEWER
      // 40 Hz of the run's time; 10 Hz for a second after a missed deadline (the stream gives way)
      if (view && k % (k - last_miss < 1000 ? 100 : 25) == 0) {
        view->publish(ctl, metrics.actual(), cycle_us, o.headless ? -1 : deadline_misses, k + 1);
      }
#endif
      if (observer) observer(CycleView{robot.time(), ctl, robot});
      if (!o.headless) {
        const auto deadline = wall0 + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>((k + 1) * o.control.period));
        if (Clock::now() > deadline) {
          ++deadline_misses;
          last_miss = k;
        } else {
          std::this_thread::sleep_until(deadline);
        }
      }
      if (o.progress && cycles >= 2000 && static_cast<int>(100 * (k + 1) / cycles) / 20 > progress_step) {
        progress_step = static_cast<int>(100 * (k + 1) / cycles) / 20;
        std::fprintf(stderr, "  %3d%%  t = %5.2f s  modes %s/%s  self contacts %ld\n", 20 * progress_step, robot.time(),
                     to_string(ctl.mode(0)), to_string(ctl.mode(1)), metrics.self_contact_steps());
      }
    }
  } catch (const std::exception& e) {
    end.how = RunEnd::kError;
    end.error = e.what();
    robot.command_positions(robot.joint_positions());
  }
  const double wall = std::chrono::duration<double>(Clock::now() - wall0).count();
  // a file that could not be written is the run's error; the report is still made
  if (record.is_open()) close_output(record, o.record_path, end);  // complete on disk before the viewer serves on (which may last hours)
  if (hand_poses_out.is_open()) close_output(hand_poses_out, o.xr_record_hands, end);
  const std::string priority_got = priority ? priority->got() : "";
  priority.reset();
  json report{{"scenario", o.xr ? std::string("xr") : o.session_path.empty() ? o.scenario : o.session_path},
               {"model", ctx.model_path},
               {"mode", o.headless ? "headless" : "realtime"},
               {"wall_s", wall}};
  report.update(metrics.report(ctl));
  add_input_counts(report, session);
  if (!o.headless) {
    report["deadline_misses"] = deadline_misses;
    report["loop_priority"] = priority_got;
  }
  if (stops.episodes() > 0) report["interlock_stops"] = stops.report("after_interlock_ms");
  if (xr) {
    auto latency = [](const LogHistogram& h) {
      return h.count() == 0 ? json(nullptr) : json{{"median", h.quantile(0.5)}, {"p99", h.quantile(0.99)}, {"max", h.max()}, {"samples", h.count()}};
    };
    json cal = nullptr;
    if (xr->calibrated()) {
      const op::OperatorModel m = xr->model();
      cal = json::array();
      for (const auto& a : m.arms) cal.push_back({{"p_CS", {a.p_CS.x(), a.p_CS.y(), a.p_CS.z()}}, {"upper_arm", a.upper_arm}, {"forearm", a.forearm()}});
    }
    report["xr"] = {{"frames", xr->frames()},
                    {"head_frames", xr->head_frames()},
                    {"rejected", xr->rejected()},
                    {"t_not_advancing", xr->not_advancing()},
                    {"dropped", xr->dropped()},
                    {"read_only_messages", xr->read_only_messages()},
                    {"other_sessions", xr->other_sessions()},
                    {"calibrations", xr->calibrations()},
                    {"calibration_refusals", xr->calibration_refusals()},
                    {"takeovers", xr->takeovers()},
                    {"releases", xr->releases()},
                    {"stops", xr->stops()},
                    {"clutch_presses", xr->clutch_presses()},
                    {"calibration", cal},
                    {"last_error", xr->last_error()},
                    {"input_to_command_ms", latency(xr_input_to_command)},
                    {"elbows", [&] {
                       json e = json::object();
                       for (int s = 0; s < 2; ++s) {
                         json rows = json::array();
                         for (const auto& r : xr_elbows) {
                           if (static_cast<int>(r[1]) == s) rows.push_back({r[0], {r[2], r[3], r[4]}, {r[5], r[6], r[7]}});
                         }
                         e[s == 0 ? "right" : "left"] = {
                             {"rms_m", xr_elbow_n[s] ? json(std::sqrt(xr_elbow_sq[s] / static_cast<double>(xr_elbow_n[s]))) : json(nullptr)},
                             {"samples", xr_elbow_n[s]},
                             {"t_target_actual", rows}};
                       }
                       return e;
                     }()},
                    {"receipt_to_command_ms", latency(xr_receipt_to_command)},
                    {"hand_poses", o.xr_record_hands.empty() ? json(nullptr)
                                                             : json{{"path", o.xr_record_hands},
                                                                    {"samples", hand_poses_written},
                                                                    {"unknown_poses", xr->hand_pose_unknown()}}},
                    {"latency_unmeasured", xr_unmeasured},
                    {"samples_superseded", xr_superseded},
                    {"hands", [&] {
                       json e{{"layout", xr->glove_layout().name},
                              {"estimate", o.xr_operator.hand_estimate == io::HandForearm::kShoulderConstrained ? "shoulder-constrained" : "straight-wrist"}};
                       const auto& human = hand::human_joint_names();  // wrist pitch, wrist yaw, then the 20 hand slots
                       e["slots"] = std::vector<std::string>(human.begin() + 2, human.end());
                       for (int s = 0; s < 2; ++s) {
                         json rows = json::array();
                         for (const auto& r : xr_hands) {
                           if (static_cast<int>(r[1]) != s) continue;
                           json row = json::array({r[0], json::array(), json::array()});
                           for (int h = 0; h < kHandJoints; ++h) {
                             row[1].push_back(r[2 + h]);
                             const double a = r[2 + kHandJoints + h];
                             row[2].push_back(std::isfinite(a) ? json(a) : json(nullptr));
                           }
                           rows.push_back(row);
                         }
                         e[s == 0 ? "right" : "left"] = {{"frames", xr->hand_frames(s)}, {"arm_samples", xr->hand_arm_samples(s)},
                                                          {"t_target_actual", rows}};
                       }
                       return e;
                     }()}};
  }
  objects.report(report);
  if (episode) close_episode(*episode, o.episode.path, report, end, o.stop);  // complete on disk, with the report, before the viewer serves on
  write_run_end(report, end, o.stop);
#ifdef ULNA_HAVE_VIEWER
  if (view) {
    view->finish(report);
    if (o.on_finished) o.on_finished(report);
    view.reset();
  }
#endif
  return report;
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

json run_on(const RunOptions& o, const sim::RobotContext& ctx, Robot& robot) {
  const Session session = robot_session(o, ctx);
  const bool measures_contacts = robot.self_contacts() >= 0;
  json report = run_loop(o, ctx, robot, session);
  if (!measures_contacts) {
    report["self_contacts"] = nullptr;  // unknown here, not 0: the robot does not measure its contacts
    report["table_contacts"] = nullptr;
  }
  return report;
}

json run(const RunOptions& o, const std::function<void(const CycleView&)>& observer) {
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
