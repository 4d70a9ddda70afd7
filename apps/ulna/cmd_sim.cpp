// `ulna sim`, `ulna snapshot`: the robot simulated in MuJoCo.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "io/joint_json.hpp"
#include "io/json_input.hpp"
#include "io/png.hpp"
#include "ulna/robot_poses.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::cli {
namespace {

using nlohmann::json;

/// --joints takes inline JSON ({"right_elbow": -1.0}) or a file holding it; --pose a name.
std::vector<double> start_pose(const sim::SimRobot& robot, const std::string& pose, const std::string& joints) {
  if (!joints.empty()) {
    json j;
    if (std::filesystem::is_regular_file(joints)) {
      j = io::read_json_file(joints, "--joints file");
    } else {
      std::string why;
      j = io::parse_json(joints, {}, why);
      if (j.is_discarded()) throw std::runtime_error("--joints: " + why + ": " + joints.substr(0, 200));
    }
    std::vector<double> q;
    const json& obj = j.is_object() && j.contains("joints") ? j["joints"] : j;
    if (auto e = io::parse_named_joints(obj, robot.info(), q); !e.empty()) throw std::runtime_error("--joints: " + e);
    return q;
  }
  // a named pose through the robot's context: arms that are not the seed's take it by their chains
  auto q = sim::load_robot(robot.model_path()).pose(pose);
  if (q.empty()) throw std::runtime_error("unknown pose \"" + pose + "\" (zero, ready)");
  return q;
}

struct SimOptions {
  std::string model;
  double duration = 5.0;
  std::string pose = "ready";
  std::string joints;
  bool realtime = false;
};

int run_sim(const SimOptions& o) {
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  sim::SimRobot robot(ro);
  const auto q0 = start_pose(robot, o.pose, o.joints);
  robot.set_joint_positions(q0);
  robot.command_positions(q0);
  const long steps = std::lround(o.duration / robot.info().control_period);
  std::fprintf(stderr, "ulna sim: %s, %zu joints, holding pose \"%s\" for %.2f s at %.0f Hz%s\n", robot.model_path().c_str(),
               robot.info().joints.size(), o.joints.empty() ? o.pose.c_str() : "--joints", o.duration,
               1.0 / robot.info().control_period, o.realtime ? " (real time)" : "");
  double max_dev = 0.0;
  std::string worst;
  long self_contact_steps = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    robot.step();
    if (robot.self_contact_count() > 0) ++self_contact_steps;
    const auto q = robot.joint_positions();
    for (std::size_t i = 0; i < q.size(); ++i) {
      if (std::abs(q[i] - q0[i]) > max_dev) {
        max_dev = std::abs(q[i] - q0[i]);
        worst = robot.info().joints[i].name;
      }
    }
    if (o.realtime) {
      std::this_thread::sleep_until(t0 + std::chrono::duration<double>((k + 1) * robot.info().control_period));
    }
    if (steps >= 10000 && (k + 1) % (steps / 10) == 0) {
      std::fprintf(stderr, "  %3ld%%  t = %.2f s\n", 100 * (k + 1) / steps, robot.time());
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();  // [s]
  json out{{"model", robot.model_path()},
           {"duration_s", robot.time()},
           {"wall_s", wall},
           {"realtime_factor", robot.time() / wall},
           {"max_joint_deviation_rad", max_dev},
           {"worst_joint", worst},
           {"self_contact_steps", self_contact_steps}};
  std::cout << out.dump() << std::endl;
  std::fprintf(stderr, "ulna sim: %.2f s simulated in %.2f s wall: real-time factor %.1f; max joint deviation %.2e rad (%s)\n",
               robot.time(), wall, robot.time() / wall, max_dev, worst.c_str());
  return 0;
}

struct SnapshotOptions {
  std::string model;
  std::string pose = "ready";
  std::string joints;
  std::string out;
  int width = 640, height = 480;
};

int run_snapshot(const SnapshotOptions& o) {
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  ro.image_width = o.width;
  ro.image_height = o.height;
  sim::SimRobot robot(ro);
  robot.set_joint_positions(start_pose(robot, o.pose, o.joints));
  std::filesystem::create_directories(o.out);
  Image pair, left, right, ana, overview;
  std::string err;
  if (!robot.render_stereo(pair, &err)) throw std::runtime_error("cannot render: " + err);
  sim::split_pair(pair, left, right);
  sim::anaglyph(left, right, ana);
  const std::filesystem::path dir(o.out);
  std::vector<std::pair<std::string, const Image*>> files = {
      {"left.png", &left}, {"right.png", &right}, {"stereo.png", &pair}, {"anaglyph.png", &ana}};
  if (robot.render("overview", overview, nullptr)) files.emplace_back("overview.png", &overview);
  for (const auto& [name, img] : files) {
    if (auto e = io::write_png((dir / name).string(), *img); !e.empty()) throw std::runtime_error(e);
    std::fprintf(stderr, "ulna snapshot: wrote %s (%d x %d)\n", (dir / name).c_str(), img->width, img->height);
  }
  return 0;
}

}  // namespace

void register_sim(CLI::App& app) {
  static SimOptions sim;
  auto* cmd = app.add_subcommand("sim", "simulate the robot holding a pose under gravity compensation");
  cmd->footer(
      "Loads the MJCF scene, puts the robot in a pose and holds it with the joint servo\n"
      "(PD plus gravity compensation) for the given time; prints the real-time factor and how\n"
      "far any joint drifted.\n\nExample:\n  ulna sim --model models/scene.xml --duration 5");
  cmd->add_option("--model", sim.model, "MJCF scene (default: models/scene.xml)");
  cmd->add_option("--duration", sim.duration, "simulated time [s]")->check(kDuration)->capture_default_str();
  cmd->add_option("--pose", sim.pose, "start pose: zero or ready")->check(pose_name())->capture_default_str();
  cmd->add_option("--joints", sim.joints, "start pose as JSON {\"right_elbow\": -1.0, ...} or a file holding it");
  cmd->add_flag("--realtime", sim.realtime, "pace the simulation by the wall clock");
  cmd->callback([] { exit_code() = run_sim(sim); });

  static SnapshotOptions snap;
  auto* s = app.add_subcommand("snapshot", "render the head's stereo cameras to PNG files, headless");
  s->footer(
      "Writes left.png, right.png, stereo.png (side by side), anaglyph.png (red-cyan) and, when\n"
      "the scene has an \"overview\" camera, overview.png. Rendering is EGL offscreen (Mesa on the\n"
      "CPU when there is no GPU; EGL_PLATFORM=surfaceless is used unless set).\n\n"
      "Example:\n  ulna snapshot --joints '{\"right_elbow\": -1.5}' --out snap/");
  s->add_option("--model", snap.model, "MJCF scene (default: models/scene.xml)");
  s->add_option("--pose", snap.pose, "pose: zero or ready")->check(pose_name())->capture_default_str();
  s->add_option("--joints", snap.joints, "pose as JSON {\"right_elbow\": -1.0, ...} (others 0) or a file");
  s->add_option("--out", snap.out, "output directory")->required();
  s->add_option("--width", snap.width, "image width [px], 16 to 4096")->check(CLI::Range(16, 4096))->capture_default_str();
  s->add_option("--height", snap.height, "image height [px], 16 to 4096")->check(CLI::Range(16, 4096))->capture_default_str();
  s->callback([] { exit_code() = run_snapshot(snap); });
}

}  // namespace ulna::cli
