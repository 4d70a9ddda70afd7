// ulna — `ulna unitree check`: a read-only preflight against a Unitree robot (or a simulator
// behind Unitree's interface) before ulna drives it (docs/unitree.md, "Bringing up a real G1 or
// H1"). It joins the DDS domain, lists the Unitree topics discovered (who writes rt/lowstate,
// who reads rt/arm_sdk, rt/lowcmd and the Dex3 commands), listens to rt/lowstate (the message
// family, the rate, the CRCs, mode_machine, each motor's position, temperature and state bits),
// asks the motion switcher for the locomotion mode, reads the arm_sdk weight if someone writes
// it, and says "ready" or exactly what is not. It creates no writer on a command topic and
// writes nothing but the motion switcher's CheckMode request.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "unitree/supervisor.hpp"

namespace ulna::unitree {

struct PreflightOptions {
  Family family = Family::kHg;  ///< the messages expected (hg: G1, go: H1)
  int domain = 0;
  double listen = 2.0;            ///< [s] listening to rt/lowstate (and discovery)
  double switcher_timeout = 2.0;  ///< [s] the motion switcher's CheckMode
  double min_rate = 400.0;        ///< [Hz] fewer states than this is not ready (the robot's is 500)
  std::uint32_t motor_fault_mask = SupervisorConfig{}.motor_fault_mask;  ///< hg motorstate bits that are faults
};

/// The preflight's findings as JSON: "topics", "lowstate" (family, states, rate_hz, crc_bad,
/// mode_machine, motors), "locomotion", "arm_sdk_weight", "notes" (what is worth knowing but
/// does not stop a run), "not_ready" (each thing that does) and "ready".
nlohmann::json preflight(const PreflightOptions& o);

/// The findings for a person: one line per finding, then "ready" or "NOT READY: ...".
std::string preflight_text(const nlohmann::json& r);

}  // namespace ulna::unitree
