// Sub-command registration for the `ulna` CLI. Each command is a thin shell over the library.
#pragma once

#include <CLI/CLI.hpp>

namespace ulna::cli {

void register_kinematics(CLI::App& app);  // ik, fk
void register_bench(CLI::App& app);       // bench ik
void register_glove(CLI::App& app);       // glove layouts|synth|calibrate|map
void register_sim(CLI::App& app);         // sim, snapshot, bench sim (needs MuJoCo)
void register_geometry(CLI::App& app);    // mass, check, bench geometry (needs MuJoCo)
void register_run(CLI::App& app);         // run, record (needs MuJoCo)
void register_operator(CLI::App& app);    // calibrate, retarget, import-bvh (needs MuJoCo)
void register_node(CLI::App& app);        // node keygen|robot (needs Fast DDS and MuJoCo)

/// Exit code a command asks main() to return (set by the command's callback).
int& exit_code();

}  // namespace ulna::cli
