// The control node's supervision (src/nodes/control_supervisor.hpp).
#include "nodes/control_supervisor.hpp"

#include <algorithm>
#include <cmath>

namespace ulna::nodes {

ControlSupervisor::ControlSupervisor(const SupervisorConfig& config)
    : c_(config), lag_limit_(std::lround(config.geometry_timeout / config.period)) {
  have_geometry_ = !c_.require_geometry;
}

void ControlSupervisor::event(SupervisorOutput& out, const char* kind, const std::string& text) const {
  if (out.event_count < static_cast<int>(out.events.size()))
    out.events[static_cast<std::size_t>(out.event_count++)] = {kind, text};
}

void ControlSupervisor::take_results(const SupervisorInput& in) {
  if (in.results <= 0) return;
  counts_.geometry_results += static_cast<std::uint64_t>(in.results);
  if (engaged_) counts_.geometry_max_gap_s = std::max(counts_.geometry_max_gap_s, in.now - last_geometry_);
  last_geometry_ = in.now;
  fresh_result_ = fresh_result_ || in.result_seq > result_seq_;
  result_seq_ = std::max(result_seq_, in.result_seq);
  interference_ = in.interference;
  counts_.geometry_interference += static_cast<std::uint64_t>(in.interference_results);
}

void ControlSupervisor::take_operator(const SupervisorInput& in) {
  if (!in.operator_start.empty()) scenario_ = in.operator_start;
  end_seen_ = end_seen_ || in.operator_end;
  // the operator-gone clock: from its samples, or from its hello (one that never streams ends
  // the run too)
  if (in.operator_sample || (!operator_hello_.empty() && !have_sample_time_)) {
    last_sample_ = in.now;
    have_sample_time_ = true;
  }
}

void ControlSupervisor::starting(const SupervisorInput& in, SupervisorOutput& out) {
  // start-up: the robot's state and (unless no geometry is required) a geometry result
  if (!t0_set_) {
    t0_ = in.now;
    t0_set_ = true;
  }
  have_state_ = have_state_ || in.state;
  if (in.results > 0) {
    have_geometry_ = true;
    last_geometry_ = in.now;  // the watchdog starts from the newest result
    result_seq_ = in.result_seq;
  }
  if (have_state_ && have_geometry_) {
    started_ = true;
  } else if (in.now - t0_ >= c_.wait) {
    out.action = SupervisorOutput::Action::kFailed;
    out.failure =
        !have_state_ ? "no robot state (is `ulna node robot` running?)" : "no geometry result (is `ulna node geometry` running?)";
  }
}

bool ControlSupervisor::watchdog(const SupervisorInput& in, double t, SupervisorOutput& out) {
  // the geometry node's verdict on the measured configuration
  unanswered_ = fresh_result_ ? 0 : unanswered_ + 1;
  fresh_result_ = false;
  const bool lost =
      c_.require_geometry && (unanswered_ >= lag_limit_ ||
                              static_cast<std::int64_t>(in.state_seq) - static_cast<std::int64_t>(result_seq_) >= 4 * lag_limit_);
  const bool lock = lost || interference_;
  if (lock && !interlock_) {
    t_last_result_ = t - (in.now - last_geometry_);
    event(out, "interlock", lost ? "geometry node lost: arms stopping" : "interference reported: arms stopping");
  } else if (!lock && interlock_) {
    ++counts_.interlock_releases;
    event(out, "interlock_released", "geometry results back and clear");
  }
  interlock_ = lock;
  return lock;
}

SupervisorOutput ControlSupervisor::step(const SupervisorInput& in) {
  SupervisorOutput out;
  // an operator's hello is kept from any time, start-up too: the operator waits for nothing
  // else, so a hello dropped here would never be answered (docs/distributed.md, "Start-up")
  if (!in.operator_hello.empty()) operator_hello_ = in.operator_hello;
  if (!started_) {  // the state that completes start-up is not acted on: the next one is
    starting(in, out);
    return out;
  }
  take_results(in);
  take_operator(in);
  if (!in.state) {  // no robot state: is the robot lost?
    if (engaged_ && !robot_alarm_ && in.now - last_state_ > c_.robot_timeout) {
      robot_alarm_ = true;
      ++counts_.robot_lost;
      event(out, "alarm",
            "robot lost: no state for " + std::to_string(std::lround(c_.robot_timeout * 1e3)) + " ms; commands stopped");
    }
    if (robot_alarm_ && end_seen_) out.action = SupervisorOutput::Action::kDone;  // the session is over and the robot is gone
    return out;
  }
  if (engaged_ && !robot_alarm_) counts_.state_max_gap_s = std::max(counts_.state_max_gap_s, in.now - last_state_);
  last_state_ = in.now;
  // an operator said hello: answer once its sample writers are matched here, so that its
  // first samples are not lost to discovery
  if (!operator_hello_.empty() && in.operator_writers_matched) {
    event(out, "operator_ready", operator_hello_);
    operator_hello_.clear();
  }
  if (!in.state_sized) {
    ++counts_.state_malformed;
    return out;
  }
  // the control clock: the robot's time, continued across a robot restart (its clock starts
  // again at 0) so that the controller and the report never see time run backwards
  if (robot_alarm_) t_offset_ = t_prev_ + c_.period - in.state_t;
  const double t = in.state_t + t_offset_;
  t_prev_ = t;
  if (!engaged_ || robot_alarm_) {  // engage (or rejoin) from where the robot is
    if (!engaged_) {
      out.engage = true;
      t_engage_ = t;
      event(out, "engaged", "control engaged at the robot's measured position");
    } else {
      out.reengage = true;
      result_seq_ = 0;  // the new robot counts its states from 1 again
      unanswered_ = 0;
      ++counts_.robot_rejoins;
      event(out, "rejoin", "robot state back; re-engaged from the measured position");
    }
    self_prev_ = in.self_contact_steps;  // contacts count from here (a new robot counts from 0)
    table_prev_ = in.table_contact_steps;
    engaged_ = true;
    robot_alarm_ = false;
  } else if (in.state_seq > last_state_seq_ + 1) {
    counts_.states_missed += in.state_seq - last_state_seq_ - 1;
  }
  last_state_seq_ = in.state_seq;
  if (have_sample_time_ && in.now - last_sample_ > c_.operator_gone && !end_seen_) {
    end_seen_ = true;  // no end event came (lost with the operator): end the run all the same
    event(out, "operator_gone", "no operator sample for " + std::to_string(std::lround(c_.operator_gone)) + " s: run ended");
  }
  if (end_seen_ && !std::isfinite(t_end_)) t_end_ = t;
  if ((c_.duration > 0 && t - t_engage_ >= c_.duration) || t >= t_end_) {
    out.action = SupervisorOutput::Action::kDone;
    return out;
  }
  out.interlock = watchdog(in, t, out);
  out.action = SupervisorOutput::Action::kCycle;
  out.t = t;
  out.t_last_result = t_last_result_;
  out.self_contact_steps = static_cast<long>(in.self_contact_steps - self_prev_);
  out.table_contact_steps = static_cast<long>(in.table_contact_steps - table_prev_);
  self_prev_ = in.self_contact_steps;
  table_prev_ = in.table_contact_steps;
  return out;
}

}  // namespace ulna::nodes
