#include "replay/episode_replay.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <span>
#include <stdexcept>

#include "episode/episode_file.hpp"
#include "episode/layout.hpp"
#include "io/terminal_text.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"
#include "taps/episode_recorder.hpp"
#include "teleop/object_meter.hpp"
#include "ulna/control/controller.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;
namespace L = episode::layout;

std::runtime_error replay_error(const std::string& path, const std::string& why) { return std::runtime_error(path + ": " + why); }

/// The robot model to replay on: --model, else the one the episode was recorded with (which must be here).
std::string replay_model(const ReplayOptions& o, const episode::EpisodeInfo& I) {
  const std::string model = o.model.empty() ? I.robot_model : o.model;
  if (model.empty() || !std::filesystem::exists(model)) {
    throw replay_error(o.path, "the robot model '" + model + "' it was recorded with is not here: give it with --model");
  }
  return model;
}

/// Refuses an episode that ctx's robot cannot replay: other joints, a step rate that is not the
/// control rate (1 / period) divided by a whole number, dropped rows, no commands for --source
/// control. Returns the control cycles per step.
long check_replayable(const ReplayOptions& o, const episode::EpisodeInfo& I, const sim::RobotContext& ctx, double period) {
  const auto fail = [&](const std::string& why) { return replay_error(o.path, why); };
  const std::size_t n = ctx.info.joints.size();
  if (I.joint_names.size() != n)
    throw fail("the episode has " + std::to_string(I.joint_names.size()) + " joints, the model " + std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (I.joint_names[i] != ctx.info.joints[i].name) {
      throw fail("joint " + std::to_string(i) + " is " + I.joint_names[i] + " in the episode, " + ctx.info.joints[i].name +
                 " in the model");
    }
  }
  const double per = 1.0 / (I.rate_hz * period);
  const long dec = std::lround(per);
  if (dec < 1 || dec > 100000 || std::abs(per - static_cast<double>(dec)) > 1e-6 * per) {
    throw fail("its step rate is not the control rate divided by a whole number");
  }
  if (I.dropped_steps > 0 || I.dropped_control_rows > 0) {
    throw fail("the recording dropped " + std::to_string(I.dropped_steps) + " steps and " +
               std::to_string(I.dropped_control_rows) +
               " control rows: its rows are not every cycle's, so it cannot be replayed");
  }
  if (o.source == "control" && I.control_rows == 0) throw fail("no control-rate commands (/ulna/control): use --source steps");
  return dec;
}

/// The recorded data: the steps' qpos and actions, the simulator state at the first step, and
/// (--source control) every cycle's commands.
struct Recorded {
  std::vector<double> qpos, action, ts, mq, mv;
  std::vector<double> cq{}, cv{}, ca{}, ctau{};
};

Recorded read_recorded(const episode::EpisodeFile& ef, const ReplayOptions& o) {
  Recorded r{ef.all(L::kQpos), ef.all(L::kAction), ef.all(L::kTimestamps), ef.rows(L::kMjQpos, 0, 1), ef.rows(L::kMjQvel, 0, 1)};
  if (r.mq.empty() || !std::isfinite(r.mq[0])) {
    throw replay_error(o.path, "no simulator state at its first step to start the replay from");
  }
  if (o.source == "control") {
    r.cq = ef.all(L::kControlQ);
    r.cv = ef.all(L::kControlV);
    r.ca = ef.all(L::kControlA);
    r.ctau = ef.all(L::kControlTau);
    if (!r.cv.empty() && !std::isfinite(r.cv[0])) {
      throw replay_error(o.path,
                         "its commands have no velocities (recorded by a recorder node, which sees the commands' positions and "
                         "torques only): replay it with --source steps");
    }
  }
  return r;
}

/// The run's controller configuration: its period and its torque laws' gains.
control::ControlConfig replay_config(const episode::EpisodeInfo& I, double period) {
  control::ControlConfig config;
  config.period = period;
  const json j = json::parse(I.control_config, nullptr, false);
  if (j.is_object() && j.value("gains", std::string("scheduled")) == "fixed") config.torque.gains = control::Gains::kFixed;
  return config;
}

/// How far the replayed joint positions stray from the recorded ones, over the steps compared.
struct Deviation {
  double max_dev = 0.0, sum_dev2 = 0.0, max_dev_t = 0.0, max_tau_dev = 0.0;
  long max_dev_joint = -1, compared = 0;

  /// The replayed positions q against the recorded step i (at time ts[i]).
  void compare(std::span<const double> q, const std::vector<double>& qpos, const std::vector<double>& ts, std::uint64_t i,
               std::size_t n) {
    for (std::size_t j = 0; j < n; ++j) {
      const double d = std::abs(q[j] - qpos[i * n + j]);
      sum_dev2 += d * d;
      ++compared;
      if (d > max_dev || !std::isfinite(d)) {
        max_dev = std::isfinite(d) ? d : INFINITY;
        max_dev_joint = static_cast<long>(j);
        max_dev_t = ts[i];
      }
    }
  }
};

/// Cycle k's commands: the recorded ones (--source control), else the actions at the episode's
/// rate (dec cycles per step), the line from one to the next.
void cycle_commands(const Recorded& rec, const ReplayOptions& o, const episode::EpisodeInfo& I, std::uint64_t k, long dec,
                    std::size_t n, std::vector<double>& q_cmd, std::vector<double>& v_cmd, std::vector<double>& a_cmd) {
  if (o.source == "control") {
    const double* r = &rec.cq[k * n];
    std::copy(r, r + n, q_cmd.begin());
    std::copy(&rec.cv[k * n], &rec.cv[k * n] + n, v_cmd.begin());
    std::copy(&rec.ca[k * n], &rec.ca[k * n] + n, a_cmd.begin());
  } else {
    const std::uint64_t i = k / dec;
    const double s = static_cast<double>(k % dec) / static_cast<double>(dec);
    for (std::size_t j = 0; j < n; ++j) {
      const double a0 = rec.action[i * n + j], a1 = rec.action[(i + 1) * n + j];
      q_cmd[j] = a0 + s * (a1 - a0);
      v_cmd[j] = (a1 - a0) * I.rate_hz;
    }
  }
}

}  // namespace

json replay_episode(const ReplayOptions& o) {
  if (o.source != "control" && o.source != "steps") throw std::invalid_argument("--source must be control or steps");
  const episode::EpisodeFile ef(o.path);
  const episode::EpisodeInfo& I = ef.info();
  if (I.steps < 2) throw replay_error(o.path, "fewer than two steps: nothing to replay");
  const std::string model = replay_model(o, I);
  const sim::RobotContext ctx = sim::load_robot(model);
  const bool model_matches = model_hash(ctx.model.get()) == I.robot_model_sha256;
  if (!model_matches) {
    std::fprintf(stderr,
                 "ulna episode replay: warning: %s is not the model the episode was recorded with (its hash "
                 "differs); the replay will stray\n",
                 io::terminal_safe(model).c_str());  // the path the file names
  }
  const std::size_t n = ctx.info.joints.size();
  const double period = I.control_period_s > 0 ? I.control_period_s : 0.001;
  const long dec = check_replayable(o, I, ctx, period);
  const Recorded rec = read_recorded(ef, o);
  const control::ControlConfig config = replay_config(I, period);

  sim::SimRobotOptions ro;
  ro.model_path = ctx.model_path;
  ro.control_period = period;
  sim::SimRobot robot(ro);
  robot.set_state(rec.mq, rec.mv, rec.ts[0]);
  control::Controller ctl(config, ctx.control_setup());
  ctl.reset(robot.joint_positions(), robot.time());
  ObjectMeter objects(robot);

  const std::uint64_t cycles =
      o.source == "control" ? std::min<std::uint64_t>(I.control_rows, I.steps * dec) : (I.steps - 1) * dec;
  std::vector<double> tau(n, 0.0), q_cmd(n), v_cmd(n), a_cmd(n, 0.0);
  Deviation dev;
  int progress_step = 0;
  for (std::uint64_t k = 0; k < cycles; ++k) {
    // a recorded step: the replayed state against the recorded one
    if (k % dec == 0) dev.compare(robot.joint_positions(), rec.qpos, rec.ts, k / dec, n);
    cycle_commands(rec, o, I, k, dec, n, q_cmd, v_cmd, a_cmd);
    ctl.follow(robot.time(), robot.joint_positions(), robot.joint_velocities(), q_cmd, v_cmd, a_cmd, tau);
    if (o.source == "control") {
      for (std::size_t j = 0; j < n; ++j) dev.max_tau_dev = std::max(dev.max_tau_dev, std::abs(tau[j] - rec.ctau[k * n + j]));
    }
    robot.command_torques(tau);
    robot.step();
    objects.add(robot, period);
    if (o.progress && cycles >= 2000 && static_cast<int>(100 * (k + 1) / cycles) / 20 > progress_step) {
      progress_step = static_cast<int>(100 * (k + 1) / cycles) / 20;
      std::fprintf(stderr, "  %3d%%  t = %5.2f s  largest deviation so far %.3g rad\n", 20 * progress_step, robot.time(),
                   dev.max_dev);
    }
  }
  json out{{"episode", o.path},
           {"model", ctx.model_path},
           {"model_matches", model_matches},
           {"source", o.source},
           {"steps_compared", dev.compared / static_cast<long>(n)},
           {"cycles", cycles},
           {"max_qpos_deviation_rad", dev.max_dev},
           {"max_qpos_deviation_joint",
            dev.max_dev_joint >= 0 ? json(I.joint_names[static_cast<std::size_t>(dev.max_dev_joint)]) : json(nullptr)},
           {"max_qpos_deviation_t", dev.max_dev_t},
           {"rms_qpos_deviation_rad", dev.compared ? std::sqrt(dev.sum_dev2 / static_cast<double>(dev.compared)) : 0.0}};
  if (o.source == "control") out["max_tau_deviation_nm"] = dev.max_tau_dev;
  objects.report(out);
  const json rep = ef.report();
  if (rep.is_object() && rep.contains("objects")) out["recorded_objects"] = rep["objects"];
  return out;
}

}  // namespace ulna::teleop
