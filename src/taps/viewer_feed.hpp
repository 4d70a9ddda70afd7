// ulna — what feeds the live viewer (src/viewer) from a MuJoCo model: the model's geoms, the
// scene's state (body poses, witness lines, per-category minima) and the stereo stream from
// the head cameras on its own render thread. Used by `ulna run --serve` and `ulna node viewer`.
#pragma once

#include <array>
#include <functional>
#include <string_view>
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <mujoco/mujoco.h>
#include <nlohmann/json.hpp>

#include "sim/robot_context.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/hand/force_feedback.hpp"
#include "viewer/viewer_server.hpp"

namespace ulna::teleop {

/// Starts a viewer on "ADDR[:PORT]" (viewer::parse_listen_address: port 8080 if none, 0 for any
/// free port) for model m; prints its URL (and the control token when allow_control) on stderr,
/// prefixed with `who`. Throws std::invalid_argument on a bad ADDR:PORT, std::runtime_error on
/// bind errors.
/// `on_message`: the page's text messages on /ws (ulna episode view: seek, play; the headset's
/// input), called on an I/O thread; `on_control_closed`: a control session (the token's) closed.
/// `tls`: HTTPS and WSS with the given certificate and key, or a self-signed pair made on first
/// use (viewer::ensure_certificate); without it an address off the loopback is refused
/// (viewer::require_secure_address).
/// `headset_qr` (ulna run --xr): with allow_control, the headset page's URL also as a QR code
/// (viewer::qr_text) for the headset to scan, on stderr after the URL (docs/xr.md).
struct ServeTls {
  bool on = false;
  std::string cert, key;  ///< both, or neither (self-signed)
};
std::unique_ptr<viewer::ViewerServer> start_viewer(
    const std::string& serve, bool allow_control, const mjModel* m, const char* who,
    std::function<void(std::uint64_t session, bool control, std::string_view text)> on_message = {}, const ServeTls& tls = {},
    std::function<void(std::uint64_t session)> on_control_closed = {}, bool headset_qr = false);

/// Body poses of d, witness lines of the pairs closer than 5 cm and the minimum distance per
/// category of g (the geometric model posed at d's configuration): the state message's
/// "bodies", "pairs" and "min".
nlohmann::json scene_json(const mjModel* m, const mjData* d, const geometry::GeometryModel& geo, const geometry::GeometryData& g);

/// What a state message says beyond the scene: the run's time, the operator's trackers (as
/// ghosts, with the elbow the IK puts first), the avoidance scales, the modes by name, the
/// cycle time, one joint's target and measurement (the right elbow), the force feedback.
struct ViewerState {
  double t = 0.0;                               ///< [s]
  std::array<std::optional<Pose>, 2> trackers;  ///< each arm's tracker in its shoulder frame
  std::array<double, 2> avoidance{1.0, 1.0};
  std::array<std::string, 2> modes{"waiting", "waiting"};
  double cycle_us = 0.0;
  long deadline_misses = -1, cycles = 0;                         ///< so far (a real-time run; -1: not kept)
  double joint_target = 0.0, joint_actual = 0.0;                 ///< [rad]
  std::array<std::array<double, hand::kFingers>, 2> feedback{};  ///< [N]
};

/// The one state message of the live viewer (`ulna run --serve` and `ulna node viewer`):
/// scene_json of (m, d) and the robot's geometry g, with v's fields.
nlohmann::json viewer_state(const mjModel* m, const mjData* d, const sim::RobotContext& ctx, const geometry::GeometryData& g,
                            const ViewerState& v);

/// The stereo pair of the head cameras, rendered on its own thread from the latest posted
/// configuration (qpos), at most 20 frames/s and only while a client is connected, JPEG to the
/// server. llvmpipe gets one thread so that the control loop keeps its core.
class StereoFeed {
 public:
  /// Each eye `width` x `height` pixels (the stream is the pair side by side).
  StereoFeed(const mjModel* m, viewer::ViewerServer& server, int width = 640, int height = 480);
  ~StereoFeed();
  StereoFeed(const StereoFeed&) = delete;
  StereoFeed& operator=(const StereoFeed&) = delete;
  void post(const double* qpos);  ///< m->nq values

 private:
  const mjModel* m_;
  viewer::ViewerServer& server_;
  int width_, height_;
  std::mutex mutex_;
  std::vector<double> qpos_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

}  // namespace ulna::teleop
