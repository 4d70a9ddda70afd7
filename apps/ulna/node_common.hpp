// Shared by the `ulna node` commands' parsing (the programs: src/programs/).
#pragma once

#include <CLI/CLI.hpp>

namespace ulna::cli {

/// --domain on a node command: the DDS domain id, -1 (unset) = $ULNA_DDS_DOMAIN or 0.
void add_domain_option(CLI::App& cmd, int& domain);

/// operator, control, recorder, viewer (apps/ulna/node_teleop.cpp).
void register_node_teleop(CLI::App& node);

}  // namespace ulna::cli
