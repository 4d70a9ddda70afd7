// How a run ends, in the library (docs/teleoperation.md, "How a run ends"): a stop request
// polled every cycle ends the run there with its report and episode, `ended: interrupted`; an
// exception in the loop ends it with `ended: error` and the report all the same, the episode
// closed complete and marked. Headless, so deterministic.
#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <stdexcept>

#include "episode/episode_file.hpp"
#include "teleop/teleop.hpp"
#include "ulna/stop_request.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;

RunOptions two_seconds_of_reach() {
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  o.scenario = "reach";
  o.duration = 2.0;
  return o;
}

std::string episode_path(const std::string& name) {
  return ::testing::TempDir() + "/run_end_" + std::to_string(::getpid()) + "_" + name + ".hdf5";
}

TEST(StopRequest, TheFirstRequestEndsTheSecondCutsShortTheFirstSignalIsKept) {
  StopRequest s;
  EXPECT_FALSE(s.requested());
  s.request(SIGTERM);
  EXPECT_TRUE(s.requested());
  EXPECT_FALSE(s.cut_short());
  s.request(SIGINT);
  EXPECT_TRUE(s.cut_short());
  EXPECT_EQ(s.signal.load(), SIGTERM);
  EXPECT_STREQ(stop_signal_name(s.signal.load()), "SIGTERM");
  s.reset();
  EXPECT_FALSE(s.requested());
}

TEST(RunEnd, ARunToItsEndSaysInputDone) {
  const json r = run(two_seconds_of_reach());
  EXPECT_EQ(r["ended"], "input_done");
  EXPECT_FALSE(r.contains("signal"));
  EXPECT_FALSE(r.contains("error"));
}

TEST(RunEnd, AStopRequestEndsTheRunAtTheNextCycleWithItsEpisode) {
  RunOptions o = two_seconds_of_reach();
  o.episode.path = episode_path("stop");
  o.episode.images = false;
  StopRequest stop;
  o.stop = &stop;
  const json r = run(o, [&](const CycleView& v) {
    if (v.t >= 0.5 - 1e-9 && !stop.requested()) stop.request(SIGINT);
  });
  EXPECT_EQ(r["ended"], "interrupted");
  EXPECT_EQ(r["signal"], "SIGINT");
  EXPECT_EQ(r["cycles"].get<long>(), 500) << "the cycle after the request was not run";
  const episode::EpisodeFile f(o.episode.path);
  EXPECT_TRUE(f.info().complete);
  EXPECT_EQ(f.info().ended, "interrupted");
  EXPECT_EQ(f.info().steps, 25u) << "0.5 s at 50 Hz";
  EXPECT_EQ(f.report()["ended"], "interrupted") << "the report stored in the episode says it too";
  std::filesystem::remove(o.episode.path);
}

TEST(RunEnd, AnExceptionInTheLoopEndsItWithAnErrorAndTheReport) {
  RunOptions o = two_seconds_of_reach();
  o.episode.path = episode_path("error");
  o.episode.images = false;
  json r;
  ASSERT_NO_THROW(r = run(o, [](const CycleView& v) {
                    if (v.t >= 0.3 - 1e-9) throw std::runtime_error("the observer failed");
                  }));
  EXPECT_EQ(r["ended"], "error");
  EXPECT_EQ(r["error"], "the observer failed");
  EXPECT_LT(r["duration_s"].get<double>(), 0.5);
  const episode::EpisodeFile f(o.episode.path);
  EXPECT_TRUE(f.info().complete);
  EXPECT_EQ(f.info().ended, "error");
  std::filesystem::remove(o.episode.path);
}

}  // namespace
}  // namespace ulna::teleop
