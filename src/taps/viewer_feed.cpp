#include "taps/viewer_feed.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include <unistd.h>

#include "sim/mujoco_model.hpp"
#include "sim/offscreen_renderer.hpp"
#include "viewer/qr_text.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;

/// The model's visible geoms for the viewer: body, type, size, pose in the body, colour.
json model_json(const mjModel* m) {
  json bodies = json::array(), geoms = json::array();
  for (int b = 0; b < m->nbody; ++b) bodies.push_back(mj_id2name(m, mjOBJ_BODY, b) ? mj_id2name(m, mjOBJ_BODY, b) : "world");
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_group[g] > 2) continue;
    const char* type = m->geom_type[g] == mjGEOM_BOX        ? "box"
                       : m->geom_type[g] == mjGEOM_SPHERE   ? "sphere"
                       : m->geom_type[g] == mjGEOM_CAPSULE  ? "capsule"
                       : m->geom_type[g] == mjGEOM_CYLINDER ? "cylinder"
                       : m->geom_type[g] == mjGEOM_PLANE    ? "plane"
                                                            : nullptr;
    if (!type) continue;
    const float* rgba = m->geom_matid[g] >= 0 ? m->mat_rgba + 4 * m->geom_matid[g] : m->geom_rgba + 4 * g;
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    geoms.push_back({{"name", name ? name : ""},
                     {"body", m->geom_bodyid[g]},
                     {"type", type},
                     {"size", {m->geom_size[3 * g], m->geom_size[3 * g + 1], m->geom_size[3 * g + 2]}},
                     {"pos", {m->geom_pos[3 * g], m->geom_pos[3 * g + 1], m->geom_pos[3 * g + 2]}},
                     {"quat", {m->geom_quat[4 * g], m->geom_quat[4 * g + 1], m->geom_quat[4 * g + 2], m->geom_quat[4 * g + 3]}},
                     {"rgba", {rgba[0], rgba[1], rgba[2], rgba[3]}}});
  }
  json cameras = json::array();  // the stereo pair's field of view, for the headset's per-eye view
  for (int c = 0; c < m->ncam; ++c) {
    const char* name = mj_id2name(m, mjOBJ_CAMERA, c);
    cameras.push_back({{"name", name ? name : ""}, {"fovy_deg", m->cam_fovy[c]}});
  }
  return json{{"bodies", bodies}, {"geoms", geoms}, {"cameras", cameras}};
}

/// The headset page's URL as a QR code on stderr (light on dark, forced where stderr is a
/// terminal), or why there is none.
void print_headset_qr(const char* who, const std::string& url) {
  if (!viewer::qr_available()) {
    std::fprintf(stderr, "%s: no QR code of the headset page: built without libqrencode (scripts/setup.sh)\n", who);
    return;
  }
  try {
    std::istringstream lines(viewer::qr_text(url));
    const bool tty = isatty(fileno(stderr)) != 0;
    std::fprintf(stderr, "%s: the headset page as a QR code (scan it with the headset):\n", who);
    for (std::string l; std::getline(lines, l);) std::fprintf(stderr, tty ? "\x1b[97;40m%s\x1b[0m\n" : "%s\n", l.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: no QR code of the headset page: %s\n", who, e.what());
  }
}

std::string web_dir() {
  if (const char* d = std::getenv("ULNA_WEB_DIR")) return d;
#ifdef ULNA_BUILD_WEB_DIR
  return ULNA_BUILD_WEB_DIR;
#else
  return "web";
#endif
}

}  // namespace

std::unique_ptr<viewer::ViewerServer> start_viewer(const std::string& serve, bool allow_control, const mjModel* m,
                                                   const char* who,
                                                   std::function<void(std::uint64_t, bool, std::string_view)> on_message,
                                                   const ServeTls& tls, std::function<void(std::uint64_t)> on_control_closed,
                                                   bool headset_qr) {
  viewer::ViewerServer::Options vo;
  const viewer::ListenAddress listen = viewer::parse_listen_address(serve, 8080);  // throws std::invalid_argument
  viewer::require_secure_address(listen.address, tls.on);
  vo.address = listen.address;
  vo.port = listen.port;
  if (tls.on) {
    const viewer::CertificateFiles c =
        viewer::ensure_certificate(viewer::default_certificate_dir(), listen.address, tls.cert, tls.key);
    vo.tls = true;
    vo.tls_cert = c.cert;
    vo.tls_key = c.key;
    std::fprintf(stderr,
                 "%s: TLS certificate %s%s, SHA-256 %s (a self-signed one: the browser warns once; compare this "
                 "fingerprint with the one it shows)\n",
                 who, c.cert.c_str(), c.created ? " (made now)" : "", c.sha256.c_str());
  }
  vo.web_dir = web_dir();
  vo.allow_control = allow_control;
  vo.on_client_message = std::move(on_message);
  vo.on_control_closed = std::move(on_control_closed);
  if (allow_control) vo.token = viewer::make_token();
  auto server = std::make_unique<viewer::ViewerServer>(vo, model_json(m).dump());
  server->start();
  // with the token, the desktop page's URL carries it as the headset page's does: the page shows
  // the headset page's URL as a QR code (docs/viewer.md, "The headset page's QR code")
  std::fprintf(stderr, "%s: viewer at %s%s%s\n", who, server->url().c_str(), allow_control ? "#token=" : "",
               allow_control ? vo.token.c_str() : "");
  if (allow_control) std::fprintf(stderr, "%s: headset page at %sxr#token=%s\n", who, server->url().c_str(), vo.token.c_str());
  if (allow_control && headset_qr) print_headset_qr(who, server->url() + "xr#token=" + vo.token);
  return server;
}

json viewer_state(const mjModel* m, const mjData* d, const sim::RobotContext& ctx, const geometry::GeometryData& g,
                  const ViewerState& v) {
  json ghosts = json::object();
  for (int s = 0; s < 2; ++s) {
    if (!v.trackers[s] || !v.trackers[s]->p.allFinite()) continue;
    const Pose& X = *v.trackers[s];  // in the shoulder frame: the base frame's tracker, and the elbow behind it
    const Eigen::Vector3d tr = ctx.arm_models[s].p_BS_B + X.p, el = tr + ctx.arms[s].forearm * X.R.col(2);
    ghosts[s == 0 ? "right" : "left"] = {{"tracker", {tr.x(), tr.y(), tr.z()}}, {"elbow", {el.x(), el.y(), el.z()}}};
  }
  json state = scene_json(m, d, ctx.geometry, g);
  state.update(json{{"t", v.t},
                    {"ghosts", ghosts},
                    {"avoidance", v.avoidance},
                    {"modes", v.modes},
                    {"cycle_us", v.cycle_us},
                    {"deadline_misses", v.deadline_misses},
                    {"cycles", v.cycles},
                    {"joint", {{"target", v.joint_target}, {"actual", v.joint_actual}}},
                    {"feedback", {{"right", v.feedback[0]}, {"left", v.feedback[1]}}}});
  return state;
}

json scene_json(const mjModel* m, const mjData* d, const geometry::GeometryModel& geo, const geometry::GeometryData& g) {
  json bodies = json::array(), pairs = json::array(), mins;
  for (int b = 0; b < m->nbody; ++b) {
    bodies.push_back({d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2], d->xquat[4 * b], d->xquat[4 * b + 1],
                      d->xquat[4 * b + 2], d->xquat[4 * b + 3]});
  }
  for (std::size_t i = 0; i < geo.pairs.size(); ++i) {
    const auto& pr = g.pairs[i];
    if (!pr.exact || pr.distance > 0.05) continue;
    pairs.push_back({{"a", geo.geoms[geo.pairs[i].a].name},
                     {"b", geo.geoms[geo.pairs[i].b].name},
                     {"distance", pr.distance},
                     {"p_a", {pr.p_a.x(), pr.p_a.y(), pr.p_a.z()}},
                     {"p_b", {pr.p_b.x(), pr.p_b.y(), pr.p_b.z()}}});
  }
  for (int c = 0; c < geometry::kCategories; ++c) {
    const double dv = g.min_distance[c];
    mins[std::string(geometry::to_string(static_cast<geometry::Category>(c)))] = std::isfinite(dv) ? json(dv) : json(nullptr);
  }
  return json{{"bodies", bodies}, {"pairs", pairs}, {"min", mins}};
}

StereoFeed::StereoFeed(const mjModel* m, viewer::ViewerServer& server, int width, int height)
    : m_(m), server_(server), width_(width), height_(height), qpos_(m->qpos0, m->qpos0 + m->nq) {
  setenv("LP_NUM_THREADS", "1", /*overwrite=*/0);
  thread_ = std::thread([this] {
    // the stereo stream gives way to the control loop: a frame no sooner than 50 ms after the
    // last one began, nor than twice the last one took (at most half of a core). Clients that take
    // what is pushed get every frame; when every client paces its frames (the headset page), a
    // frame is rendered only once one has asked for it, so that its age at display is the
    // render's and the network's, not a wait behind the stream's own pace (docs/viewer.md,
    // "Frame pacing"). Not a lower priority: the loop has its own where it can get one
    // (run_loop), and a niced renderer starves behind any other load (0.6 frames/s beside a
    // build, measured)
    try {
      sim::DataPtr rd(mj_makeData(m_));
      sim::OffscreenRenderer ren(m_, width_, height_);
      const int l = mj_name2id(m_, mjOBJ_CAMERA, "head_left"), r = mj_name2id(m_, mjOBJ_CAMERA, "head_right");
      Image pair;
      using Clock = std::chrono::steady_clock;
      Clock::time_point last_start{};
      Clock::duration last_took{};
      long requests_seen = server_.frame_requests();
      while (running_) {
        const long clients = server_.clients();
        if (clients == 0) {
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
          continue;
        }
        const auto now = Clock::now();
        const long requests = server_.frame_requests();
        const bool due = now >= last_start + std::max<Clock::duration>(std::chrono::milliseconds(50), 2 * last_took);
        const bool asked = requests != requests_seen;
        const bool push = clients > server_.pulling_clients();
        if (!due || (!asked && !push)) {
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
          continue;
        }
        requests_seen = requests;
        const auto t0 = Clock::now();
        {
          std::lock_guard<std::mutex> lock(mutex_);
          std::copy(qpos_.begin(), qpos_.end(), rd->qpos);
        }
        const double rendered = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
        mj_kinematics(m_, rd.get());
        mj_camlight(m_, rd.get());
        ren.render_pair(rd.get(), l, r, pair);
        auto jpeg = viewer::encode_jpeg(pair.rgb.data(), pair.width, pair.height, 75);
        // the render time in a JPEG comment (decoders skip it), and how long making it took: the
        // headset page shows the frame's age at display from it (docs/xr.md)
        const double made_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        server_.publish_frame(viewer::stamp_jpeg(std::move(jpeg), rendered, made_ms));
        last_start = t0;
        last_took = Clock::now() - t0;
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "ulna: stereo stream stopped: %s\n", e.what());
    }
  });
}

StereoFeed::~StereoFeed() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

void StereoFeed::post(const double* qpos) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::copy(qpos, qpos + m_->nq, qpos_.begin());
}

}  // namespace ulna::teleop
