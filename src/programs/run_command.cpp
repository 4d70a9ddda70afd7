#include "programs/run_command.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <iostream>
#include <thread>

#include <unistd.h>

#include "io/session_json.hpp"
#include "programs/run_summary.hpp"
#include "sim/robot_context.hpp"
#include "programs/stop_signals.hpp"
#include "programs/unitree_run.hpp"

namespace ulna::programs {
namespace {

/// With --serve, once the run is done: the page shows it finished; serve on until Ctrl-C (or
/// SIGTERM: the stop signals run_command installs for the whole run).
void serve_until_interrupted(const std::string& url) {
  std::fprintf(stderr,
               "ulna run: finished; the viewer keeps serving the finished run at %s (Ctrl-C to exit; --exit to "
               "end with the run)\n",
               url.c_str());
  while (!process_stop().requested()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
}

/// The exit code of a run by how it ended (docs/teleoperation.md, "How a run ends"): 0 its input
/// done, 1 a fault or an error, 128 + the signal when a stop signal ended it or cut its release
/// short (130 SIGINT, 143 SIGTERM).
int run_exit_code(const teleop::RunReport& report) {
  const std::string ended = report.ended.value_or("");
  if (ended == "error") {
    std::fprintf(stderr, "ulna run: error: %s (the arms held; the report written)\n", report.error.value_or("").c_str());
  }
  const nlohmann::json& u = report.section("unitree");  // another robot or controller on the robot's topics: a failed run
  if (u.is_object() && u.contains("second_writer") && u["second_writer"].is_string()) {
    std::fprintf(stderr,
                 "ulna run: ALARM: two writers at once on %s (another robot or controller on DDS domain %d): the arms "
                 "were damped\n",
                 u["second_writer"].get<std::string>().c_str(), u.value("domain", -1));
  }
  if (ended == "fault" || ended == "error") return 1;
  const int signal = process_stop().signal.load();
  const nlohmann::json& release = report.section("release");
  if (ended == "interrupted" || (release.is_string() && release.get<std::string>() == "cut short")) {
    return interrupted_exit_code(signal > 0 ? signal : SIGINT);
  }
  return 0;
}

/// With --serve: the viewer's URL kept in `url`; unless --exit, the report delivered once the
/// run is done and the finished run served until Ctrl-C (not after a stop).
void wire_serve(RunCommand& r, std::string& url, std::function<void(const teleop::RunReport&)> deliver) {
  if (r.o.serve.empty()) return;
  if (r.headless && !r.quiet) {
    std::fprintf(stderr,
                 "ulna run: --headless with --serve: the run goes as fast as it can (the page will mostly show it "
                 "finished); without --headless it runs in real time\n");
  }
  auto previous = r.o.on_serving;
  r.o.on_serving = [&url, previous](const std::string& u) {
    url = u;
    if (previous) previous(u);
  };
  if (!r.exit_when_done) {
    r.o.on_finished = [&url, deliver](const teleop::RunReport& report) {
      deliver(report);
      if (report.ended == "input_done") serve_until_interrupted(url);  // not after a stop
    };
  }
}

/// The run's callbacks as the caller gave them, put back when the run is done: those the run
/// sets capture its own locals (docs/teleoperation.md, "How a run ends").
class CallbacksRestored {
 public:
  explicit CallbacksRestored(teleop::RunOptions& o) : o_(o), on_serving_(o.on_serving), on_finished_(o.on_finished) {}
  ~CallbacksRestored() {
    o_.on_serving = std::move(on_serving_);
    o_.on_finished = std::move(on_finished_);
  }
  CallbacksRestored(const CallbacksRestored&) = delete;
  CallbacksRestored& operator=(const CallbacksRestored&) = delete;

 private:
  teleop::RunOptions& o_;
  decltype(teleop::RunOptions::on_serving) on_serving_;
  decltype(teleop::RunOptions::on_finished) on_finished_;
};

}  // namespace

int run_command(RunCommand& r) {
  const StopSignals signals;  // from here Ctrl-C (SIGINT, SIGTERM, ...) ends the run as its end does
  process_stop().reset();
  r.o.stop = &process_stop();
  if (!r.quiet) {
    std::fprintf(stderr, "ulna run: %s %s\n",
                 r.o.xr                     ? "operator"
                 : r.o.session_path.empty() ? "scenario"
                                            : "session",
                 r.o.xr                     ? "the headset (/xr)"
                 : r.o.session_path.empty() ? r.o.scenario.c_str()
                                            : r.o.session_path.c_str());
  }
  // the report goes to FILE.partial, opened before the run (a report that cannot be written
  // fails now, not after it) and renamed when it is complete (a failed run leaves an earlier
  // report as it was)
  const std::string partial = r.report + ".partial";
  std::ofstream report_file;
  if (!r.report.empty()) {
    report_file.open(partial);
    if (!report_file) throw std::runtime_error("cannot write the report " + r.report);
  }
  // the report written and summarised as soon as the run is done (with --serve, before the
  // viewer serves on)
  bool delivered = false;
  auto deliver = [&](const teleop::RunReport& typed) {
    if (delivered) return;
    delivered = true;
    const nlohmann::json report = teleop::to_json(typed);
    if (report_file.is_open()) {
      report_file << report.dump(2) << '\n';
      report_file.close();
      if (!report_file || std::rename(partial.c_str(), r.report.c_str()) != 0) {
        throw std::runtime_error("could not write the report " + r.report);
      }
    }
    if (!r.quiet) print_summary(typed);
    if (r.report.empty()) {
      if (::isatty(STDOUT_FILENO) && !r.quiet) {  // a person at a terminal: not 100 KB of JSON
        std::fprintf(stderr, "  (the full report: --report FILE, or pipe the output: ulna run ... > report.json)\n");
      } else {
        std::cout << report.dump() << std::endl;
      }
    }
  };
  std::string url;
  const CallbacksRestored restored(r.o);  // before the locals the callbacks capture go
  wire_serve(r, url, deliver);
  teleop::RunReport report;
  try {
    if (r.robot == "sim" && r.unitree_gains) simulate_unitree_gains(r);
    report = r.robot == "sim" ? teleop::run(r.o) : run_unitree(r);
  } catch (...) {
    if (report_file.is_open()) std::remove(partial.c_str());
    throw;
  }
  deliver(report);
  return run_exit_code(report);
}

void record_session(const teleop::RunOptions& o, const std::string& out) {
  Session s = teleop::load_session(o, sim::load_robot(o.model).arms);
  if (o.duration > 0) {
    std::erase_if(s.events, [&](const OperatorEvent& e) { return e.t > o.duration; });
  }
  if (out == "-") {
    io::write_session(std::cout, s);
    return;
  }
  std::ofstream f(out);
  if (!f) throw std::runtime_error("cannot write " + out);
  io::write_session(f, s);
  std::fprintf(stderr, "ulna record: %zu samples, %.2f s, to %s\n", s.events.size(), s.duration, out.c_str());
}

}  // namespace ulna::programs
