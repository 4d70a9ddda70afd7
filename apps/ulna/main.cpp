// ulna — command-line entry point. `ulna --help` lists the commands.
#include "cli_main.hpp"
#include "commands.hpp"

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
  ulna::cli::register_bench_program(app);
  ulna::cli::register_glove(app);
#ifdef ULNA_HAVE_SIM
  ulna::cli::register_sim(app);
  ulna::cli::register_geometry(app);
  ulna::cli::register_run(app);
  ulna::cli::register_operator(app);
  ulna::cli::register_chain(app);
  ulna::cli::register_episode(app);
#endif
#if defined(ULNA_HAVE_SIM) && defined(ULNA_HAVE_DDS)
  ulna::cli::register_node(app);
  ulna::cli::register_unitree(app);
#endif
  return ulna::cli::parse_and_run(app, argc, argv, "ulna");
}
