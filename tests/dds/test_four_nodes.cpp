// The teleoperation loop as four nodes (operator, control, geometry, robot), driven by
// scripts/netns-run.sh: as local processes (always), and in four network namespaces with an
// impaired operator link (when run as root; skipped with a message otherwise).
//  - the four-node run reproduces the in-process run's report (ulna report --compare rules);
//  - killing the geometry node engages the interlock and the arms are at rest within 20 ms;
//  - 20% loss and 30 ms delay on the operator link: no self contact, no unsafe command.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "episode/episode_file.hpp"
#include "episode/layout.hpp"
#include "io/pose_json.hpp"
#include "teleop/report_compare.hpp"
#include "teleop/teleop.hpp"

namespace {

using nlohmann::json;

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("ulna_four_" + std::to_string(::getpid()) + "_" + name)).string();
}

/// Runs scripts/netns-run.sh with `args`; returns its exit code (77: skipped).
int netns_run(const std::string& args, const std::string& domain) {
  const std::string cmd =
      "ULNA_DDS_DOMAIN=" + domain + " " ULNA_SOURCE_DIR "/scripts/netns-run.sh --build " ULNA_BUILD_DIR " " + args;
  std::fprintf(stderr, "+ %s\n", cmd.c_str());
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

json in_process(const std::string& scenario) {
  ulna::teleop::RunOptions o;
  o.model = ULNA_SOURCE_DIR "/models/scene.xml";
  o.scenario = scenario;
  return ulna::teleop::run(o);
}

void expect_reproduces(const json& reference, const json& run) {
  const auto checks =
      ulna::teleop::compare_reports(ulna::teleop::run_report_from_json(reference), ulna::teleop::run_report_from_json(run));
  EXPECT_GT(checks.size(), 20u);
  for (const auto& c : checks) {
    EXPECT_TRUE(c.ok) << c.key << ": in-process " << c.reference << ", four nodes " << c.value << " (tolerance " << c.tolerance
                      << ")";
  }
}

void expect_safe(const json& r) {
  EXPECT_EQ(r["self_contacts"], 0);
  EXPECT_EQ(r["nan_commands"], 0);
  EXPECT_LT(r["max_command_step"]["rad"].get<double>(), 0.01);
}

void print_latency(const char* what, const json& r) {
  std::fprintf(stderr, "%s: tracker -> command median %.0f us p99 %.0f us; transport median %.0f us p99 %.0f us\n", what,
               r["latency_us"]["median"].get<double>(), r["latency_us"]["p99"].get<double>(),
               r["transport_latency_us"]["median"].get<double>(), r["transport_latency_us"]["p99"].get<double>());
}

// Killing the geometry node mid-motion: the interlock engages and the arm commands stop.
void expect_interlock_stop(const json& r) {
  // the kill's is the last one (a result arriving late under load can trip a short one before)
  const auto& all = r["nodes"]["geometry"]["interlocks"];
  ASSERT_GE(all.size(), 1u) << r["nodes"].dump();
  const json& lock = all.back();
  const auto& ms = lock["after_last_result_ms"];
  ASSERT_FALSE(ms["commands_stopped"].is_null()) << "the commanded arm motion never stopped";
  ASSERT_FALSE(ms["arms_at_rest"].is_null()) << "the arms never came to rest";
  // the control node keeps the arm speed to what it can stop within 20 ms of the loss
  // (--stop-within, 5 ms of which to notice it, 2 cycles of transport); counted in robot
  // states, so a stalled host does not count. That bound holds while the control node runs
  // every cycle: one not run for longer (descheduled on a loaded host) leaves the robot its
  // last torque, then its hold after the torque timeout, and the arms ring down for tens of
  // ms (docs/distributed.md, "A control node that is not run"; the gap's measure:
  // StopMeter.CountsACycleGapBeforeOrDuringTheStop)
  const double gap = lock["longest_cycle_gap_ms"].get<double>();
  const bool every_cycle = gap <= 1.5;  // the control node's cycles 1 ms apart, none missed
  if (every_cycle) {
    EXPECT_LE(ms["arms_at_rest"].get<double>(), 20.0) << "the arms at rest within 20 ms of the geometry node's last result";
  }
  EXPECT_LE(lock["peak_effort_fraction"].get<double>(), 0.9 + 1e-9);
  EXPECT_GE(r["interlocks"].get<long>(), 1);
  EXPECT_EQ(r["self_contacts"], 0);
  std::fprintf(stderr,
               "geometry killed at %.2f rad/s: interlock after %.1f ms, commands stopped after %.1f ms, arms "
               "at rest (< 0.05 rad/s) after %s ms (from the last result); longest cycle gap %.1f ms\n",
               lock["arm_speed_at_interlock_rad_s"].get<double>(), ms["interlock"].get<double>(),
               ms["commands_stopped"].get<double>(), ms["arms_at_rest"].dump().c_str(), gap);
  if (!every_cycle) {
    GTEST_SKIP() << "the control node was not run for " << gap << " ms during the stop (a loaded host): the 20 ms bound "
                 << "does not apply (the arms came to rest after " << ms["arms_at_rest"].get<double>() << " ms)";
  }
}

// The recorder node writes the distributed loop as an episode: the robot node's states and
// scene, the control node's commands, the stereo pair rendered from the scene; the cube rises
// in the recorded scene state and in a replay of the recorded actions.
TEST(FourNodes, TheRecorderNodeWritesAnEpisode) {
  const std::string out = tmp("episode_run.json"), rec = tmp("episode_record");
  ASSERT_EQ(netns_run("--local --scenario grasp --record " + rec + " --record-episode '--episode-image 160x120' --report " + out,
                      "229"),
            0);
  const json r = ulna::io::read_json_file(out, "report");
  EXPECT_EQ(r["self_contacts"], 0);
  const json counts = ulna::io::read_json_file(rec + "/recorder.json", "recorder output");
  const json& e = counts["episode"];
  namespace L = ulna::episode::layout;
  const ulna::episode::EpisodeFile ef(rec + "/episode.hdf5");
  const auto& info = ef.info();
  EXPECT_TRUE(info.complete);
  EXPECT_EQ(info.steps, e["steps"].get<std::uint64_t>());
  // every 20 ms of the robot's time from the first command to the last: a step, or a counted drop
  const double span_s = info.t1 - info.t0;
  EXPECT_NEAR(static_cast<double>(info.steps + e["dropped_steps"].get<std::uint64_t>()), span_s * 50.0 + 1.0, 1.0);
  EXPECT_GT(span_s, 10.0) << "the grasp's 14.5 s, less the engagement";
  EXPECT_TRUE(info.images);
  EXPECT_EQ(info.image_width, 160u);
  // the scene state came from the robot node: the cube (the first free body, qpos 54..60) rises
  const auto mq = ef.all(L::kMjQpos);
  const std::size_t nq = mq.size() / info.steps;
  double z0 = mq[56], zmax = z0;
  for (std::uint64_t i = 0; i < info.steps; ++i) zmax = std::max(zmax, mq[i * nq + 56]);
  EXPECT_GT(zmax - z0, 0.05) << "the cube lifted in the recorded scene";
  std::vector<std::uint8_t> img;
  ef.image(false, info.steps / 2, img);
  double mean = 0, var = 0;
  for (auto v : img) mean += v;
  mean /= static_cast<double>(img.size());
  for (auto v : img) var += (v - mean) * (v - mean);
  EXPECT_GT(std::sqrt(var / static_cast<double>(img.size())), 10.0) << "the rendered image is not blank";
  std::fprintf(stderr, "recorder episode: %llu steps over %.2f s, %ld dropped, cube rose %.3f m\n",
               static_cast<unsigned long long>(info.steps), span_s, e["dropped_steps"].get<long>(), zmax - z0);
  std::filesystem::remove(out);
  std::filesystem::remove_all(rec);
}

TEST(FourNodes, LocalProcessesReproduceTheInProcessRun) {
  const std::string out = tmp("local.json"), rec = tmp("record");
  ASSERT_EQ(netns_run("--local --scenario cross-arms --record " + rec + " --report " + out, "230"), 0);
  const json r = ulna::io::read_json_file(out, "report");
  const json reference = in_process("cross-arms");
  expect_reproduces(reference, r);
  expect_safe(r);
  print_latency("local", r);

  // the recorder node reads the operator's best-effort streams: every sample it did not get is
  // counted as a sequence gap (none lost silently), and nearly all arrive; its session replays.
  // (Measured on 2 cores: 1-4 of a stream's 651 samples missed in 5 of 16 runs before the
  // recorder answered the operator's hello as the control node does; none in 6 runs since.)
  const json counts = ulna::io::read_json_file(rec + "/recorder.json", "recorder output");
  for (const char* topic : {"tracker", "glove"}) {
    const long right = counts["received"][std::string(topic) + "_right"].get<long>();
    const long left = counts["received"][std::string(topic) + "_left"].get<long>();
    const long gaps = counts["sequence_gaps"].value(topic, 0L);
    EXPECT_EQ(right + left + gaps, 2 * 651) << topic << ": the scenario's samples, 0 to 6.5 s at 100 Hz, per arm";
    EXPECT_LE(gaps, 2 * 651 / 100) << topic << ": at most 1% lost in transit";
    std::fprintf(stderr, "recorder: %s %ld + %ld samples, %ld lost in transit (counted)\n", topic, right, left, gaps);
  }
  // the 1 kHz best-effort streams: (almost) all of them, and what was missed is counted
  const long states = counts["received"]["state"].get<long>();
  EXPECT_GT(states, 6000);
  std::fprintf(stderr, "recorder: %ld states, %s missed\n", states,
               counts["sequence_gaps"].value("state", json(0)).dump().c_str());
  ulna::teleop::RunOptions o;
  o.model = ULNA_SOURCE_DIR "/models/scene.xml";
  o.session_path = rec + "/session.jsonl";
  const json replay = ulna::teleop::run(o);
  EXPECT_EQ(replay["input"]["samples"], 2 * 651) << "every recorded sample, the last pair at the session's end too";
  EXPECT_EQ(replay["input"]["rejected"], 0);
  EXPECT_EQ(replay["self_contacts"], 0);
  EXPECT_NEAR(replay["tracking"]["joint_rms_rad"].get<double>(), reference["tracking"]["joint_rms_rad"].get<double>(),
              0.05 * reference["tracking"]["joint_rms_rad"].get<double>());
  std::filesystem::remove(out);
  std::filesystem::remove_all(rec);
}

TEST(FourNodes, LosingTheGeometryNodeStopsTheArms) {
  const std::string out = tmp("kill.json");
  ASSERT_EQ(netns_run("--local --scenario fast-reach --kill geometry@1.2 --report " + out, "231"), 0);
  expect_interlock_stop(ulna::io::read_json_file(out, "report"));
  std::filesystem::remove(out);
}

// Any node restarted rejoins without restarting the others (and a lost robot raises the alarm).
TEST(FourNodes, RestartedNodesRejoin) {
  const std::string out = tmp("rejoin.json");
  // geometry: the interlock stops the arms, releases when results return, the arms resume
  // (a fresh domain per run: a node killed with SIGKILL leaves Fast DDS's shared-memory ports behind)
  ASSERT_EQ(netns_run("--local --scenario cross-arms --kill geometry@1.5 --restart-after 0.5 --report " + out, "226"), 0);
  json r = ulna::io::read_json_file(out, "report");
  EXPECT_GE(r["nodes"]["geometry"]["interlocks"].size(), 1u);
  EXPECT_EQ(r["nodes"]["geometry"]["releases"], r["nodes"]["geometry"]["interlocks"].size());
  EXPECT_EQ(r["safe_stops"], 0);  // an interlock is not a safe stop for lost input
  EXPECT_EQ(r["modes_at_end"], (json{{"right", "tracking"}, {"left", "tracking"}}));  // both resumed
  expect_safe(r);
  // robot: alarm, then re-engaged from the new robot's measured position
  ASSERT_EQ(netns_run("--local --scenario cross-arms --kill robot@2 --restart-after 1 --report " + out, "227"), 0);
  r = ulna::io::read_json_file(out, "report");
  EXPECT_EQ(r["nodes"]["robot"]["lost"], 1);
  EXPECT_EQ(r["nodes"]["robot"]["rejoins"], 1);
  expect_safe(r);
  // operator: hold, safe stop, then the restarted operator's samples are taken up again
  ASSERT_EQ(netns_run("--local --scenario cross-arms --kill operator@2 --restart-after 1 --report " + out, "228"), 0);
  r = ulna::io::read_json_file(out, "report");
  EXPECT_EQ(r["input"]["stale_holds"], 2);
  EXPECT_EQ(r["safe_stops"], 2);
  EXPECT_GT(r["input"]["samples"].get<long>(), 1300);  // the first operator's and all of the second's
  EXPECT_EQ(r["modes_at_end"], (json{{"right", "tracking"}, {"left", "tracking"}}));
  EXPECT_EQ(r["input"]["frozen"], 0);  // its clock went on: not taken for a stalled tracker
  expect_safe(r);
  // robot lost for good: the alarm, no rejoin, and the run still ends with the session
  ASSERT_EQ(netns_run("--local --scenario cross-arms --kill robot@2 --report " + out, "229"), 0);
  r = ulna::io::read_json_file(out, "report");
  EXPECT_EQ(r["nodes"]["robot"]["lost"], 1);
  EXPECT_EQ(r["nodes"]["robot"]["rejoins"], 0);
  std::filesystem::remove(out);
}

// The operator restart alone, short (`.ci/run` repeats it): the control node's event history
// (64 events) filled before the restarted operator joins (the geometry node paused 36 times:
// an interlock and a release each), so its "engaged" event is gone; the restarted operator's
// hello is answered all the same and its samples are taken up again. Before the operator
// waited for "engaged", it never got through and the run ended short of its samples, both
// sides in safe stop (docs/distributed.md, "Start-up").
TEST(FourNodes, RestartedOperatorRejoinsAfterTheEventHistoryFilled) {
  const std::string out = tmp("rejoin_operator.json");
  ASSERT_EQ(netns_run("--local --scenario cross-arms --duration 2 --kill operator@1.5 --restart-after 1 "
                      "--pause geometry@0.1:36 --report " +
                          out,
                      "225"),
            0);
  const json r = ulna::io::read_json_file(out, "report");
  EXPECT_GE(r["interlocks"].get<long>(), 32) << "more than 64 events before the restart";
  EXPECT_EQ(r["input"]["stale_holds"], 2);
  EXPECT_EQ(r["safe_stops"], 2);
  // the first operator's 1.5 s and the second's 2 s, at 100 Hz per arm: more than the second's 402 alone
  EXPECT_GT(r["input"]["samples"].get<long>(), 402);
  EXPECT_EQ(r["modes_at_end"], (json{{"right", "tracking"}, {"left", "tracking"}}));  // its samples were taken
  EXPECT_EQ(r["input"]["frozen"], 0);
  EXPECT_EQ(r["self_contacts"], 0);
  EXPECT_EQ(r["nan_commands"], 0);
  std::filesystem::remove(out);
}

TEST(FourNodes, InFourNamespaces) {
  const std::string out = tmp("netns.json");
  const int rc = netns_run("--scenario cross-arms --report " + out, "232");
  if (rc == 77) GTEST_SKIP() << "network namespaces need root: the four-namespace runs were not done";
  ASSERT_EQ(rc, 0);
  const json plain = ulna::io::read_json_file(out, "report");
  expect_reproduces(in_process("cross-arms"), plain);
  expect_safe(plain);
  print_latency("namespaces", plain);

  ASSERT_EQ(netns_run("--scenario cross-arms --delay 30 --loss 20 --report " + out, "232"), 0);
  const json lossy = ulna::io::read_json_file(out, "report");
  expect_safe(lossy);
  // no torque step beyond the in-process runs' bound; a brief interlock (a geometry node
  // delayed past the 5 ms watchdog on two shared cores) brakes with torque rising at most
  // 90% of a shoulder's 40 N m per 2 ms, by design
  EXPECT_LT(lossy["max_command_step"]["nm"].get<double>(), lossy["interlocks"].get<long>() == 0 ? 12.0 : 18.0 + 1e-9);
  EXPECT_EQ(lossy["safe_stops"], 0);
  EXPECT_LT(lossy["input"]["samples"].get<long>(), plain["input"]["samples"].get<long>());  // the loss happened
  print_latency("namespaces, 30 ms + 20% loss", lossy);

  ASSERT_EQ(netns_run("--scenario fast-reach --kill geometry@1.2 --report " + out, "232"), 0);
  expect_interlock_stop(ulna::io::read_json_file(out, "report"));
  std::filesystem::remove(out);
}

}  // namespace
