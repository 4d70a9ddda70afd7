// ulna run's wiring: the run's options made into the loop core's source and taps
// (src/teleop/loop.hpp), in the order they see each cycle, then the loop and its report.
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "io/glove_json.hpp"
#include "io/json_input.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"
#include "teleop/loop.hpp"
#include "teleop/sources.hpp"
#include "taps/episode_tap.hpp"
#include "taps/metrics_tap.hpp"
#include "taps/progress.hpp"
#include "taps/session_recorder.hpp"
#include "taps/xr_elbows.hpp"
#include "taps/xr_hand_poses.hpp"
#include "taps/xr_hands.hpp"
#include "taps/xr_latency.hpp"
#include "teleop/teleop.hpp"
#include "teleop/xr_source.hpp"
#ifdef ULNA_HAVE_VIEWER
#include "taps/live_view.hpp"
#endif

namespace ulna::teleop {
namespace {

using nlohmann::json;

/// The caller's observer (`run(options, observer)`), after every other tap but the progress.
class ObserverTap final : public Tap {
 public:
  explicit ObserverTap(const std::function<void(const CycleView&)>& f) : f_(f) {}
  void on_cycle(const CycleView& v) override { f_(v); }

 private:
  const std::function<void(const CycleView&)>& f_;
};

/// The headset as the operator (--xr): its control session's samples; a tracked hand is a glove
/// of the "webxr-hand" layout (a --glove-config of it: calibrated), onto the robot's hand.
std::unique_ptr<XrSource> make_xr_source(const RunOptions& o, const sim::RobotContext& ctx) {
  if (o.serve.empty() || !o.allow_control) {
    throw std::invalid_argument(
        "the headset as the operator (--xr) needs --serve and --allow-control (its page "
        "sends on a control session, with the token)");
  }
  hand::GloveLayout layout = hand::builtin_layout("webxr-hand");
  hand::RobotHandMap robot_hand = ctx.hand_map ? *ctx.hand_map : hand::ulna_hand_map();
  if (!o.glove_config.empty()) {
    io::GloveConfig c = io::read_glove_config(o.glove_config);
    if (c.layout.name != "webxr-hand") {
      throw std::invalid_argument(
          "--glove " + o.glove_config + " is a " + c.layout.name +
          " glove's; the headset's hands need a webxr-hand configuration (ulna glove calibrate --layout webxr-hand)");
    }
    layout = std::move(c.layout);
    if (c.robot_given) robot_hand = std::move(c.robot);
  }
  return std::make_unique<XrSource>(o.xr_operator, ctx.arms, hand::GloveMapper(std::move(layout), std::move(robot_hand)));
}

/// The cycles a run lasts (checked: a duration, --loop with one). A session file without
/// --duration runs until its last samples (at its end: the duration is their time) are taken:
/// the cycle at or after that time is the last.
long run_cycle_count(const RunOptions& o, const Session& session) {
  if (o.loop && !(o.duration > 0)) throw std::invalid_argument("--loop needs --duration (how long to repeat the session)");
  const double duration = o.duration > 0 ? o.duration : session.duration;
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw std::invalid_argument("nothing to run: the session lasts 0 s (give --duration, or a session with samples after t = 0)");
  }
  if (!o.loop && !o.session_path.empty() && duration > session.duration + o.control.mode.stale_stop) {
    std::fprintf(stderr, "ulna run: --duration %.2f s is past the session's end (%.2f s): the arms hold, then stop safely\n",
                 duration, session.duration);
  }
  return o.duration > 0 || o.session_path.empty() ? std::lround(duration / o.control.period)
                                                  : static_cast<long>(std::ceil(duration / o.control.period - 1e-9)) + 1;
}

/// The episode's root attributes for this run (docs/episodes.md).
EpisodeMeta episode_meta(const RunOptions& o) {
  EpisodeMeta meta;
  meta.source = o.session_path.empty() ? o.scenario : o.session_path;
  meta.is_session = !o.session_path.empty();
  if (!o.operator_path.empty()) meta.operator_json = io::read_json_file(o.operator_path, "operator calibration").dump();
  meta.control_json = json{
      {"period_s", o.control.period},
      {"gains", o.control.torque.gains == control::Gains::kScheduled ? "scheduled" : "fixed"},
      {"avoidance", o.control.avoidance.enabled},
      {"retarget", o.retarget},
      {"start_pose",
       o.start_pose}}.dump();
  return meta;
}

/// A run's source and taps, made in the order their checks and files come, listed in the
/// order they see each cycle (a tap that reads another's comes after it).
struct Wiring {
  std::unique_ptr<XrSource> xr;
  std::unique_ptr<SampleSource> source;
  std::unique_ptr<MetricsTap> metrics;
  std::unique_ptr<SessionRecorderTap> record;
  std::unique_ptr<XrLatencyTap> latency;
  std::unique_ptr<XrElbowsTap> elbows;
  std::unique_ptr<XrHandsTap> hands;
  std::unique_ptr<XrHandPosesTap> hand_poses;
  std::unique_ptr<Tap> view, episode, observer, progress;

  std::vector<Tap*> taps() const {
    std::vector<Tap*> t;
    for (Tap* tap : std::initializer_list<Tap*>{metrics.get(), latency.get(), elbows.get(), hands.get(), record.get(),
                                                hand_poses.get(), episode.get(), view.get(), observer.get(), progress.get()}) {
      if (tap) t.push_back(tap);
    }
    return t;
  }
};

/// The headset's source and meters (--xr, --record-hands).
void wire_xr(Wiring& w, const RunOptions& o, const sim::RobotContext& ctx, const control::ControlSetup& setup,
             sim::SimRobot* sim) {
  if (!o.xr) {
    if (!o.xr_record_hands.empty())
      throw std::invalid_argument("--record-hands records a headset's tracked hands: it needs --xr");
    return;
  }
  w.xr = make_xr_source(o, ctx);
  w.latency = std::make_unique<XrLatencyTap>();
  if (sim) w.elbows = std::make_unique<XrElbowsTap>(ctx, *sim);
  if (sim) {
    w.hands = std::make_unique<XrHandsTap>(
        *w.xr, setup,
        o.xr_operator.hand_estimate == io::HandForearm::kShoulderConstrained ? "shoulder-constrained" : "straight-wrist");
  }
  w.hand_poses = std::make_unique<XrHandPosesTap>(*w.xr, o.xr_record_hands, o.headless);
  if (!o.xr_record_hands.empty()) w.xr->record_hand_poses(true);
}

/// The live viewer (--serve) and the episode (--record-episode): both need the simulated robot.
void wire_sim_taps(Wiring& w, const RunOptions& o, const sim::RobotContext& ctx, const control::ControlSetup& setup,
                   sim::SimRobot* sim) {
#ifdef ULNA_HAVE_VIEWER
  if (!o.serve.empty()) {
    if (!sim) throw std::invalid_argument("the live viewer (--serve) needs the simulated robot");
    w.view = std::make_unique<LiveViewTap>(o, ctx, *sim, setup.joints[0][kElbow], *w.metrics, w.xr.get(), w.latency.get());
  }
#else
  (void)setup;
  if (w.xr) throw std::invalid_argument("--xr needs the viewer (this build has none)");
#endif
  if (!o.episode.path.empty()) {
    if (!sim) throw std::invalid_argument("an episode (--record-episode) needs the simulated robot");
    EpisodeOptions eo = o.episode;
    eo.block_when_full = o.headless;
    w.episode = std::make_unique<EpisodeTap>(eo, *sim, ctx, o.control.period, episode_meta(o), o.stop);
  }
}

}  // namespace

RunReport run_loop(const RunOptions& o, const sim::RobotContext& ctx, Robot& robot, const Session& session,
                   const std::function<void(const CycleView&)>& observer, sim::SimRobot* sim) {
  LoopConfig c;
  c.cycles = run_cycle_count(o, session);
  c.period = o.control.period;
  c.headless = o.headless;
  c.progress = o.progress;
  c.interlock_at = o.interlock_at;
  c.interlock_for = o.interlock_for;
  c.stop = o.stop;
  const control::ControlSetup setup = ctx.control_setup();
  if (!setup.neck.problem.empty()) std::fprintf(stderr, "ulna run: the neck is not driven: %s\n", setup.neck.problem.c_str());
  control::Controller ctl(o.control, setup);
  ctl.reset(robot.joint_positions(), robot.time());  // engaged where the robot is
  Wiring w;
  if (!o.record_path.empty()) w.record = std::make_unique<SessionRecorderTap>(o.record_path, o.headless);
  w.metrics =
      std::make_unique<MetricsTap>(ctx.geometry, ctx.config0, setup, o.series_points, o.control.period, robot, ctl, session);
  wire_xr(w, o, ctx, setup, sim);
  wire_sim_taps(w, o, ctx, setup, sim);
  if (observer) w.observer = std::make_unique<ObserverTap>(observer);
  if (o.progress) w.progress = std::make_unique<ProgressTap>(*w.metrics);
  if (w.xr) {
    w.source = std::make_unique<HeadsetSource>(*w.xr);
  } else {
    w.source = std::make_unique<SessionSource>(session, o.loop);
  }
  const std::vector<Tap*> taps = w.taps();
  LoopResult r = run_cycles(c, robot, ctl, *w.source, taps);
  RunReport head;
  head.scenario = o.xr ? std::string("xr") : o.session_path.empty() ? o.scenario : o.session_path;
  head.model = ctx.model_path;
  return finish_report(std::move(head), r, c, *w.source, taps);
}

}  // namespace ulna::teleop
