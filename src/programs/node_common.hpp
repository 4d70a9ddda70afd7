// Shared by the node programs (`ulna node ...`, docs/distributed.md): the stop request set by
// SIGINT/SIGTERM (and SIGHUP, SIGQUIT), how a node says it ended ("How a node ends"), the DDS
// domain it joins, and the small pieces every node's report and events are made of.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "teleop/run_report.hpp"
#include "ulna/stats.hpp"
#include "ulna_msgs.h"

namespace ulna::programs {

using NodeClock = std::chrono::steady_clock;

/// The stop signals received once install_stop_handlers() ran (the process's StopRequest,
/// stop_signals.hpp); nodes poll it.
extern std::atomic<int>& g_node_stop;
/// The stop signals as the node's stop request, for the rest of the process.
void install_stop_handlers();
/// A node's report says how it ended: `ended` "fault" (an alarm), "interrupted" by a stop
/// signal (the first one's name in `signal`), else "input_done" (its duration or its session's end).
void mark_node_end(nlohmann::json& report, bool fault, bool interrupted);
void mark_node_end(teleop::RunReport& report, bool fault, bool interrupted);
/// The exit code of a node that works to an end of its own (control, operator): 1 after a
/// fault, 128 + the signal that stopped it (130 SIGINT, 143 SIGTERM), else 0.
int node_exit_code(bool fault, bool interrupted);
/// The domain a node joins: `option` if set (>= 0), else $ULNA_DDS_DOMAIN or 0.
int node_domain(int option);

/// [s] since `t` on the monotonic clock.
double seconds_since(NodeClock::time_point t);
/// One event of a node (kind cut to 32 characters, text to 256: the message's bounds).
msg::Event make_event(std::uint64_t seq, double t, const char* node, const std::string& kind, const std::string& text);
/// A node's report: to the file, or stdout when `path` is empty; throws when it cannot be written.
void write_report(const nlohmann::json& report, const std::string& path);
/// A latency histogram [us] as the report's percentiles and its sample count.
nlohmann::json percentiles_us(const LogHistogram& h_us);

}  // namespace ulna::programs
