// ulna — the control node's supervision as plain code with plain data: no DDS, no threads, no
// clock of its own (docs/distributed.md, "Failure semantics").
//
// Each iteration of the control node gives the supervisor what arrived since the last one and
// the node's monotonic time; it answers what to do: wait, engage (or rejoin) the controller,
// run one control cycle on the robot state with a control-clock time and the interlock on or
// off, or end the run; and which events to publish. Failure semantics:
//   - geometry lost: no newer result for geometry_timeout of control cycles (counted in robot
//     states acted on, so that a stall of the whole host is not a lost node), or results four
//     times that far behind the states -> interlock; released when newer results return;
//   - interference reported -> interlock, released with the next clear result;
//   - robot lost: no state for robot_timeout -> an alarm, no cycle; when states return the
//     controller re-engages from the measured position (rejoin) and the control clock goes on;
//   - operator lost: no sample for operator_gone (after its first, or its hello) -> the run ends;
//   - the operator's end event, or duration of robot time after engaging -> the run ends.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>

namespace ulna::nodes {

struct SupervisorConfig {
  double period = 0.001;            ///< the control period [s]
  double geometry_timeout = 0.005;  ///< control cycles without a newer geometry result -> interlock [s]
  double robot_timeout = 0.05;      ///< without a robot state -> alarm [s]
  double operator_gone = 10.0;      ///< without an operator sample (after the first) -> the run ends [s]
  double wait = 30.0;               ///< at start-up, for the robot's state and the geometry node [s]
  double duration = 0.0;            ///< robot time after engaging; 0 = until the operator's end event [s]
  bool require_geometry = true;     ///< false: no geometry node (no watchdog)
};

/// What arrived since the last step, and the time now.
struct SupervisorInput {
  double now = 0.0;  ///< the node's monotonic clock [s]
  // the newest robot state, if one arrived
  bool state = false;
  bool state_sized = true;  ///< its vectors have the robot's joint count
  std::uint64_t state_seq = 0;
  double state_t = 0.0;                                           ///< the robot's own time [s]
  std::uint64_t self_contact_steps = 0, table_contact_steps = 0;  ///< the robot's cumulative counts
  // geometry results
  int results = 0;               ///< how many arrived
  std::uint64_t result_seq = 0;  ///< the newest one's robot-state sequence number
  bool interference = false;     ///< the last one's verdict
  int interference_results = 0;  ///< of them, how many reported interference
  // the operator
  bool operator_sample = false;           ///< a tracker sample arrived
  bool operator_end = false;              ///< its end event
  std::string operator_hello;             ///< a hello event's id ("": none)
  std::string operator_start;             ///< a start event's scenario ("": none)
  bool operator_writers_matched = false;  ///< its sample writers are matched here
};

struct SupervisorEvent {
  std::string kind;  ///< engaged, rejoin, alarm, operator_ready, operator_gone, interlock, interlock_released
  std::string text;
};

struct SupervisorOutput {
  enum class Action : std::uint8_t {
    kWait,    ///< nothing to do this time
    kCycle,   ///< run one control cycle on the state (after engage/reengage when set)
    kDone,    ///< the run is over
    kFailed,  ///< start-up failed (`failure` says why)
  };
  Action action = Action::kWait;
  bool engage = false;                                   ///< reset the controller at the state's position first
  bool reengage = false;                                 ///< reengage it (a robot that came back) first
  double t = 0.0;                                        ///< the control clock for this cycle [s]
  bool interlock = false;                                ///< the controller's interlock for this cycle
  long self_contact_steps = 0, table_contact_steps = 0;  ///< steps with contacts since the last cycle
  double t_last_result = 0.0;  ///< control time of the last geometry result (an interlock's reference) [s]
  std::array<SupervisorEvent, 4> events{};
  int event_count = 0;
  std::string failure;
};

/// Counts for the run's report.
struct SupervisorCounts {
  std::uint64_t state_malformed = 0, states_missed = 0, robot_lost = 0, robot_rejoins = 0;
  std::uint64_t geometry_results = 0, geometry_interference = 0, interlock_releases = 0;
  double geometry_max_gap_s = 0.0, state_max_gap_s = 0.0;  ///< the longest silences while engaged [s]
};

class ControlSupervisor {
 public:
  explicit ControlSupervisor(const SupervisorConfig& config);
  /// One iteration; `in.now` never decreases.
  SupervisorOutput step(const SupervisorInput& in);

  const SupervisorCounts& counts() const noexcept { return counts_; }
  bool engaged() const noexcept { return engaged_; }
  bool robot_alarm() const noexcept { return robot_alarm_; }
  const std::string& scenario() const noexcept { return scenario_; }

 private:
  void event(SupervisorOutput& out, const char* kind, const std::string& text) const;
  void take_results(const SupervisorInput& in);
  void take_operator(const SupervisorInput& in);
  void starting(const SupervisorInput& in, SupervisorOutput& out);
  bool watchdog(const SupervisorInput& in, double t, SupervisorOutput& out);

  SupervisorConfig c_;
  SupervisorCounts counts_;
  long lag_limit_;  ///< geometry_timeout in control cycles
  bool started_ = false, have_state_ = false, have_geometry_ = false, t0_set_ = false;

 public:
  bool started() const noexcept { return started_; }

 private:
  double t0_ = 0.0;  ///< when start-up began (the node's clock)
  bool engaged_ = false, robot_alarm_ = false, end_seen_ = false, interference_ = false, interlock_ = false;
  bool fresh_result_ = false, have_sample_time_ = false;
  double last_state_ = 0.0, last_geometry_ = 0.0, last_sample_ = 0.0;  ///< the node's clock [s]
  std::uint64_t result_seq_ = 0, last_state_seq_ = 0, self_prev_ = 0, table_prev_ = 0;
  long unanswered_ = 0;  ///< cycles since the last newer result
  double t_engage_ = 0.0, t_end_ = std::numeric_limits<double>::infinity(), t_offset_ = 0.0, t_prev_ = 0.0;
  double t_last_result_ = 0.0;
  std::string operator_hello_, scenario_ = "(operator)";
};

}  // namespace ulna::nodes
