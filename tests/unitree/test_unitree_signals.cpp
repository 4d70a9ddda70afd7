// A stop signal on a robot behind Unitree's interface (docs/unitree.md, "ulna driving a robot";
// docs/teleoperation.md, "How a run ends"): `ulna run --robot unitree-hg` driving the G1 of
// tests/unitree/cyclone_humanoid.c (Cyclone DDS, MuJoCo; it records the arm_sdk weight of every
// command it receives) is sent SIGINT 4.5 s into a 20 s run (its start-up and 1.5 s discovery grace before it). The run ends there, the weight ramps
// out to 0 before ulna exits (the last command the robot received has weight 0), the report
// says so, exit 130. A second SIGINT during the ramp cuts it short, and says so.
#include <gtest/gtest.h>

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "unitree/loopback_child.hpp"

#include "sim/robot_context.hpp"

namespace {

using nlohmann::json;

using unitree_test::Child;

std::string tmp(const std::string& name) {
  return ::testing::TempDir() + "/unitree_signals_" + std::to_string(::getpid()) + "_" + name;
}

struct SignalledRun {
  json robot;             // the Cyclone G1's own measurements
  json report;            // ulna run's report
  std::vector<json> log;  // ulna's command log (every 10th command)
  int exit_code = -3;
  std::string stderr_text;
};

/// ulna drives the Cyclone G1 over rt/arm_sdk for 20 s (reach, the weight ramp `ramp` s); SIGINT
/// at each of `signals_at` [s after ulna started].
SignalledRun signal_a_unitree_run(const std::string& ramp, const std::vector<double>& signals_at, const std::string& name) {
  static int run = 0;
  const int domain = 40 + static_cast<int>((::getpid() + 3 * run++) % 20);
  const std::string model = ULNA_MODEL_DIR "/unitree_g1/scene.xml";
  const ulna::sim::RobotContext ctx = ulna::sim::load_robot(model);
  std::vector<std::string> argv{ULNA_CYCLONE_G1, std::to_string(domain), model, "90"};
  const auto q0 = ctx.pose("ready");  // where the robot stands when ulna engages
  for (std::size_t i = 0; i < q0.size(); ++i) argv.push_back(ctx.info.joints[i].name + "=" + std::to_string(q0[i]));
  Child robot(argv, tmp(name + "_robot.err"));
  SignalledRun out;
  if (!robot.ready(20.0)) {
    out.robot = {{"error", "the Cyclone G1 did not start"}};
    return out;
  }
  const std::string report = tmp(name + ".json"), log = tmp(name + "_commands.jsonl");
  Child ulna({ULNA_CLI,        "run",   "--robot",       "unitree-hg", "--model",         model,
              "--scenario",    "reach", "--duration",    "20",         "--domain",        std::to_string(domain),
              "--report",      report,  "--weight-ramp", ramp,         "--state-timeout", "40",
              "--command-log", log},
             tmp(name + "_ulna.err"));
  const auto t0 = std::chrono::steady_clock::now();
  for (const double t : signals_at) {
    std::this_thread::sleep_until(
        t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t)));
    ::kill(ulna.pid, SIGINT);
  }
  ulna.wait(false);
  out.exit_code = ulna.exit_code;
  out.robot = robot.wait(true);  // after ulna exited: the last command it received is ulna's last
  out.stderr_text = ulna.err();
  std::ifstream rf(report);
  out.report = rf ? json::parse(rf, nullptr, false) : json{{"error", "no report"}};
  std::ifstream lf(log);
  for (std::string line; std::getline(lf, line);) out.log.push_back(json::parse(line, nullptr, false));
  std::fprintf(stderr, "%s: exit %d; robot %s\n  ulna: %s\n", name.c_str(), out.exit_code, out.robot.dump().c_str(),
               out.report.contains("unitree") ? out.report["unitree"].dump().c_str() : out.report.dump().substr(0, 300).c_str());
  return out;
}

TEST(UnitreeSignals, SigintRampsTheArmSdkWeightOutBeforeUlnaExits) {
  const SignalledRun r = signal_a_unitree_run("1.0", {4.5}, "sigint");
  ASSERT_TRUE(r.robot.contains("arm_sdk")) << r.robot.dump();
  ASSERT_TRUE(r.report.contains("ended")) << r.report.dump().substr(0, 400) << "\n" << r.stderr_text;
  EXPECT_EQ(r.exit_code, 130) << r.stderr_text;
  EXPECT_EQ(r.report["ended"], "interrupted");
  EXPECT_EQ(r.report["signal"], "SIGINT");
  EXPECT_EQ(r.report["release"], "done");
  EXPECT_LT(r.report["duration_s"].get<double>(), 19.0) << "the run ended at the signal";
  EXPECT_GT(r.robot["arm_sdk"]["received"].get<long>(), 0);
  EXPECT_GT(r.robot["weight_max"].get<double>(), 0.0) << "ulna engaged";
  EXPECT_EQ(r.robot["weight_last"].get<double>(), 0.0) << "the last command the robot received: weight 0";
  // ... reached by a ramp, not a step: ulna's logged commands while releasing go down through
  // values between the weight at the signal and 0
  double previous = 2.0;
  long ramping = 0;
  bool monotone = true;
  for (const json& c : r.log) {
    if (!c.is_object() || c["phase"] != "releasing") continue;
    const double w = c["weight"].get<double>();
    monotone = monotone && w <= previous + 1e-9;
    previous = w;
    ramping += w > 0.0 && w < 1.0 ? 1 : 0;
  }
  EXPECT_TRUE(monotone) << "the weight only goes down while releasing";
  EXPECT_GT(ramping, 5) << "logged commands on the ramp out (50 Hz over its 1 s)";
}

TEST(UnitreeSignals, ASecondSigintCutsTheReleaseShortAndSaysSo) {
  // the first signal once the weight is in (engaged within the first 4.5 s, the 1.5 s discovery
  // grace included, ramped in over 2 s), the second half a second into its 2 s ramp out: the
  // weight then still about 0.75
  const SignalledRun r = signal_a_unitree_run("2.0", {7.0, 7.5}, "second");
  ASSERT_TRUE(r.robot.contains("arm_sdk")) << r.robot.dump();
  ASSERT_TRUE(r.report.contains("ended")) << r.report.dump().substr(0, 400) << "\n" << r.stderr_text;
  EXPECT_EQ(r.exit_code, 130) << r.stderr_text;
  EXPECT_EQ(r.report["ended"], "interrupted");
  EXPECT_EQ(r.report["release"], "cut short");
  EXPECT_NE(r.stderr_text.find("cut short"), std::string::npos) << r.stderr_text;
  EXPECT_GT(r.robot["weight_last"].get<double>(), 0.0) << "the ramp out was not finished";
}

}  // namespace
