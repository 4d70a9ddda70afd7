#include "replay/episode_view.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "episode/episode_file.hpp"
#include "episode/layout.hpp"
#include "sim/robot_context.hpp"
#include "taps/viewer_feed.hpp"
#include "viewer/viewer_server.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;
namespace L = episode::layout;

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop = true; }

/// What the page asks for: a step to show, playing or not (set on the server's I/O thread).
struct Control {
  std::atomic<long> seek{-1};
  std::atomic<int> play{-1};  ///< -1: no change, 0 pause, 1 play
};

/// {"seek": 12} or {"play": true}; anything else is ignored (the page is not trusted).
void on_message(Control& c, std::string_view text) {
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object()) return;
  if (const auto s = j.find("seek"); s != j.end() && s->is_number_integer()) c.seek = std::max<long>(0, s->get<long>());
  if (const auto p = j.find("play"); p != j.end() && p->is_boolean()) c.play = p->get<bool>() ? 1 : 0;
}

/// The whole episode's small datasets in memory (the images are read per step).
struct EpisodeData {
  std::vector<double> mq, qpos, action, ts, tracker, avoid, mode, feedback;
};

EpisodeData read_episode_data(const episode::EpisodeFile& ef, const EpisodeViewOptions& o, const mjModel* m) {
  EpisodeData e{ef.all(L::kMjQpos),      ef.all(L::kQpos),      ef.all(L::kAction), ef.all(L::kTimestamps),
                ef.all(L::kTrackerPose), ef.all(L::kAvoidance), ef.all(L::kMode),   ef.all(L::kFeedback)};
  if (e.mq.size() != ef.info().steps * static_cast<std::size_t>(m->nq)) {
    throw std::runtime_error(o.path + ": " + L::kMjQpos + " does not fit the model (nq = " + std::to_string(m->nq) + ")");
  }
  return e;
}

/// What the viewer shows of step i besides the robot: the trackers, each side's avoidance, mode
/// and feedback, the elbow's target and position (n joints; elbow: its index, -1 if none).
ViewerState step_view(const EpisodeData& e, std::size_t i, std::size_t n, int elbow) {
  static const char* kModes[] = {"waiting", "tracking", "holding", "safe_stop"};
  ViewerState v;
  v.t = e.ts[i];
  for (int s = 0; s < 2; ++s) {
    const double* p = &e.tracker[(i * 2 + s) * L::kPoseFields];
    if (std::isfinite(p[0])) {
      Pose X;
      X.p = Eigen::Vector3d(p[0], p[1], p[2]);
      X.R = Eigen::Quaterniond(p[3], p[4], p[5], p[6]).normalized().toRotationMatrix();
      v.trackers[s] = X;
    }
    v.avoidance[s] = e.avoid[i * 2 + s];
    const int md = static_cast<int>(e.mode[i * 2 + s]);
    v.modes[s] = md >= 0 && md < 4 ? kModes[md] : "?";
    for (int f = 0; f < hand::kFingers; ++f) v.feedback[s][f] = e.feedback[(i * 2 + s) * hand::kFingers + f];
  }
  if (elbow >= 0 && static_cast<std::size_t>(elbow) < n) {
    v.joint_target = e.action[i * n + elbow];
    v.joint_actual = e.qpos[i * n + elbow];
  }
  return v;
}

/// Step i's two camera images, side by side in one JPEG (left, right: buffers reused; pair too).
void publish_images(const episode::EpisodeFile& ef, std::size_t i, viewer::ViewerServer& server, std::vector<std::uint8_t>& left,
                    std::vector<std::uint8_t>& right, std::vector<std::uint8_t>& pair) {
  const episode::EpisodeInfo& I = ef.info();
  ef.image(false, i, left);
  ef.image(true, i, right);
  const int w = static_cast<int>(I.image_width), h = static_cast<int>(I.image_height);
  pair.resize(static_cast<std::size_t>(6) * w * h);
  const std::size_t row = static_cast<std::size_t>(3) * w;
  for (int r = 0; r < h; ++r) {
    std::copy_n(left.data() + r * row, row, pair.data() + 2 * r * row);
    std::copy_n(right.data() + r * row, row, pair.data() + (2 * r + 1) * row);
  }
  server.publish_frame(viewer::encode_jpeg(pair.data(), 2 * w, h, 80));
}

/// Ctrl-C and SIGTERM end the viewing (g_stop).
void catch_stop_signals() {
  g_stop = false;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

/// The step shown and whether it plays, as the page's requests change them.
struct Playhead {
  long shown = -1, step = 0;
  bool playing = true;

  /// The page's last seek (pauses) and play or pause (playing from the end starts again), of `steps`.
  void take_requests(Control& control, long steps) {
    if (const long s = control.seek.exchange(-1); s >= 0) {
      step = std::min<long>(s, steps - 1);
      playing = false;
    }
    if (const int p = control.play.exchange(-1); p >= 0) {
      playing = p == 1;
      if (playing && step >= steps - 1) step = 0;  // play again from the start
    }
  }

  /// On to the next step when playing; at the last, pause.
  void advance(long steps) {
    if (!playing) return;
    if (step + 1 < steps) {
      ++step;
    } else {
      playing = false;
      shown = -1;  // publish once more, marked paused
    }
  }
};

}  // namespace

void view_episode(const EpisodeViewOptions& o) {
  const episode::EpisodeFile ef(o.path);
  const episode::EpisodeInfo& I = ef.info();
  if (I.steps == 0) throw std::runtime_error(o.path + ": no steps to show");
  const std::string model = o.model.empty() ? I.robot_model : o.model;
  if (model.empty() || !std::filesystem::exists(model)) {
    throw std::runtime_error(o.path + ": the robot model '" + model + "' it was recorded with is not here: give it with --model");
  }
  const sim::RobotContext ctx = sim::load_robot(model);
  const mjModel* m = ctx.model.get();
  const std::size_t n = ctx.info.joints.size();
  if (I.joint_names.size() != n) throw std::runtime_error(o.path + ": its joints are not the model's");
  const EpisodeData e = read_episode_data(ef, o, m);
  const int elbow = ctx.control_setup().joints[0][kElbow];

  Control control;
  auto server = start_viewer(o.serve, false, m, "ulna episode view",
                             [&control](std::uint64_t, bool, std::string_view t) { on_message(control, t); });
  std::fprintf(stderr, "ulna episode view: %s, %llu steps (%.2f s); open %s — drag the bar to scrub, Ctrl-C to exit\n",
               o.path.c_str(), static_cast<unsigned long long>(I.steps), I.duration_s(), server->url().c_str());
  catch_stop_signals();

  sim::DataPtr d(mj_makeData(m));
  geometry::GeometryData g = geometry::make_data(ctx.geometry);
  std::vector<double> config(ctx.config0);
  std::vector<std::uint8_t> left, right, pair;
  Playhead ph;
  const long steps = static_cast<long>(I.steps);
  const auto t_start = std::chrono::steady_clock::now();
  auto next = t_start;
  const auto period =
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / I.rate_hz));
  while (!g_stop) {
    if (o.exit_after_s > 0 && std::chrono::steady_clock::now() - t_start > std::chrono::duration<double>(o.exit_after_s)) break;
    ph.take_requests(control, steps);
    if (ph.step != ph.shown || ph.shown < 0) {
      const std::size_t i = static_cast<std::size_t>(ph.step);
      std::copy_n(&e.mq[i * m->nq], m->nq, d->qpos);
      mj_kinematics(m, d.get());
      ctx.write_configuration(std::span<const double>(&e.qpos[i * n], n), config);
      geometry::forward_kinematics(ctx.geometry, g, config);
      geometry::check_interference(ctx.geometry, g, geometry::InterferenceOptions{0.0});
      json state = viewer_state(m, d.get(), ctx, g, step_view(e, i, n, elbow));
      state["episode"] = {{"step", ph.step},
                          {"steps", I.steps},
                          {"t", e.ts[i]},
                          {"t0", I.t0},
                          {"t1", I.t1},
                          {"playing", ph.playing},
                          {"path", std::filesystem::path(o.path).filename().string()},
                          {"complete", I.complete},
                          {"ended", I.ended}};
      server->publish_state(state.dump());
      if (I.images) publish_images(ef, i, *server, left, right, pair);
      ph.shown = ph.step;
    }
    next += ph.playing ? period : std::chrono::milliseconds(20);
    ph.advance(steps);
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // a slow machine shows fewer steps, not a backlog
    std::this_thread::sleep_until(next);
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  server->stop();
}

}  // namespace ulna::teleop
