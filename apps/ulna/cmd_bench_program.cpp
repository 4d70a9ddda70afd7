// `ulna bench ...`: runs the benchmark program, ulna-bench, beside this one (bench_main.cpp),
// with the same arguments: the peers it measures against (KDL, FCL) are not linked into ulna.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"

namespace ulna::cli {
namespace {

/// The benchmark program: ulna-bench in the directory of the running ulna.
std::filesystem::path bench_program() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("ulna bench: cannot find where ulna runs from (/proc/self/exe: " + ec.message() + ")");
  return self.parent_path() / "ulna-bench";
}

/// Replaces this process with ulna-bench and `args`: its output, its exit code. Returns only
/// when that cannot be done (throws, naming the program and why).
[[noreturn]] void run_bench_program(const std::vector<std::string>& args) {
  const std::filesystem::path program = bench_program();
  std::vector<std::string> words{"ulna-bench"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  ::execv(program.c_str(), argv.data());
  throw std::runtime_error("ulna bench: the benchmarks are the program " + program.string() + ", which could not be run (" +
                           std::strerror(errno) + "; build or install it with ulna)");
}

}  // namespace

void register_bench_program(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "benchmarks against peer libraries, measured in one run (ik, sim, geometry, cycle)");
  bench->prefix_command();  // every word after `bench` is the benchmark program's
  bench->set_help_flag();   // its --help too: it lists the benchmarks and their options
  bench->allow_extras();
  bench->callback([bench] { run_bench_program(bench->remaining()); });
}

}  // namespace ulna::cli
