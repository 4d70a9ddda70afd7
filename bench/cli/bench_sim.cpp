// `ulna bench sim`: the simulated robot's real-time factor and stereo rendering rate.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "bench_util.hpp"
#include "cli_bench.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/sim_robot.hpp"
#include "ulna/robot_poses.hpp"

namespace ulna::bench {
namespace {

using cli::Clock;
using cli::ns_between;
using cli::quantile;
using nlohmann::json;

}  // namespace

int run_bench_sim(const SimBenchOptions& o) {
  sim::SimRobotOptions ro;
  ro.model_path = o.model;
  sim::SimRobot robot(ro);
  const auto q0 = named_pose(robot.info(), "ready");
  robot.set_joint_positions(q0);
  robot.command_positions(q0);
  auto say = [&](const char* s) {
    if (!o.json) std::fprintf(stderr, "ulna bench sim: %s\n", s);
  };
  say("physics (1 kHz, robot + scene, gravity-compensated hold)...");
  const long steps = std::lround(o.duration / robot.info().control_period);
  std::vector<double> step_us;
  step_us.reserve(static_cast<std::size_t>(steps));
  const auto t0 = Clock::now();
  for (long k = 0; k < steps; ++k) {
    const auto a = Clock::now();
    robot.step();
    step_us.push_back(ns_between(a, Clock::now()) * 1e-3);
  }
  const double wall = ns_between(t0, Clock::now()) * 1e-9;
  const double rtf = robot.time() / wall;

  say("stereo rendering (2 x 640 x 480, EGL)...");
  Image pair;
  std::string err;
  json out{
      {"realtime_factor", rtf},  {"physics_hz", 1.0 / robot.model()->opt.timestep}, {"sim_seconds", robot.time()},
      {"nv", robot.model()->nv}, {"step_us_median", quantile(step_us, 0.5)},        {"step_us_p99", quantile(step_us, 0.99)}};
  if (robot.render_stereo(pair, &err)) {  // the first frame builds the context
    std::vector<double> frame_ms;
    const auto r0 = Clock::now();
    for (int i = 0; i < o.frames; ++i) {
      robot.step();
      const auto a = Clock::now();
      robot.render_stereo(pair);
      frame_ms.push_back(ns_between(a, Clock::now()) * 1e-6);
    }
    const double render_wall = ns_between(r0, Clock::now()) * 1e-9;
    out["stereo_fps"] = o.frames / render_wall;
    out["stereo_frame_ms_median"] = quantile(frame_ms, 0.5);
    out["stereo_frame_ms_p99"] = quantile(frame_ms, 0.99);
    out["image"] = json::array({pair.width / 2, pair.height});
    out["gl"] = robot.renderer()->gl_description();
  } else {
    out["stereo_fps"] = 0.0;
    out["render_error"] = err;
  }
  if (o.json) {
    std::cout << out.dump() << std::endl;
  } else {
    std::printf("MuJoCo %s, %s (nv = %d)\n", mj_versionString(), robot.model_path().c_str(), robot.model()->nv);
    std::printf("  physics at 1 kHz: real-time factor %.1f (step median %.1f us, p99 %.1f us)\n", rtf,
                out["step_us_median"].get<double>(), out["step_us_p99"].get<double>());
    if (out.contains("render_error")) {
      std::printf("  stereo rendering unavailable: %s\n", err.c_str());
    } else {
      std::printf("  stereo 2 x 640 x 480: %.1f frames/s (frame median %.1f ms, p99 %.1f ms) on %s\n",
                  out["stereo_fps"].get<double>(), out["stereo_frame_ms_median"].get<double>(),
                  out["stereo_frame_ms_p99"].get<double>(), out["gl"].get<std::string>().c_str());
    }
  }
  return 0;
}

}  // namespace ulna::bench
