#include "programs/node_common.hpp"

#include <fstream>
#include <iostream>
#include <stdexcept>

#include "dds/endpoint.hpp"
#include "programs/stop_signals.hpp"
#include "teleop/run_metrics.hpp"

namespace ulna::programs {

std::atomic<int>& g_node_stop = process_stop().count;

void install_stop_handlers() {
  static const StopSignals signals;  // for the rest of the process: a node ends when its loop sees the request
}

void mark_node_end(nlohmann::json& report, bool fault, bool interrupted) {
  report["ended"] = fault ? "fault" : interrupted ? "interrupted" : "input_done";
  if (!fault && interrupted) report["signal"] = signal_name(process_stop().signal.load());
}

void mark_node_end(teleop::RunReport& report, bool fault, bool interrupted) {
  report.ended = fault ? "fault" : interrupted ? "interrupted" : "input_done";
  if (!fault && interrupted) report.signal = signal_name(process_stop().signal.load());
}

int node_exit_code(bool fault, bool interrupted) {
  if (fault) return 1;
  return interrupted ? interrupted_exit_code(process_stop().signal.load()) : 0;
}

int node_domain(int option) { return option >= 0 ? option : dds::default_domain(); }

double seconds_since(NodeClock::time_point t) { return std::chrono::duration<double>(NodeClock::now() - t).count(); }

msg::Event make_event(std::uint64_t seq, double t, const char* node, const std::string& kind, const std::string& text) {
  msg::Event e;
  e.seq(seq);
  e.t_s(t);
  e.node(node);
  e.kind(kind.substr(0, 32));
  e.text(text.substr(0, 256));
  return e;
}

void write_report(const nlohmann::json& report, const std::string& path) {
  const std::string text = report.dump(2);
  if (path.empty()) {
    std::cout << text << std::endl;
    return;
  }
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << text << '\n';
}

nlohmann::json percentiles_us(const LogHistogram& h_us) {
  nlohmann::json p = teleop::to_json(teleop::percentiles(h_us));
  p["samples"] = h_us.count();
  return p;
}

}  // namespace ulna::programs
