// ulna node operator | control | recorder | viewer — the teleoperation loop across processes
// (docs/distributed.md):
//
//   operator --tracker/glove--> control --signed JointCommand--> robot
//                                  ^  <------- RobotState ---------'  |
//                                  '---- GeometryResult <-- geometry <-'
//
// The programs are in src/programs/; this parses their options.
#include <string>

#include "commands.hpp"
#include "node_common.hpp"
#include "programs/control_node.hpp"
#include "programs/operator_node.hpp"
#include "programs/recorder_node.hpp"
#ifdef ULNA_HAVE_VIEWER
#include "programs/viewer_node.hpp"
#endif

namespace ulna::cli {

namespace {

void register_operator_node(CLI::App& node) {
  static programs::OperatorNodeOptions oo;
  auto* op = node.add_subcommand("operator", "the operator station: a scenario or session streamed in real time");
  op->add_option("--scenario", oo.run.scenario, "named scenario (ulna run --help lists them)")->check(scenario_name());
  op->add_option("--session", oo.run.session_path, "session file instead of a scenario")->check(CLI::ExistingFile);
  op->add_option("--operator", oo.run.operator_path, "operator calibration for world-frame tracker samples")
      ->check(CLI::ExistingFile);
  op->add_option("--retarget", oo.run.retarget, "posture or position")->check(CLI::IsMember({"posture", "position"}));
  op->add_option("--glove-config", oo.run.glove_config, "maps raw glove values in the session")->check(CLI::ExistingFile);
  op->add_option("--model", oo.run.model, "MJCF scene (default: the bundled scene)");
  op->add_option("--duration", oo.run.duration, "stream only this long [s]")->check(kDuration);
  op->add_option("--wait", oo.wait, "wait this long for the control node to engage [s]")->check(kPositive);
  op->add_option("--readers", oo.readers, "start streaming once this many nodes read the samples (2 with a recorder)")
      ->check(kPositive);
  add_domain_option(*op, oo.domain);
  op->callback([] { exit_code() = programs::run_operator_node(oo); });
}

void register_control_node(CLI::App& node) {
  static programs::ControlNodeOptions co;
  auto* c = node.add_subcommand("control", "the control device: operator samples and robot state in, signed torques out");
  c->add_option("--key", co.key, "shared command key file (ulna node keygen)")->required()->check(CLI::ExistingFile);
  c->add_option("--model", co.model, "MJCF scene (default: the bundled scene)");
  c->add_option("--report", co.report_path, "write the run report here (default: stdout)");
  c->add_option("--duration", co.duration, "robot seconds after engaging; 0 = until the operator's end event")
      ->check(kNonNegative);
  c->add_option("--geometry-timeout", co.geometry_timeout,
                "interlock after this long [s] of control cycles without a newer geometry result (counted in the robot states "
                "acted on, so stalls do not count)")
      ->check(kPositive)
      ->capture_default_str();
  c->add_option("--stop-within", co.stop_within,
                "keep each arm's speed to what the interlock stops within this long of losing the geometry node [s] "
                "(its deceleration from the mass properties and effort limits); 0 = no limit")
      ->check(kNonNegative)
      ->capture_default_str();
  c->add_option("--robot-timeout", co.robot_timeout, "alarm and stop commanding after this long without robot state [s]")
      ->check(kPositive);
  c->add_option("--wait", co.wait, "wait this long for the robot and geometry nodes at start-up [s]")->check(kPositive);
  c->add_flag("!--no-geometry", co.require_geometry, "run without a geometry node (no interlock; not safe)");
  c->add_flag("!--no-avoidance", co.control.avoidance.enabled, "disable interference avoidance");
  add_domain_option(*c, co.domain);
  c->callback([] { exit_code() = programs::run_control_node(co); });
}

void register_recorder_node(CLI::App& node) {
  static programs::RecorderNodeOptions rc;
  auto* r = node.add_subcommand("recorder", "records every topic: operator samples as a session file, the rest as JSON lines");
  r->add_option("session", rc.session_out, "session file to write (replays with ulna run --session)")->required();
  r->add_option("--log", rc.log_out, "also write robot state, commands, geometry, feedback and events here");
  r->add_option("--duration", rc.duration, "wall seconds; 0 = until the operator's end event or Ctrl-C")->check(kNonNegative);
  add_domain_option(*r, rc.domain);
  r->add_option("--record-episode", rc.episode.path,
                "also write the loop as a demonstration episode (HDF5, docs/episodes.md): states, commands, operator "
                "samples, the stereo pair rendered from the robot node's scene state");
  r->add_option("--model", rc.model, "with --record-episode: the robot's description (default: models/scene.xml)");
  r->add_option("--episode-rate", rc.episode.rate, "the episode's steps per second [Hz]")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e6));
  r->add_flag("!--no-episode-images", rc.episode.images, "an episode without the stereo pair");
  static std::string rc_image = "640x480";
  r->add_option("--episode-image", rc_image, "each camera's image in the episode, WIDTHxHEIGHT [px]")->capture_default_str();
  r->callback([] {
    parse_image_size(rc_image, rc.episode.image_width, rc.episode.image_height);
    check_episode_rate(rc.episode.rate, 0.001);  // the robot node's control period (docs/distributed.md)
    exit_code() = programs::run_recorder_node(rc);
  });
}

#ifdef ULNA_HAVE_VIEWER
void register_viewer_node(CLI::App& node) {
  static programs::ViewerNodeOptions vo;
  auto* v = node.add_subcommand("viewer", "the operator's view in a browser, from the robot state and the operator's samples");
  v->add_option("--model", vo.model, "MJCF scene (default: the bundled scene)");
  v->add_option("--serve", vo.serve, "ADDR:PORT to serve on (loopback by default)")->capture_default_str();
  v->add_option("--duration", vo.duration, "wall seconds; 0 = until Ctrl-C")->check(kNonNegative);
  add_domain_option(*v, vo.domain);
  v->callback([] { exit_code() = programs::run_viewer_node(vo); });
}
#endif

}  // namespace

void register_node_teleop(CLI::App& node) {
  register_operator_node(node);
  register_control_node(node);
  register_recorder_node(node);
#ifdef ULNA_HAVE_VIEWER
  register_viewer_node(node);
#endif
}

}  // namespace ulna::cli
