// ulna run: the teleoperation loop end to end, in one process — operator samples (a
// scenario or a session file) -> the control cycle -> the simulated robot — with a report.
#pragma once

#include <functional>
#include <string>

#include "ulna/control/controller.hpp"
#include "ulna/hand/glove.hpp"
#include "ulna/robot.hpp"
#include "ulna/scenarios.hpp"
#include "ulna/stop_request.hpp"
#include "io/xr_input.hpp"
#include "teleop/run_report.hpp"
#include "teleop/episode_options.hpp"
#include "teleop/loop.hpp"

namespace ulna::sim {
struct RobotContext;
class SimRobot;
}  // namespace ulna::sim

namespace ulna::teleop {

struct RunOptions {
  std::string model;               ///< MJCF scene; empty = the default scene
  std::string scenario = "reach";  ///< a named scenario, unless session_path is set
  std::string session_path;        ///< a session file (docs/formats.md)
  bool headless = true;            ///< simulated time as fast as possible; else paced in real time
  double duration = -1.0;          ///< [s]; < 0: the session's duration
  /// The session starts again when it ends (its time stamps shifted on), until `duration`:
  /// for demos and soak tests. Needs a duration.
  bool loop = false;
  /// The report's time series: at most this many points (a longer run merges neighbours and
  /// doubles the window), so that a run of hours keeps bounded memory.
  std::size_t series_points = 30000;
  control::ControlConfig control;
  ScenarioOptions scenario_options;
  std::string record_path;                                 ///< write every sample received, as a session file
  bool progress = false;                                   ///< progress lines on stderr
  std::string start_pose = "ready";                        ///< the robot's pose before engaging
  std::string glove_config;                                ///< maps raw glove values in the session (ulna glove calibrate)
  std::string operator_path;                               ///< operator calibration: retargets world-frame tracker samples
  std::string retarget = "posture";                        ///< posture or position
  double retarget_scale = 0.0;                             ///< position mode; 0 = the arm-length ratio
  std::string serve;                                       ///< "ADDR:PORT" for the live viewer; empty = none
  bool allow_control = false;                              ///< the viewer may pause and e-stop (with the printed token)
  bool tls = false;                                        ///< the viewer over HTTPS/WSS (needed off the loopback; docs/xr.md)
  std::string tls_cert, tls_key;                           ///< its certificate and key (PEM); empty: a self-signed pair
  std::function<void(const std::string& url)> on_serving;  ///< called once the viewer listens
  /// With the live viewer: called with the report once the run is done, while the viewer still
  /// serves (its page shows the run finished, with the report's summary); the run returns when
  /// this returns (`ulna run --serve` waits for Ctrl-C here). Without the viewer: not called.
  std::function<void(const RunReport& report)> on_finished;
  /// Engage the controller's interlock at this time for interlock_for [s], as the control node
  /// does when it loses the geometry node (< 0: never); the report's interlock_stops measure it.
  double interlock_at = -1.0;
  double interlock_for = 0.5;
  /// Record the run as a demonstration episode (HDF5, docs/episodes.md): episode.path set.
  /// Headless runs wait for the episode's writer (nothing dropped); real-time ones drop and count.
  EpisodeOptions episode;
  /// The operator is a headset on the viewer (docs/xr.md): no scripted session; the /xr page,
  /// on a control session (serve and allow_control needed), sends the controllers' and the
  /// headset's poses; a duration is needed.
  bool xr = false;
  io::XrOperatorOptions xr_operator;
  /// With xr: the page prompts the glove calibration poses and every tracked hand in a pose's
  /// hold is written here as `ulna glove calibrate` reads it ({"t", "side", "pose", "glove_raw"}).
  std::string xr_record_hands;
  /// The live viewer's stereo stream, each eye [px]; 0: 640 x 480, or 480 x 360 with xr (the
  /// headset's frames are then younger on a machine that renders in software: docs/xr.md).
  int stream_width = 0, stream_height = 0;
  /// Polled every cycle (null: none): once requested, the run ends there as at its end (the
  /// controller's last command held; the report and episode written, `ended: interrupted`).
  /// `ulna run` points it at the stop its SIGINT/SIGTERM handlers request (docs/teleoperation.md).
  const StopRequest* stop = nullptr;
};

/// Runs one session on the simulated robot (the model's MuJoCo simulation), from the start
/// pose; returns the run report (keys in docs/teleoperation.md). Throws std::runtime_error /
/// std::invalid_argument on set-up errors (model, scenario, file).
RunReport run(const RunOptions& options, const std::function<void(const CycleView&)>& observer = {});

/// The teleoperation loop on any robot: engages from the robot's measured position, then each
/// control period delivers the operator samples due, runs the controller and commands the
/// robot's torques; `ctx` describes the robot (its joints must be the robot's, in its order).
/// The options made into the loop core's source and taps (src/teleop/loop.hpp), in
/// src/taps/run_taps.cpp; `observer` sees every cycle after the robot's step.
/// The live viewer (options.serve) needs `sim`, the simulated robot (the same object as
/// `robot`), for the scene and the stereo camera.
RunReport run_loop(const RunOptions& options, const sim::RobotContext& ctx, Robot& robot, const Session& session,
                   const std::function<void(const CycleView&)>& observer = {}, sim::SimRobot* sim = nullptr);

/// A run on a robot that is not simulated here (a real one, e.g. unitree::UnitreeRobot): the
/// session from the options (the grasp scenario fitted to the robot's hand), then run_loop,
/// engaged wherever the robot is. The report's self_contacts is null when the robot does not
/// measure them.
RunReport run_on(const RunOptions& options, const sim::RobotContext& ctx, Robot& robot);

/// The session a run would use (scenario or file), for `ulna record`; tracker samples in the
/// tracker's world frame are retargeted onto the robot arms with the operator calibration.
/// `robot_hand`: the robot's hand map when its hand is not ulna's (sim::RobotContext::hand_map):
/// the session's glove samples, in ulna's hand, are mapped onto it (docs/hands.md).
Session load_session(const RunOptions& options, const std::array<ArmParams, 2>& arms,
                     const hand::RobotHandMap* robot_hand = nullptr);

/// Retargets a session's world-frame tracker samples in place (the latest torso sample is the
/// chest reference); returns how many were dropped for want of a torso sample.
long retarget_session(Session& session, const std::string& operator_path, const std::string& mode, double scale,
                      const std::array<ArmParams, 2>& arms);

}  // namespace ulna::teleop
