// Shared by the `ulna node` commands: the stop flag set by SIGINT/SIGTERM.
#pragma once

#include <csignal>

#include <CLI/CLI.hpp>

namespace ulna::cli {

/// Set by SIGINT / SIGTERM once install_stop_handlers() ran; nodes poll it.
extern volatile std::sig_atomic_t g_node_stop;
void install_stop_handlers();

/// --domain on a node command: the DDS domain id, -1 (unset) = $ULNA_DDS_DOMAIN or 0.
void add_domain_option(CLI::App& cmd, int& domain);
/// The domain a node joins: `option` if set, else $ULNA_DDS_DOMAIN or 0.
int node_domain(int option);

/// operator, control, recorder, viewer (apps/ulna/node_teleop.cpp).
void register_node_teleop(CLI::App& node);

}  // namespace ulna::cli
