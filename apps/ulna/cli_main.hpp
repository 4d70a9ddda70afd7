// The `ulna` programs' entry: `ulna` itself (main.cpp) and its benchmarks, `ulna bench`
// (bench_main.cpp, the program ulna-bench that `ulna bench` runs).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace ulna::cli {

/// Parses the command line into `app` and runs the command's callback. A command that is not
/// one of `program`'s ("ulna", "ulna bench") is explained with the nearest and the list.
/// Returns the exit code: 0 ok, 1 a failure, 2 a usage error, else what the command set.
int parse_and_run(CLI::App& app, int argc, char** argv, const std::string& program);

}  // namespace ulna::cli
