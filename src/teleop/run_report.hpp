// ulna — the run report (docs/teleoperation.md, "The run report"), as one typed struct: what
// ran, how its loop went and what the run measured (RunMetrics, the interlock's stops, the
// objects). The taps and programs that add their own parts (the headset's `xr`, the episode's
// `episode`, Unitree's `unitree`, a node's `nodes`, ...) keep them as sections of their own,
// named and documented by their writers: the core knows no tap.
//
// One serialiser (run_report.cpp) writes the file and reads it back: every reader (the summary,
// `ulna report --compare` and `--html`, the tests) reads this struct, not keys. Reading is
// tolerant of what a report may lack (an older ulna's, a node's): a field it does not have is
// empty (std::optional), never a default that looks measured; a field of the wrong type is an
// error naming it. A field that is present but null in the file (a count the robot does not
// measure, a distance with no pair in range, a time that never came) is a Nullable.
//
// Each struct lists its fields once, in fields(): the serialiser walks that list, and so can
// any reader that wants every field of a part (report_compare.cpp does, field by field).
#pragma once

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

namespace ulna::teleop {

/// A value the file holds as null when there is none (not measured, never reached).
template <class T>
using Nullable = std::optional<T>;

/// A number of the report's, NaN where it has none (absent, or null: the file's null of a plain
/// number reads as NaN, and a non-finite number is written as null).
inline double value_or_nan(const std::optional<double>& v) noexcept { return v ? *v : std::numeric_limits<double>::quiet_NaN(); }
inline double value_or_nan(const std::optional<Nullable<double>>& v) noexcept {
  return v && *v ? **v : std::numeric_limits<double>::quiet_NaN();
}

/// A distribution's median, 99th percentile and maximum (null: no sample).
struct Percentiles {
  std::optional<Nullable<double>> median, p99, max;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("median", s.median), v("p99", s.p99), v("max", s.max);
  }
};

/// The scheduled law per unit inertia, as run.
struct LawReport {
  std::optional<double> bandwidth_hz, damping_ratio;  ///< [Hz], []
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("bandwidth_hz", s.bandwidth_hz), v("damping_ratio", s.damping_ratio);
  }
};

/// RMS errors against the operator's targets (0 without a sample).
struct TrackingReport {
  std::optional<double> joint_rms_rad, joint_rms_free_rad, command_rms_rad, wrist_pos_rms_m;  ///< [rad], [rad], [rad], [m]
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("joint_rms_rad", s.joint_rms_rad), v("joint_rms_free_rad", s.joint_rms_free_rad);
    v("command_rms_rad", s.command_rms_rad), v("wrist_pos_rms_m", s.wrist_pos_rms_m);
  }
};

/// The smallest distance of the measured configuration per pair category [m] (null: no pair
/// came within range).
struct DistanceReport {
  std::optional<Nullable<double>> arm_arm, arm_hand, hand_hand, body;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("arm_arm", s.arm_arm), v("arm_hand", s.arm_hand), v("hand_hand", s.hand_hand), v("body", s.body);
  }
};

/// The avoidance's stop episodes and the cycles it slowed or stopped the arms.
struct AvoidanceReport {
  std::optional<long> stops, slowed_cycles, stopped_cycles;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("stops", s.stops), v("slowed_cycles", s.slowed_cycles), v("stopped_cycles", s.stopped_cycles);
  }
};

/// The operator input's counters: samples taken and rejected, and why (docs/hardening.md).
struct InputReport {
  std::optional<long> samples, rejected, invalid, outside_workspace, jumps, reanchors, frozen, stale_holds;
  std::optional<long> glove_rejected, glove_invalid, glove_outside, glove_jumps, glove_frozen, glove_dropouts;
  std::optional<long> robot_state_invalid, head_rejected, rejected_total;
  std::optional<long> session_lines, session_lines_skipped;
  std::optional<std::vector<std::string>> session_skip_reasons;  ///< the first reasons (bounded by the session reader)
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("samples", s.samples), v("rejected", s.rejected), v("invalid", s.invalid), v("outside_workspace", s.outside_workspace);
    v("jumps", s.jumps), v("reanchors", s.reanchors), v("frozen", s.frozen), v("stale_holds", s.stale_holds);
    v("glove_rejected", s.glove_rejected), v("glove_invalid", s.glove_invalid), v("glove_outside", s.glove_outside);
    v("glove_jumps", s.glove_jumps), v("glove_frozen", s.glove_frozen), v("glove_dropouts", s.glove_dropouts);
    v("robot_state_invalid", s.robot_state_invalid), v("head_rejected", s.head_rejected);
    v("rejected_total", s.rejected_total), v("session_lines", s.session_lines);
    v("session_lines_skipped", s.session_lines_skipped), v("session_skip_reasons", s.session_skip_reasons);
  }
};

/// The largest change of one joint's command between two cycles.
struct CommandStepReport {
  std::optional<double> rad, nm;  ///< [rad], [N m]
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("rad", s.rad), v("nm", s.nm);
  }
};

/// Each arm's mode when the run ended ("tracking", "holding", "safe_stop", ...).
struct ModesReport {
  std::optional<std::string> right, left;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("right", s.right), v("left", s.left);
  }
};

/// The avoidance's distances [m]: stop below d_stop, slow below d_slow.
struct ThresholdsReport {
  std::optional<double> d_stop, d_slow;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("d_stop", s.d_stop), v("d_slow", s.d_slow);
  }
};

/// The largest force-feedback level of each finger of one hand [0, 255].
struct FingersReport {
  std::optional<double> thumb, index, middle, ring, little;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("thumb", s.thumb), v("index", s.index), v("middle", s.middle), v("ring", s.ring), v("little", s.little);
  }
};
struct FeedbackReport {
  std::optional<FingersReport> right, left;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("right", s.right), v("left", s.left);
  }
};

/// A robot with a neck: the head's counters and its target against the measured neck.
struct NeckReport {
  std::optional<std::vector<std::string>> joints;
  std::optional<long> head_samples, head_rejected, head_invalid, head_outside, head_jumps, head_frozen, head_dropouts;
  std::optional<bool> following_at_end;
  std::optional<double> residual_rad;
  std::optional<Nullable<double>> rms_rad;  ///< null: never followed
  /// At 10 Hz while it follows: [t [s], target per joint [rad], measured per joint [rad]].
  std::optional<std::vector<std::tuple<double, std::vector<double>, std::vector<double>>>> t_target_actual;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("joints", s.joints), v("head_samples", s.head_samples), v("head_rejected", s.head_rejected);
    v("head_invalid", s.head_invalid), v("head_outside", s.head_outside), v("head_jumps", s.head_jumps);
    v("head_frozen", s.head_frozen), v("head_dropouts", s.head_dropouts), v("following_at_end", s.following_at_end);
    v("residual_rad", s.residual_rad), v("rms_rad", s.rms_rad), v("t_target_actual", s.t_target_actual);
  }
};

/// The plots' time series, one point per window of cycles (RunMetrics).
struct SeriesReport {
  std::optional<std::vector<double>> t, joint_error_rad, cycle_us, scale_right, scale_left;         ///< [s], [rad], [us], [0, 1]
  std::optional<std::vector<Nullable<double>>> min_arm_arm, min_arm_hand, min_hand_hand, min_body;  ///< [m]; null: none in range
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("t", s.t), v("joint_error_rad", s.joint_error_rad), v("cycle_us", s.cycle_us);
    v("scale_right", s.scale_right), v("scale_left", s.scale_left), v("min_arm_arm", s.min_arm_arm);
    v("min_arm_hand", s.min_arm_hand), v("min_hand_hand", s.min_hand_hand), v("min_body", s.min_body);
  }
};

/// One interlock's stop, in ms after the interlock engaged (null: never came).
struct StopTimesReport {
  std::optional<Nullable<double>> interlock, commands_stopped, arms_at_rest;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("interlock", s.interlock), v("commands_stopped", s.commands_stopped), v("arms_at_rest", s.arms_at_rest);
  }
};
struct InterlockStopReport {
  std::optional<StopTimesReport> after_interlock_ms;
  std::optional<double> arm_speed_at_interlock_rad_s, peak_effort_fraction, longest_cycle_gap_ms;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("after_interlock_ms", s.after_interlock_ms), v("arm_speed_at_interlock_rad_s", s.arm_speed_at_interlock_rad_s);
    v("peak_effort_fraction", s.peak_effort_fraction), v("longest_cycle_gap_ms", s.longest_cycle_gap_ms);
  }
};

/// A scene object: how high it was lifted and how long it was held off the table.
struct ObjectReport {
  std::optional<double> max_lift_m, held_s;
  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("max_lift_m", s.max_lift_m), v("held_s", s.held_s);
  }
};

/// The run report.
struct RunReport {
  // what ran
  std::optional<std::string> scenario;  ///< the scenario's name, the session's path or "xr"
  std::optional<std::string> model;     ///< the robot's description
  // how the loop went (finish_report)
  std::optional<std::string> mode;              ///< "headless" or "realtime"
  std::optional<double> wall_s;                 ///< [s]
  std::optional<long> deadline_misses;          ///< real time: periods the cycle overran
  std::optional<std::string> loop_priority;     ///< real time: the loop thread's priority
  std::optional<std::string> ended;             ///< how the run ended (RunEnd)
  std::optional<Nullable<std::string>> signal;  ///< interrupted: the signal's name (null: none)
  std::optional<std::string> error;             ///< ended "error": what went wrong
  // the controller as run
  std::optional<std::string> gains;  ///< "scheduled" or "fixed"
  std::optional<bool> avoidance_enabled;
  std::optional<LawReport> law;
  std::optional<ThresholdsReport> thresholds;
  // what it measured
  std::optional<double> duration_s;  ///< the robot's time [s]
  std::optional<long> cycles;
  std::optional<Percentiles> cycle_us;  ///< the cycle's compute time [us]
  std::optional<TrackingReport> tracking;
  std::optional<Nullable<long>> self_contacts, table_contacts;  ///< steps in contact (null: the robot does not measure them)
  std::optional<DistanceReport> min_distance;
  std::optional<AvoidanceReport> avoidance;
  std::optional<InputReport> input;
  std::optional<long> safe_stops, interlocks, nan_commands, command_faults;
  std::optional<CommandStepReport> max_command_step;
  std::optional<ModesReport> modes_at_end;
  std::optional<FeedbackReport> feedback;
  std::optional<NeckReport> neck;
  std::optional<SeriesReport> series;
  std::optional<std::vector<InterlockStopReport>> interlock_stops;
  std::optional<std::map<std::string, ObjectReport>> objects;
  /// Every other part, by its name: the taps' and the programs' own (xr, episode, record,
  /// unitree, release, nodes, latency_us, ...; docs/teleoperation.md).
  std::map<std::string, nlohmann::json> sections;

  template <class S, class V>
  static void fields(S& s, V&& v) {
    v("scenario", s.scenario), v("model", s.model), v("mode", s.mode), v("wall_s", s.wall_s);
    v("deadline_misses", s.deadline_misses), v("loop_priority", s.loop_priority), v("ended", s.ended);
    v("signal", s.signal), v("error", s.error), v("gains", s.gains), v("avoidance_enabled", s.avoidance_enabled);
    v("law", s.law), v("thresholds", s.thresholds), v("duration_s", s.duration_s), v("cycles", s.cycles);
    v("cycle_us", s.cycle_us), v("tracking", s.tracking), v("self_contacts", s.self_contacts);
    v("table_contacts", s.table_contacts), v("min_distance", s.min_distance), v("avoidance", s.avoidance);
    v("input", s.input), v("safe_stops", s.safe_stops), v("interlocks", s.interlocks);
    v("nan_commands", s.nan_commands), v("command_faults", s.command_faults);
    v("max_command_step", s.max_command_step), v("modes_at_end", s.modes_at_end), v("feedback", s.feedback);
    v("neck", s.neck), v("series", s.series), v("interlock_stops", s.interlock_stops), v("objects", s.objects);
  }

  /// A section to write, by name: made (null until written) if it is not there yet.
  nlohmann::json& add_section(const std::string& name) { return sections[name]; }
  /// A section to read, by name, or null (never made).
  const nlohmann::json& section(const std::string& name) const;
};

/// The report as the file holds it: every field present written, then every section.
nlohmann::json to_json(const RunReport& r);
/// Every number the report's fields hold, by its dotted name ("input.samples",
/// "objects.cube.max_lift_m"), nulls and the series' arrays left out; booleans and strings are
/// not numbers, and the sections are not walked.
std::map<std::string, double> report_numbers(const RunReport& r);

/// The interlock's stops as StopMeter::report("after_interlock_ms") writes them, read into
/// the report's (a wrong type throws std::invalid_argument, as run_report_from_json).
void read_report_part(const nlohmann::json& j, std::vector<InterlockStopReport>& out, const std::string& what);

/// A distribution as the sections write it ({"median", "p99", "max"}).
nlohmann::json to_json(const Percentiles& p);

/// A report read back: a field of the wrong type throws std::invalid_argument naming it
/// ("r.json: the field input.samples: an integer expected, got string"); keys this struct does
/// not name become sections. `what` names the report in the message.
RunReport run_report_from_json(const nlohmann::json& j, const std::string& what = "the report");
/// nlohmann's conversions (`nlohmann::json j = report;`, `j.get<RunReport>()`): the same.
inline void to_json(nlohmann::json& j, const RunReport& r) { j = to_json(r); }
inline void from_json(const nlohmann::json& j, RunReport& r) { r = run_report_from_json(j); }
/// A report file read (bounded, as every JSON file: io::read_json_file) and read back.
RunReport read_run_report(const std::string& path);

}  // namespace ulna::teleop
