// ulna — what a teleoperation run measured, the same in one process (`ulna run`) and across
// nodes (`ulna node control`): tracking error against the operator's targets, distances of
// the measured configuration, contacts, the controller's counters, plot series. Fed once per
// control cycle, outside the cycle's timing; report() gives the run report's common keys
// (docs/teleoperation.md).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/run_report.hpp"
#include "ulna/control/controller.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/robot.hpp"
#include "ulna/stats.hpp"

namespace ulna::teleop {

/// One cycle as the robot saw it.
struct CycleObservation {
  double t = 0.0;                ///< robot time after the cycle's step [s]
  std::span<const double> q;     ///< measured joint positions, robot order [rad]
  long self_contact_steps = 0;   ///< steps with a self-contact since the previous observation
  long table_contact_steps = 0;  ///< steps with the robot touching the table since then
  double cycle_us = 0.0;         ///< the control cycle's compute time [us]
};

class RunMetrics {
 public:
  /// `geometry` outlives the metrics; `config0` is its configuration of everything but the
  /// robot's joints (sim::default_configuration).
  /// `setup` names the arm joints (sim::RobotContext::control_setup: any robot's).
  RunMetrics(const geometry::GeometryModel& geometry, std::vector<double> config0, const control::ControlSetup& setup,
             std::size_t max_series_points = kMaxSeriesPoints);
  static constexpr std::size_t kMaxSeriesPoints = 30000;  ///< 10 min of 50 Hz points

  /// A tracker sample the operator sent for side (its pose is the wrist the robot should reach).
  void operator_sample(int side, const TrackerSample& sample);
  /// After each control cycle.
  void add(const CycleObservation& obs, const control::Controller& ctl);

  /// The report's common fields: gains, avoidance_enabled, law, duration_s, cycles, cycle_us,
  /// tracking, self_contacts, table_contacts, min_distance, avoidance, input, safe_stops,
  /// interlocks, max_command_step, nan_commands, command_faults, modes_at_end, series,
  /// thresholds, feedback; and neck, for a robot with one.
  void report(const control::Controller& ctl, RunReport& r) const;

  /// The measured configuration's geometry of the latest cycle (the viewer draws it).
  const geometry::GeometryData& actual() const noexcept { return geo_actual_; }
  long self_contact_steps() const noexcept { return self_contact_steps_; }

 private:
  struct Rms {
    double sum = 0;
    long n = 0;
    void add(double e) { sum += e * e, ++n; }
    double value() const;
  };
  const geometry::GeometryModel& geo_;
  std::array<ArmParams, 2> arms_;
  std::array<std::optional<ArmChain>, 2> chains_;  ///< arms that are not the seed's
  std::array<SeedMap, 2> seed_maps_;
  std::vector<int> robot_to_config_;
  std::vector<double> config_;
  geometry::GeometryData geo_actual_;
  std::array<std::array<int, kArmDof>, 2> arm_index_{};  ///< robot joint of each arm joint (-1: none)
  std::array<Eigen::Vector3d, 2> operator_wrist_S_{};    ///< the operator's tracker in each shoulder frame [m]
  std::array<bool, 2> have_wrist_{false, false};
  LogHistogram cycle_us_;  ///< every cycle's compute time [us], in bounded memory
  long self_contact_steps_ = 0, table_contact_steps_ = 0;
  double t_ = 0.0;
  Rms joint_rms_, joint_rms_free_, wrist_rms_, command_rms_;
  std::array<double, geometry::kCategories> min_dist_{};
  std::array<std::array<double, hand::kFingers>, 2> feedback_max_{};
  /// The report's time series, one point per window of cycles (20 at first: 50 Hz at 1 kHz).
  /// At most kMaxSeriesPoints: a longer run merges neighbouring points and doubles the window,
  /// so that memory stays bounded however long it runs.
  struct Series {
    std::vector<double> t, joint_error, cycle, scale_right, scale_left;  ///< [s], [rad], [us], [0, 1]
    std::array<std::vector<double>, geometry::kCategories> min;          ///< [m]; inf: no pair in range
    std::size_t size() const noexcept { return t.size(); }
    void halve();
  };
  std::size_t max_series_points_;
  Series series_;
  long window_cycles_ = 20;
  double window_err2_ = 0, window_cycle_ = 0;
  std::array<double, 2> window_scale_{1, 1};
  long window_n_ = 0, window_err_n_ = 0;
  std::array<double, geometry::kCategories> window_min_{};
  /// A robot with a neck: the head's target against the measured neck at 10 Hz while it
  /// follows (t, then target and measured per joint; at most kMaxNeckRows), and the RMS error.
  static constexpr std::size_t kMaxNeckRows = 36000;  ///< an hour at 10 Hz
  std::vector<std::array<double, 1 + 2 * control::kMaxNeckJoints>> neck_rows_;
  Rms neck_rms_;
  long neck_cycle_ = 0;

  /// The report's neck (the head's counters and the target against the measured neck).
  NeckReport neck_report(const control::Controller& ctl, const control::NeckSetup& neck) const;
  /// The report's series: the windows' times, errors, cycle times, scales and distances.
  SeriesReport series_report() const;
};

/// The interlock's stops, one entry per episode: when it engaged, when the commanded arm
/// motion stopped and when the measured arm joints (shoulder to wrist yaw) came to rest
/// (every one below kRestSpeed), in ms after a reference time (across nodes: the geometry node's last result,
/// the best estimate of its loss; in one process: the interlock itself); the arm speed at the
/// interlock and the largest fraction of an arm joint's effort limit used until at rest; and
/// the longest step of robot time between two cycles from the reference time until at rest (a
/// control node that was not run for a while acts on the newest state: the stop's bound holds
/// only while it runs).
class StopMeter {
 public:
  static constexpr double kRestSpeed = 0.05;  ///< [rad/s]
  /// The arm joints (shoulder to wrist yaw) and effort limits from the controller's setup.
  StopMeter(const control::ControlSetup& setup, double period);
  /// After each control cycle: whether the interlock is engaged, the reference time of its
  /// episode, the commands (robot order [rad]), the measured velocities [rad/s], the torques [N m].
  void add(double t, bool interlock, double t_ref, std::span<const double> q_cmd, std::span<const double> qd,
           std::span<const double> tau);
  /// [{reference: {interlock, commands_stopped, arms_at_rest} [ms] (null: never),
  ///   arm_speed_at_interlock_rad_s, peak_effort_fraction, longest_cycle_gap_ms}]
  nlohmann::json report(const char* reference) const;
  std::size_t episodes() const noexcept { return stops_.size(); }

 private:
  struct Stop {
    double t_ref = 0, t_interlock = -1, t_commands_stopped = -1, t_at_rest = -1, speed = 0, effort = 0, gap = 0;
  };
  double arm_speed(std::span<const double> qd) const;
  std::vector<int> arm_index_;  ///< both arms' joints, shoulder to wrist yaw (robot order)
  std::vector<double> limit_;   ///< effort limits, robot order [N m]
  std::vector<double> q_cmd_prev_;
  double period_;
  double t_prev_ = 0.0;    ///< the last cycle's robot time [s]
  bool has_prev_ = false;  ///< a cycle came before (in this timeline)
  /// The last cycle gaps longer than 1.5 periods: {robot time at their end, length} [s]
  /// (a stop's reference time can lie before its interlock).
  std::array<std::array<double, 2>, 8> gaps_{};
  std::size_t next_gap_ = 0;
  bool was_locked_ = false;
  std::vector<Stop> stops_;
};

/// {"median", "p99", "max"} of v (the report's timing and latency blocks).
Percentiles percentiles(const std::vector<double>& v);
Percentiles percentiles(const LogHistogram& h);

}  // namespace ulna::teleop
