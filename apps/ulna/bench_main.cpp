// ulna-bench — `ulna bench`: ulna measured against its peers (KDL, FCL, MuJoCo) in the same run.
// `ulna bench ...` runs this program (cmd_bench_program.cpp), so that ulna itself links no
// benchmark peer; `ulna-bench ...` is the same.
#include "cli_main.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"ulna bench: benchmarks against peer libraries, measured in one run; ratios against the peers.\n", "ulna bench"};
  app.require_subcommand(1);
  ulna::cli::register_bench(app);
  return ulna::cli::parse_and_run(app, argc, argv, "ulna bench");
}
