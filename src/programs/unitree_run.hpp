// `ulna run --robot unitree-hg|unitree-go` (docs/unitree.md): the loop on a robot behind
// Unitree's low-level interface, its gains within what Unitree's own clients send, the
// locomotion controller's gate for rt/lowcmd, the arms released however the run ends.
#pragma once

#include "programs/run_command.hpp"
#include "teleop/run_report.hpp"

namespace ulna::programs {

/// The run on the robot (hg: G1, go: H1), in real time at its 500 Hz; the arm_sdk weight ramped
/// out at the end; the report with its `unitree` and `release`. Throws when the build has no
/// Fast DDS, or when the robot does not answer or refuses (the arms released all the same).
teleop::RunReport run_unitree(RunCommand& r);
/// --unitree-gains on the simulated robot: the law capped as on the real robot's motors.
void simulate_unitree_gains(RunCommand& r);

}  // namespace ulna::programs
