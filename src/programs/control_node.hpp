// `ulna node control`: the control device as a node (docs/distributed.md): operator samples
// and robot state in, signed commands out. It wraps the same Controller and RunMetrics as
// `ulna run`; the transport is the adapter at the edge. Failure semantics:
//   geometry lost (no result for --geometry-timeout) or interference -> interlock: both arms
//     brake to rest (Controller::set_interlock); released when results return.
//   operator lost -> the Controller's stale-input handling: hold, then safe stop.
//   robot lost (no state for --robot-timeout) -> alarm event, no more commands; when states
//     return the controller re-engages from the measured position (rejoin).
#pragma once

#include <string>

#include "ulna/control/controller.hpp"

namespace ulna::programs {

struct ControlNodeOptions {
  std::string key;
  std::string model;
  std::string report_path;          // the run report (JSON); empty = stdout
  double duration = 0.0;            // [s] robot time after engaging; 0 = until the operator's end event
  double geometry_timeout = 0.005;  // [s] of control cycles without a newer geometry result -> interlock
  double stop_within = 0.02;        // [s] a lost geometry node stops the arms this soon (speed limited to it); 0 = off
  double robot_timeout = 0.05;      // [s] without a robot state -> alarm, stop commanding
  double wait = 30.0;               // [s] for the robot and the geometry node at start-up
  double operator_gone = 10.0;      // [s] without any operator sample (after the first): the run ends
  bool require_geometry = true;
  control::ControlConfig control;
  int domain = -1;
};

/// The control node until the operator's end event, its duration, an alarm or a stop signal;
/// the report to `report_path` (or stdout). Exit code: 0, 1 (a fault, or the nodes it needs
/// did not come), 128 + a stop signal.
int run_control_node(const ControlNodeOptions& o);

}  // namespace ulna::programs
