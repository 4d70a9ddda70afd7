// ulna — command-line entry point. `ulna --help` lists the commands.
#include <iostream>

#include "commands.hpp"

namespace ulna::cli {
int& exit_code() {
  static int code = 0;
  return code;
}
}  // namespace ulna::cli

int main(int argc, char** argv) {
  CLI::App app{
      "ulna: teleoperation for dual-arm robots with five-finger hands.\n"
      "From one forearm tracker per arm, ulna computes the robot's elbow first, then every\n"
      "arm joint angle in closed form; a geometric simulator checks interference and sets the\n"
      "control gains from the mass properties. Angles in radians, lengths in metres, time in s.\n\n"
      "Examples:\n"
      "  ulna run --headless --scenario cross-arms --report r.json   # the main job\n"
      "  ulna run --session data/sessions/reach_noisy.jsonl --serve   # real time, live viewer\n"
      "  echo '{\"q\": [-0.5, 0.1, 0.2, -1.2, 0.3]}' | ulna fk | ulna ik\n",
      "ulna"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "ulna 0.1.0");
  ulna::cli::register_kinematics(app);
  ulna::cli::register_bench(app);
  ulna::cli::register_glove(app);
#ifdef ULNA_HAVE_SIM
  ulna::cli::register_sim(app);
  ulna::cli::register_geometry(app);
  ulna::cli::register_run(app);
  ulna::cli::register_operator(app);
  ulna::cli::register_chain(app);
#endif
#if defined(ULNA_HAVE_SIM) && defined(ULNA_HAVE_DDS)
  ulna::cli::register_node(app);
#endif
  // Exit codes: 0 ok, 1 a failure (bad input, a run that could not be done), 2 a usage
  // error (unknown command or option, a bad option value).
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // --help and --version are not errors
  } catch (const std::exception& e) {
    std::cerr << "ulna: error: " << e.what() << "\n";
    return 1;
  }
  return ulna::cli::exit_code();
}
