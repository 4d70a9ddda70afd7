// `ulna unitree check`: the read-only preflight against a Unitree robot or a simulator behind
// Unitree's interface (docs/unitree.md, "Bringing up a real G1 or H1"). The logic is
// src/unitree/preflight.cpp; this parses and wires.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "dds/endpoint.hpp"
#include "unitree/preflight.hpp"

namespace ulna::cli {

namespace {

struct CheckCli {
  std::string robot = "unitree-hg";
  int domain = -1;
  double listen = 2.0;
  double switcher_timeout = 2.0;
  bool json = false;
};

int run_check(const CheckCli& c) {
  unitree::PreflightOptions o;
  o.family = c.robot == "unitree-go" ? unitree::Family::kGo : unitree::Family::kHg;
  o.domain = c.domain >= 0 ? c.domain : dds::default_domain();
  o.listen = c.listen;
  o.switcher_timeout = c.switcher_timeout;
  std::fprintf(stderr, "ulna unitree check: listening on DDS domain %d for %.1f s (read-only: no command is written)\n", o.domain,
               o.listen);
  const nlohmann::json r = unitree::preflight(o);
  if (c.json) std::cout << r.dump() << std::endl;
  std::fputs(unitree::preflight_text(r).c_str(), c.json ? stderr : stdout);
  return r["ready"].get<bool>() ? 0 : 1;
}

}  // namespace

void register_unitree(CLI::App& app) {
  static CheckCli c;
  auto* u = app.add_subcommand("unitree", "Unitree robots: the preflight before ulna drives one (docs/unitree.md)");
  u->require_subcommand(1);
  auto* check =
      u->add_subcommand("check", "read-only preflight: the robot's topics, states, motors, locomotion mode; ready or not");
  check->footer(
      "Joins the DDS domain, lists the Unitree topics discovered, listens to rt/lowstate (family,\n"
      "rate, CRCs, mode_machine, each motor's position, temperature and state bits), asks the\n"
      "motion switcher for the locomotion mode (CheckMode only) and reads the arm_sdk weight if\n"
      "someone writes it. Writes no command. Exit 0: ready; 1: not ready (each reason listed).\n"
      "Example: ulna unitree check --domain 0");
  check->add_option("--robot", c.robot, "unitree-hg (G1) or unitree-go (H1): the messages expected")
      ->check(one_of({"unitree-hg", "unitree-go"}))
      ->capture_default_str();
  check->add_option("--domain", c.domain, "the robot's DDS domain (default: $ULNA_DDS_DOMAIN or 0)")->check(CLI::Range(0, 232));
  check->add_option("--listen", c.listen, "how long to listen to rt/lowstate [s]")
      ->check(finite_number(0.0, true, 60.0))
      ->capture_default_str();
  check->add_option("--switcher-timeout", c.switcher_timeout, "how long to wait for the motion switcher's answer [s]")
      ->check(finite_number(0.0, true, 60.0))
      ->capture_default_str();
  check->add_flag("--json", c.json, "the findings as one JSON line on stdout (the text goes to stderr)");
  check->callback([] { exit_code() = run_check(c); });
}

}  // namespace ulna::cli
