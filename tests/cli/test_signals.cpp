// How a run ends, with real processes signalled (docs/teleoperation.md, "How a run ends"):
// `ulna run` in real time stopped by SIGINT or SIGTERM 3 s into a 20 s run ends there as at its
// end — its report written and saying so, its episode closed complete and marked (read back by
// h5py, an independent reader), exit 130 / 143 — and a failed write is an error with its report;
// the DDS nodes stopped by SIGTERM write their reports and say so.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

using nlohmann::json;

std::string tmp(const std::string& name) { return ::testing::TempDir() + "/signals_" + std::to_string(::getpid()) + "_" + name; }

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// A child process, its stdout and stderr to files.
struct Process {
  pid_t pid = -1;
  std::string out, err;
  /// `ignored`: signals the child is started ignoring (as nohup, or a script's background job, starts it).
  Process(const std::vector<std::string>& argv, const std::string& name, const std::vector<int>& ignored = {})
      : out(tmp(name + ".out")), err(tmp(name + ".err")) {
    pid = ::fork();
    if (pid == 0) {
      for (const int s : ignored) ::signal(s, SIG_IGN);
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644),
                e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(o, 1);
      ::dup2(e, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::_Exit(127);
    }
  }
  /// Its exit code once it exits (-1: ended by a signal; -2: still running after `bound_s`, then
  /// killed: a bound for the test not to hang, not a measurement).
  int wait(double bound_s = 120.0) {
    const auto t0 = std::chrono::steady_clock::now();
    int status = 0;
    while (::waitpid(pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(bound_s)) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        pid = -1;
        return -2;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  ~Process() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
};

json read_json(const std::string& path) {
  std::ifstream f(path);
  if (!f) return json{{"missing", path}};
  return json::parse(f, nullptr, false);
}

/// The last line of a file as JSON (a node's report on stdout).
json last_json_line(const std::string& path) {
  std::ifstream f(path);
  std::string line, last;
  while (std::getline(f, line)) {
    if (!line.empty()) last = line;
  }
  return json::parse(last, nullptr, false);
}

/// The episode's root attributes and step count, read by h5py (Debian's python3).
json h5py_attributes(const std::string& path) {
  const std::string script = tmp("read_episode.py");
  std::ofstream(script)
      << "import h5py, json, sys\n"
         "f = h5py.File(sys.argv[1], 'r')\n"
         "a = lambda k: (f.attrs[k].decode() if isinstance(f.attrs[k], bytes) else f.attrs[k]) if k in f.attrs else None\n"
         "print(json.dumps({'complete': bool(a('complete')), 'ended': None if a('ended') is None else str(a('ended')),\n"
         "                  'steps': int(f['/timestamps'].shape[0]), 'rate_hz': float(a('rate_hz')),\n"
         "                  't0': float(f['/timestamps'][0]), 't1': float(f['/timestamps'][-1])}))\n";
  const std::string out = tmp("h5py.json");
  const int rc = std::system(("/usr/bin/python3 " + script + " " + path + " > " + out + " 2>&1").c_str());
  if (rc != 0) return json{{"h5py_failed", slurp(out)}};
  return read_json(out);
}

/// `ulna run` in real time, 20 s of the reach scenario with an episode, signalled 3 s in.
struct RealTimeRun {
  json report, episode;
  int exit_code = -3;
  std::string stderr_text;
};

RealTimeRun signal_a_real_time_run(int signal_number, const std::string& name) {
  RealTimeRun r;
  const std::string report = tmp(name + ".json"), episode = tmp(name + ".hdf5");
  std::filesystem::remove(report);
  std::filesystem::remove(episode);
  Process run({ULNA_CLI, "run", "--scenario", "reach", "--duration", "20", "--record-episode", episode, "--episode-images", "off",
               "--report", report},
              name);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ::kill(run.pid, signal_number);
  r.exit_code = run.wait();
  r.report = read_json(report);
  r.episode = h5py_attributes(episode);
  r.stderr_text = slurp(run.err);
  return r;
}

void expect_ended_by(const RealTimeRun& r, const char* signal) {
  ASSERT_TRUE(r.report.contains("ended")) << r.report.dump().substr(0, 400) << "\n" << r.stderr_text;
  EXPECT_EQ(r.report["ended"], "interrupted");
  EXPECT_EQ(r.report["signal"], signal);
  const double ran = r.report["duration_s"].get<double>();
  EXPECT_LT(ran, 19.0) << "the run ended at the signal, not at its end";
  EXPECT_EQ(r.report["mode"], "realtime");
  ASSERT_TRUE(r.episode.contains("steps")) << r.episode.dump();
  EXPECT_TRUE(r.episode["complete"].get<bool>()) << "closed complete";
  EXPECT_EQ(r.episode["ended"], "interrupted");
  // the steps cover the run up to the signal: one per 1/rate of the report's duration (and
  // the report's count of them), not the 20 s asked for
  const double covered = r.episode["steps"].get<double>() / r.episode["rate_hz"].get<double>();
  EXPECT_NEAR(covered, ran, 2.0 / r.episode["rate_hz"].get<double>());
  EXPECT_EQ(r.episode["steps"].get<long>(), r.report["episode"]["steps"].get<long>());
}

TEST(Signals, SigintEndsARealTimeRunAsItsEndWithReportAndEpisode) {
  const RealTimeRun r = signal_a_real_time_run(SIGINT, "sigint");
  EXPECT_EQ(r.exit_code, 130) << r.stderr_text;
  expect_ended_by(r, "SIGINT");
  EXPECT_NE(r.stderr_text.find("SIGINT at t = "), std::string::npos) << r.stderr_text;
}

TEST(Signals, SigtermEndsARealTimeRunAsItsEndWithReportAndEpisode) {
  const RealTimeRun r = signal_a_real_time_run(SIGTERM, "sigterm");
  EXPECT_EQ(r.exit_code, 143) << r.stderr_text;
  expect_ended_by(r, "SIGTERM");
}

// Started as nohup and a script's background job start it (SIGHUP and SIGINT ignored): the
// hangup stays ignored, SIGINT is still the stop (before, it went unheard until the run's end)
TEST(Signals, AnIgnoredHangupStaysIgnoredAnIgnoredSigintIsStillTheStop) {
  const std::string report = tmp("ignored.json");
  std::filesystem::remove(report);
  Process run({ULNA_CLI, "run", "--scenario", "reach", "--duration", "20", "--report", report, "--quiet"}, "ignored",
              {SIGHUP, SIGINT});
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ::kill(run.pid, SIGHUP);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ::kill(run.pid, SIGINT);
  EXPECT_EQ(run.wait(), 130) << slurp(run.err);
  const json r = read_json(report);
  ASSERT_TRUE(r.contains("ended")) << r.dump().substr(0, 300);
  EXPECT_EQ(r["ended"], "interrupted");
  EXPECT_EQ(r["signal"], "SIGINT") << "the hangup was not the stop";
}

// `ulna episode inspect` says how the run ended (the reader's `ended`)
TEST(Signals, EpisodeInspectSaysHowTheRunEnded) {
  const std::string report = tmp("inspect.json"), episode = tmp("inspect.hdf5");
  Process run({ULNA_CLI, "run", "--headless", "--scenario", "reach", "--duration", "0.5", "--record-episode", episode,
               "--episode-images", "off", "--report", report, "--quiet"},
              "inspect_run");
  ASSERT_EQ(run.wait(), 0) << slurp(run.err);
  EXPECT_EQ(read_json(report)["ended"], "input_done");
  Process in({ULNA_CLI, "episode", "inspect", episode, "--json"}, "inspect");
  ASSERT_EQ(in.wait(), 0) << slurp(in.err);
  const json summary = json::parse(slurp(in.out), nullptr, false);
  ASSERT_TRUE(summary.is_object()) << slurp(in.out);
  EXPECT_EQ(summary["ended"], "input_done");
  Process text({ULNA_CLI, "episode", "inspect", episode}, "inspect_text");
  ASSERT_EQ(text.wait(), 0);
  EXPECT_NE(slurp(text.out).find("the run ended: input_done"), std::string::npos) << slurp(text.out);
}

// a file the run cannot write (the session record on a full device): an error naming it, exit
// 1, and the report still written, saying so
TEST(Signals, AFailedWriteIsAnErrorAndTheReportIsWritten) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full here";
  const std::string report = tmp("full.json");
  std::filesystem::remove(report);
  Process run({ULNA_CLI, "run", "--headless", "--scenario", "reach", "--duration", "0.5", "--record", "/dev/full", "--report",
               report, "--quiet"},
              "full");
  EXPECT_EQ(run.wait(), 1);
  const json r = read_json(report);
  ASSERT_TRUE(r.contains("ended")) << r.dump().substr(0, 300) << "\n" << slurp(run.err);
  EXPECT_EQ(r["ended"], "error");
  EXPECT_NE(r["error"].get<std::string>().find("/dev/full"), std::string::npos) << r["error"];
  EXPECT_NE(slurp(run.err).find("/dev/full"), std::string::npos) << slurp(run.err);
}

// The DDS nodes that serve until stopped: a stop signal ends them with their report, exit 0
// (their normal end, docs/distributed.md, "How a node ends"), the report saying how.
TEST(Signals, ARobotNodeStoppedBySigtermWritesItsReport) {
  const std::string key = tmp("robot.key");
  std::filesystem::remove(key);
  Process keygen({ULNA_CLI, "node", "keygen", key}, "keygen");
  ASSERT_EQ(keygen.wait(), 0);
  const std::string domain = std::to_string(180 + ::getpid() % 40);
  Process robot({ULNA_CLI, "node", "robot", "--key", key, "--domain", domain}, "robot_node");
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ::kill(robot.pid, SIGTERM);
  EXPECT_EQ(robot.wait(), 0) << slurp(robot.err);
  const json r = last_json_line(robot.out);
  ASSERT_TRUE(r.is_object()) << slurp(robot.out);
  EXPECT_EQ(r["node"], "robot");
  EXPECT_EQ(r["ended"], "interrupted");
  EXPECT_EQ(r["signal"], "SIGTERM");
}

// The control node works to an end of its own (the session's): stopped by SIGTERM (here while
// it waits for its robot) it writes its report and exits 143, as `ulna run` does
TEST(Signals, AControlNodeStoppedBySigtermWritesItsReportAndExits143) {
  const std::string key = tmp("control.key"), report = tmp("control.json");
  std::filesystem::remove(key);
  std::filesystem::remove(report);
  Process keygen({ULNA_CLI, "node", "keygen", key}, "control_keygen");
  ASSERT_EQ(keygen.wait(), 0);
  const std::string domain = std::to_string(100 + ::getpid() % 40);
  Process control({ULNA_CLI, "node", "control", "--key", key, "--report", report, "--domain", domain}, "control_node");
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ::kill(control.pid, SIGTERM);
  EXPECT_EQ(control.wait(), 143) << slurp(control.err);
  const json r = read_json(report);
  ASSERT_TRUE(r.contains("ended")) << r.dump().substr(0, 300) << slurp(control.err);
  EXPECT_EQ(r["ended"], "interrupted");
  EXPECT_EQ(r["signal"], "SIGTERM");
}

TEST(Signals, ARecorderNodeStoppedBySigintClosesItsEpisodeMarked) {
  const std::string session = tmp("recorder.jsonl"), episode = tmp("recorder.hdf5");
  std::filesystem::remove(episode);
  const std::string domain = std::to_string(140 + ::getpid() % 40);
  Process rec({ULNA_CLI, "node", "recorder", session, "--record-episode", episode, "--no-episode-images", "--domain", domain},
              "recorder_node");
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ::kill(rec.pid, SIGINT);
  EXPECT_EQ(rec.wait(), 0) << slurp(rec.err);
  const json r = last_json_line(rec.out);
  ASSERT_TRUE(r.is_object()) << slurp(rec.out) << slurp(rec.err);
  EXPECT_EQ(r["ended"], "interrupted");
  EXPECT_EQ(r["signal"], "SIGINT");
  const std::string script = tmp("recorder_attrs.py"), out = tmp("recorder_attrs.json");
  std::ofstream(script) << "import h5py, sys\nf = h5py.File(sys.argv[1], 'r')\n"
                           "e = f.attrs['ended']\nprint(bool(f.attrs['complete']), e.decode() if isinstance(e, bytes) else e)\n";
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script + " " + episode + " > " + out + " 2>&1").c_str()), 0) << slurp(out);
  EXPECT_EQ(slurp(out), "True interrupted\n");
}

}  // namespace
