// Shared by the `ulna node` commands: the stop flag set by SIGINT/SIGTERM.
#pragma once

#include <csignal>

#include <CLI/CLI.hpp>

namespace ulna::cli {

/// Set by SIGINT / SIGTERM once install_stop_handlers() ran; nodes poll it.
extern volatile std::sig_atomic_t g_node_stop;
void install_stop_handlers();

/// operator, control, recorder (apps/ulna/node_teleop.cpp).
void register_node_teleop(CLI::App& node);

}  // namespace ulna::cli
