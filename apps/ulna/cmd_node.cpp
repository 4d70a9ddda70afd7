// ulna node — processes on Fast DDS (docs/distributed.md): `node keygen` (the shared command
// key), `node robot` (the simulated robot behind a command gate, or behind Unitree's interface)
// and `node geometry` (the geometric simulator answering robot states); operator, control,
// recorder and viewer in node_teleop.cpp. The programs are in src/programs/; this parses.
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "dds/command_auth.hpp"
#include "node_common.hpp"
#include "programs/geometry_node.hpp"
#include "programs/robot_node.hpp"

namespace ulna::cli {

using programs::GeometryNodeOptions;
using programs::RobotNodeOptions;

void add_domain_option(CLI::App& cmd, int& domain) {
  cmd.add_option("--domain", domain, "DDS domain id (default $ULNA_DDS_DOMAIN or 0)")->check(CLI::Range(0, 232));
}

void register_node(CLI::App& app) {
  auto* node = app.add_subcommand("node", "run one part of ulna as a Fast DDS node (docs/distributed.md)");
  node->require_subcommand(1);

  static std::string key_out;
  auto* kg = node->add_subcommand("keygen", "write a fresh shared command key (32 random bytes, hex, mode 0600)");
  kg->add_option("file", key_out, "key file to write")->required();
  kg->callback([] {
    dds::generate_key(key_out);
    std::fprintf(stderr, "ulna node keygen: wrote %s\n", key_out.c_str());
  });

  static RobotNodeOptions ro;
  auto* r = node->add_subcommand("robot", "the simulated robot: signed commands in, robot state out");
  r->add_option("--key", ro.key, "shared command key file (ulna node keygen); required by the ulna protocol")
      ->check(CLI::ExistingFile);
  r->add_option("--protocol", ro.protocol,
                "ulna (signed torque commands, docs/distributed.md), unitree-hg (Unitree's rt/arm_sdk, rt/lowcmd and "
                "rt/lowstate, the G1 model by default) or unitree-go (the same over unitree_go, the H1 model; docs/unitree.md)")
      ->check(CLI::IsMember({"ulna", "unitree-hg", "unitree-go"}))
      ->capture_default_str();
  r->add_option("--model", ro.model, "MJCF scene (default: the bundled scene)");
  r->add_option("--duration", ro.duration, "simulated seconds, paced in real time; 0 = until Ctrl-C")->check(kNonNegative);
  r->add_option("--stale", ro.stale, "hold the measured position after this long without an accepted command [s]")
      ->check(kPositive);
  r->add_option("--torque-timeout", ro.torque_timeout,
                "hold the measured position after this long without an accepted torque command [s]")
      ->check(kPositive);
  r->add_option("--state-rate", ro.state_rate, "robot state messages per second [Hz]")->check(CLI::Range(1.0, 1000.0));
  r->add_option("--start-pose", ro.start_pose, "named pose the robot starts in: zero or ready")->check(pose_name());
  r->add_flag("--scene-state", ro.scene_state,
              "also publish the whole simulator state in each robot state (about 1 KB more at 1 kHz), from which "
              "ulna node recorder --record-episode renders its images");
  add_domain_option(*r, ro.domain);
  r->callback([] {
    if (ro.protocol == "unitree-hg" || ro.protocol == "unitree-go") {
      exit_code() = programs::run_unitree_robot_node(ro);
      return;
    }
    if (ro.key.empty()) throw CLI::RequiredError("--key (the ulna protocol's signed commands)");
    exit_code() = programs::run_robot_node(ro);
  });

  static GeometryNodeOptions go;
  auto* g = node->add_subcommand("geometry", "the geometric simulator: robot states in, mass properties and interference out");
  g->add_option("--model", go.model, "MJCF scene (default: the bundled scene)");
  g->add_option("--duration", go.duration, "wall seconds; 0 = until Ctrl-C")->check(kNonNegative);
  g->add_option(
       "--stop-distance", go.stop,
       "report interference at or below this distance [m] (0: touching; the controller's avoidance keeps 0.01 m on its commands)")
      ->check(kNonNegative);
  add_domain_option(*g, go.domain);
  g->callback([] { exit_code() = programs::run_geometry_node(go); });

  register_node_teleop(*node);
}

}  // namespace ulna::cli
