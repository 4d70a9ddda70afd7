// ulna — a Unitree robot as ulna's Robot: unitree_robot.hpp.
#include "unitree/unitree_robot.hpp"

#include <algorithm>
#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>
#include <type_traits>

#include "dds/endpoint.hpp"
#include "unitree/crc.hpp"
#include "unitree/qos.hpp"
#include "unitree_goPubSubTypes.h"
#include "unitree_hgPubSubTypes.h"

namespace ulna::unitree {

namespace fd = eprosima::fastdds::dds;
using HgCmd = unitree_hg::msg::dds_::LowCmd_;
using HgState = unitree_hg::msg::dds_::LowState_;
using GoCmd = unitree_go::msg::dds_::LowCmd_;
using GoState = unitree_go::msg::dds_::LowState_;
using HandCmd = unitree_hg::msg::dds_::HandCmd_;
using HandState = unitree_hg::msg::dds_::HandState_;

namespace {

double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

/// While it lives, the calling thread at SCHED_FIFO `priority` where the system allows it: the
/// threads it creates meanwhile inherit it (POSIX's default, PTHREAD_INHERIT_SCHED). Fast DDS
/// creates its receive and event threads with the participant, so a participant made in this
/// scope hears the robot in real time: measured on 2 cores with the robot's simulator beside
/// it, ordinary threads saw a robot's 2 ms states up to 8 ms apart, and that is a lost robot.
class InheritedPriority {
 public:
  explicit InheritedPriority(int priority) {
    ::pthread_getschedparam(::pthread_self(), &policy_, &param_);
    sched_param fifo{};
    fifo.sched_priority = priority;
    raised_ = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &fifo) == 0;
  }
  ~InheritedPriority() {
    if (raised_) ::pthread_setschedparam(::pthread_self(), policy_, &param_);
  }
  InheritedPriority(const InheritedPriority&) = delete;
  InheritedPriority& operator=(const InheritedPriority&) = delete;
  bool raised() const noexcept { return raised_; }

 private:
  int policy_ = SCHED_OTHER;
  sched_param param_{};
  bool raised_ = false;
};

}  // namespace

struct UnitreeRobot::Dds {
  dds::Participant participant;
  // the family's body topics: hg (G1) or go (H1), the other pair null
  std::unique_ptr<dds::Reader<unitree_hg::msg::dds_::LowState_PubSubType>> hg_state;
  std::unique_ptr<dds::Reader<unitree_go::msg::dds_::LowState_PubSubType>> go_state;
  std::unique_ptr<dds::Writer<unitree_hg::msg::dds_::LowCmd_PubSubType>> hg_cmd;  // none in a dry run
  std::unique_ptr<dds::Writer<unitree_go::msg::dds_::LowCmd_PubSubType>> go_cmd;
  std::array<std::unique_ptr<dds::Reader<unitree_hg::msg::dds_::HandState_PubSubType>>, 2> hand_state;
  std::array<std::unique_ptr<dds::Writer<unitree_hg::msg::dds_::HandCmd_PubSubType>>, 2> hand_cmd;
  // one writer per topic: every writer on the command topics ulna writes (its own ignored)
  std::unique_ptr<dds::Reader<unitree_hg::msg::dds_::LowCmd_PubSubType>> hg_cmd_watch;
  std::unique_ptr<dds::Reader<unitree_go::msg::dds_::LowCmd_PubSubType>> go_cmd_watch;
  std::array<std::unique_ptr<dds::Reader<unitree_hg::msg::dds_::HandCmd_PubSubType>>, 2> hand_cmd_watch;
  HgCmd hg_low;
  GoCmd go_low;
  std::array<HandCmd, 2> hand;
  const char* command_topic = "";  ///< rt/arm_sdk or rt/lowcmd
  explicit Dds(int domain) : participant(domain, "ulna_unitree") {}
  /// Writers seen on the body command topic besides ulna's own (-1: not watched, a dry run).
  int command_writers() const {
    return hg_cmd_watch ? hg_cmd_watch->writers().writers_seen() : go_cmd_watch ? go_cmd_watch->writers().writers_seen() : -1;
  }
  /// The first topic with two writers at once ("": none), after taking what the watches got.
  const char* second_writer() {
    if (hg_cmd_watch) hg_cmd_watch->take_each([](const HgCmd&) {});
    if (go_cmd_watch) go_cmd_watch->take_each([](const GoCmd&) {});
    for (auto& w : hand_cmd_watch) {
      if (w) w->take_each([](const HandCmd&) {});
    }
    if ((hg_state && hg_state->writers().conflicts() > 0) || (go_state && go_state->writers().conflicts() > 0))
      return "rt/lowstate";
    if ((hg_cmd_watch && hg_cmd_watch->writers().conflicts() > 0) || (go_cmd_watch && go_cmd_watch->writers().conflicts() > 0)) {
      return command_topic;
    }
    for (int s = 0; s < 2; ++s) {
      if (hand_state[s] && hand_state[s]->writers().conflicts() > 0) return s == 0 ? "rt/dex3/left/state" : "rt/dex3/right/state";
      if (hand_cmd_watch[s] && hand_cmd_watch[s]->writers().conflicts() > 0)
        return s == 0 ? "rt/dex3/left/cmd" : "rt/dex3/right/cmd";
    }
    return "";
  }
  bool writes() const noexcept { return hg_cmd || go_cmd; }
  std::size_t cmd_matched() const noexcept { return hg_cmd ? hg_cmd->matched() : go_cmd ? go_cmd->matched() : 0; }
  void wait_state(double s) { hg_state ? hg_state->wait(s) : go_state->wait(s); }
};

UnitreeRobot::UnitreeRobot(RobotInfo info, UnitreeRobotOptions options)
    : info_(std::move(info)), o_(std::move(options)), sup_(o_.supervisor), board_(board_for(o_.family)) {
  info_.control_period = o_.period;
  motors_ = joint_motors(info_, o_.supervisor.channel, board_);
  const std::size_t n = info_.joints.size();
  for (auto* v : {&q_, &qd_, &tau_est_, &cmd_q_, &cmd_qd_, &cmd_kp_, &cmd_kd_, &cmd_ff_}) v->assign(n, 0.0);
  touch_.assign(info_.touch_sensors.size(), 0.0);
  for (int s = 0; s < 2; ++s) touch_slots_[static_cast<std::size_t>(s)] = dex3_touch_slots(info_, s);
  fields_.assign(motors_.size(), MotorFields{});
  held_ = held_motors(board_, motors_);
  for (const auto& m : motors_) {
    if (m.hand >= 0 && o_.hands) hand_present_[static_cast<std::size_t>(m.hand)] = true;
  }
  if (!o_.command_log.empty()) {
    log_.open(o_.command_log);
    if (!log_) throw std::runtime_error("cannot write the command log " + o_.command_log);
  }
  create_endpoints();
  await_robot();
  preroll();
  // until the first command: hold where the robot is
  std::copy(q_.begin(), q_.end(), cmd_q_.begin());
}

/// The participant (its threads at SCHED_FIFO 15), the family's state reader, the command
/// writers and their watches (none in a dry run), the Dex3 topics of the hands present.
void UnitreeRobot::create_endpoints() {
  const bool go = o_.family == Family::kGo;
  {
    // the DDS threads at SCHED_FIFO 15: above the process's ordinary threads, below the
    // control loop's 20 (teleop's LoopPriority)
    const InheritedPriority rt(15);
    dds_threads_ = rt.raised() ? "SCHED_FIFO 15" : "ordinary (no permission for SCHED_FIFO)";
    dds_ = std::make_unique<Dds>(o_.domain);
  }
  if (go) {
    dds_->go_state =
        std::make_unique<dds::Reader<unitree_go::msg::dds_::LowState_PubSubType>>(dds_->participant, "rt/lowstate", state_qos());
  } else {
    dds_->hg_state =
        std::make_unique<dds::Reader<unitree_hg::msg::dds_::LowState_PubSubType>>(dds_->participant, "rt/lowstate", state_qos());
  }
  const char* sides[2] = {"left", "right"};
  for (int s = 0; s < 2; ++s) {
    if (!hand_present_[s]) continue;
    dds_->hand_state[s] = std::make_unique<dds::Reader<unitree_hg::msg::dds_::HandState_PubSubType>>(
        dds_->participant, std::string("rt/dex3/") + sides[s] + "/state", state_qos());
    dds_->hand[s].motor_cmd().resize(kDex3Motors.size());
    if (!o_.dry_run) {
      const std::string cmd_topic = std::string("rt/dex3/") + sides[s] + "/cmd";
      dds_->hand_cmd[s] =
          std::make_unique<dds::Writer<unitree_hg::msg::dds_::HandCmd_PubSubType>>(dds_->participant, cmd_topic, command_qos());
      dds_->hand_cmd_watch[s] =
          std::make_unique<dds::Reader<unitree_hg::msg::dds_::HandCmd_PubSubType>>(dds_->participant, cmd_topic, watch_qos());
      dds_->hand_cmd_watch[s]->writers().ignore(dds_->hand_cmd[s]->key());
    }
  }
  dds_->command_topic = topic(o_.supervisor.channel);
  if (!o_.dry_run && go) {
    dds_->go_cmd = std::make_unique<dds::Writer<unitree_go::msg::dds_::LowCmd_PubSubType>>(
        dds_->participant, topic(o_.supervisor.channel), command_qos());
    dds_->go_cmd_watch = std::make_unique<dds::Reader<unitree_go::msg::dds_::LowCmd_PubSubType>>(
        dds_->participant, topic(o_.supervisor.channel), watch_qos());
    dds_->go_cmd_watch->writers().ignore(dds_->go_cmd->key());
  } else if (!o_.dry_run) {
    dds_->hg_cmd = std::make_unique<dds::Writer<unitree_hg::msg::dds_::LowCmd_PubSubType>>(
        dds_->participant, topic(o_.supervisor.channel), command_qos());
    dds_->hg_cmd_watch = std::make_unique<dds::Reader<unitree_hg::msg::dds_::LowCmd_PubSubType>>(
        dds_->participant, topic(o_.supervisor.channel), watch_qos());
    dds_->hg_cmd_watch->writers().ignore(dds_->hg_cmd->key());
  }
}

/// Waits for the first valid state and for the robot's command reader (throws, saying what to
/// check, when either does not come), then briefly for the hands' first states.
void UnitreeRobot::await_robot() {
  const bool go = o_.family == Family::kGo;
  t0_ = steady_s();
  // the first state: the controller engages from the measured position
  while (!sup_.have_state() && time() < o_.first_state_timeout) {
    dds_->wait_state(0.05);
    take_states(time());
  }
  if (!sup_.have_state()) {
    throw std::runtime_error(std::string("no valid rt/lowstate (") + (go ? "unitree_go" : "unitree_hg") +
                             ") from the robot within " + std::to_string(o_.first_state_timeout) + " s on DDS domain " +
                             std::to_string(o_.domain) + " (" + std::to_string(sup_.counts().state_crc_bad) +
                             " with a bad CRC): is the robot on, on this network interface ($ULNA_DDS_INTERFACE), "
                             "and the domain right? docs/unitree.md");
  }
  // the robot's command reader discovered before the first command: one written before it is
  // lost, and with it the start of the weight's ramp (the robot would see the weight jump)
  while (dds_->writes() && dds_->cmd_matched() == 0 && time() < 2.0 * o_.first_state_timeout) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (dds_->writes() && dds_->cmd_matched() == 0) {
    throw std::runtime_error(std::string("the robot answers on rt/lowstate but no reader of ") + topic(o_.supervisor.channel) +
                             " was discovered: is it in its normal mode (arm_sdk) or its debug mode (lowcmd)? docs/unitree.md");
  }
  // the hands' first states too, briefly (a robot without them is driven without them)
  for (int s = 0; s < 2; ++s) {
    if (dds_->hand_state[s]) dds_->hand_state[s]->wait(0.5);
  }
  take_states(time());
}

/// arm_sdk, for discovery_grace: the weight-0 command at the robot's rate (the motors' fields
/// zero, as while waiting; no hand command), the states taken as they come.
void UnitreeRobot::preroll() {
  if (!dds_->writes() || o_.supervisor.channel != Channel::kArmSdk || o_.discovery_grace <= 0.0) return;
  const auto period = std::chrono::duration<double>(o_.period);
  auto next = std::chrono::steady_clock::now();
  const double until = time() + o_.discovery_grace;
  preroll_ = true;
  while (time() < until) {
    take_states(time());
    publish(time());
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
  }
  preroll_ = false;
  // the robot's time starts where the loop can start: a session's first samples are due at its
  // first cycle, not the grace's length later (the supervisor's last state stays the newest)
  t0_ = steady_s();
  take_states(time());
}

UnitreeRobot::~UnitreeRobot() = default;

double UnitreeRobot::time() const noexcept { return steady_s() - t0_; }

template <class MotorStates>
void UnitreeRobot::check_motor_faults(const MotorStates& ms, int hand) noexcept {
  const std::uint32_t mask = o_.supervisor.motor_fault_mask;
  bool fault = false, warning = false;
  for (std::size_t k = 0; k < motors_.size() && !fault; ++k) {
    const JointMotor& jm = motors_[k];
    if (jm.hand != hand || static_cast<std::size_t>(jm.motor) >= ms.size()) continue;
    const std::uint32_t bits = ms[static_cast<std::size_t>(jm.motor)].motorstate();
    if ((bits & mask) != 0) {
      sup_.on_motor_fault(static_cast<int>(k), bits & mask);  // one count per state
      fault = true;
    } else if (bits != 0 && !warning) {
      warning = true;  // a bit that is not a fault (docs/unitree.md, "Motor state bits"): counted, not damped
      if (first_warning_motor_ < 0) first_warning_motor_ = static_cast<int>(k), first_warning_code_ = bits;
    }
  }
  if (warning && !fault) ++sup_.counts().motor_warnings;
}

template <class State>
void UnitreeRobot::on_body_state(double now, const State& m) noexcept {
  const bool ok = crc_ok(m);
  bool finite = true;
  if (ok) {
    for (const auto& jm : motors_) {
      if (jm.hand >= 0) continue;
      const auto& ms = m.motor_state()[static_cast<std::size_t>(jm.motor)];
      finite = finite && std::isfinite(ms.q()) && std::isfinite(ms.dq()) && std::isfinite(ms.tau_est());
    }
    for (const auto& h : held_) finite = finite && std::isfinite(m.motor_state()[static_cast<std::size_t>(h.motor)].q());
  }
  sup_.on_state(now, ok, finite);
  if (!ok || !finite) return;  // a bad state never becomes the measured one
  if constexpr (std::is_same_v<State, HgState>) {
    mode_machine_ = m.mode_machine();
    check_motor_faults(m.motor_state(), -1);
  }
  for (const auto& jm : motors_) {
    if (jm.hand >= 0) continue;
    const auto& ms = m.motor_state()[static_cast<std::size_t>(jm.motor)];
    q_[static_cast<std::size_t>(jm.joint)] = ms.q();
    qd_[static_cast<std::size_t>(jm.joint)] = ms.dq();
    tau_est_[static_cast<std::size_t>(jm.joint)] = ms.tau_est();
  }
  // the held motors (the waist) are held where the robot has them when ulna engages
  if (sup_.phase() == Phase::kWaiting) {
    for (auto& h : held_) h.q = m.motor_state()[static_cast<std::size_t>(h.motor)].q();
  }
  const auto& imu = m.imu_state().quaternion();
  for (int k = 0; k < 4; ++k) imu_q_[k] = imu[k];
}

void UnitreeRobot::on_hand_state(double now, int s, const HandState& h) noexcept {
  const auto& ms = h.motor_state();
  bool finite = true;
  for (const auto& jm : motors_) {
    if (jm.hand != s) continue;
    if (static_cast<std::size_t>(jm.motor) >= ms.size()) return;  // a short state: not this hand's
    finite = finite && std::isfinite(ms[jm.motor].q()) && std::isfinite(ms[jm.motor].dq());
  }
  if (!finite) {
    sup_.on_state(now, true, false);  // a fault as a body state's
    return;
  }
  check_motor_faults(ms, s);
  ++hand_states_[s];
  for (const auto& jm : motors_) {
    if (jm.hand != s) continue;
    q_[static_cast<std::size_t>(jm.joint)] = ms[jm.motor].q();
    qd_[static_cast<std::size_t>(jm.joint)] = ms[jm.motor].dq();
    tau_est_[static_cast<std::size_t>(jm.joint)] = ms[jm.motor].tau_est();
  }
  // the pressure arrays, 12 taxels each, as the model's touch sensors of this hand
  std::array<float, kDex3MaxArrays * kDex3Taxels> pressure{};
  const auto& ps = h.press_sensor_state();
  const std::size_t arrays = std::min(ps.size(), kDex3MaxArrays);
  for (std::size_t a = 0; a < arrays; ++a)
    std::copy(ps[a].pressure().begin(), ps[a].pressure().end(), pressure.begin() + static_cast<long>(a * kDex3Taxels));
  pressure_arrays_[s] = static_cast<long>(ps.size());
  pressure_rejected_[s] += dex3_touch(pressure, arrays, o_.dex3, touch_slots_[s], touch_);
}

void UnitreeRobot::take_states(double now) noexcept {
  if (dds_->hg_state) dds_->hg_state->take_each([&](const HgState& m) { on_body_state(now, m); });
  if (dds_->go_state) dds_->go_state->take_each([&](const GoState& m) { on_body_state(now, m); });
  for (int s = 0; s < 2; ++s) {
    if (dds_->hand_state[s]) dds_->hand_state[s]->take_each([&](const HandState& h) { on_hand_state(now, s, h); });
  }
  if (second_writer_[0] == '\0') {
    second_writer_ = dds_->second_writer();
    if (second_writer_[0] != '\0') sup_.second_writer(now);
  }
}

void UnitreeRobot::command_torques(std::span<const double> tau) noexcept {
  const std::size_t n = std::min(tau.size(), q_.size());
  for (std::size_t i = 0; i < n; ++i) {
    cmd_q_[i] = q_[i];
    cmd_qd_[i] = 0.0;
    cmd_kp_[i] = cmd_kd_[i] = 0.0;
    cmd_ff_[i] = tau[i];
  }
}

void UnitreeRobot::command_positions(std::span<const double> q) noexcept {
  const std::size_t n = std::min(q.size(), q_.size());
  for (std::size_t i = 0; i < n; ++i) {
    cmd_q_[i] = q[i];
    cmd_qd_[i] = 0.0;
    cmd_kp_[i] = 40.0;
    cmd_kd_[i] = 1.0;
    cmd_ff_[i] = 0.0;
  }
  for (const auto& m : motors_) {
    if (m.hand >= 0) {
      cmd_kp_[static_cast<std::size_t>(m.joint)] = 1.5;
      cmd_kd_[static_cast<std::size_t>(m.joint)] = 0.1;
    }
  }
}

void UnitreeRobot::command_motors(const MotorCommands& c) noexcept {
  const std::size_t n = q_.size();
  if (c.q.size() < n || c.qd.size() < n || c.kp.size() < n || c.kd.size() < n || c.tau_ff.size() < n) return;
  std::copy_n(c.q.begin(), n, cmd_q_.begin());
  std::copy_n(c.qd.begin(), n, cmd_qd_.begin());
  std::copy_n(c.kp.begin(), n, cmd_kp_.begin());
  std::copy_n(c.kd.begin(), n, cmd_kd_.begin());
  std::copy_n(c.tau_ff.begin(), n, cmd_ff_.begin());
}

void UnitreeRobot::publish(double now) noexcept {
  const MotorCommands c{cmd_q_, cmd_qd_, cmd_kp_, cmd_kd_, cmd_ff_};
  long clamped = 0;
  if (!motor_fields(sup_, motors_, c, q_, qd_, fields_, clamped)) {
    sup_.command_fault();  // never sent: damping instead
    motor_fields(sup_, motors_, c, q_, qd_, fields_, clamped);
  }
  sup_.counts().clamped += clamped;
  const double w = sup_.weight(now);
  const bool go = o_.family == Family::kGo;
  const bool engaged = sup_.phase() != Phase::kWaiting;
  const BodyExtras extras{engaged ? std::span<const HeldMotor>(held_) : std::span<const HeldMotor>(), o_.supervisor.hold_kp,
                          o_.supervisor.hold_kd, w};
  if (go) {
    fill_low_cmd(board_, o_.supervisor.channel, motors_, fields_, extras, dds_->go_low);
  } else {
    fill_low_cmd(o_.supervisor.channel, motors_, fields_, extras, mode_machine_, dds_->hg_low);
  }
  ++sup_.counts().commands;
  const bool send = !o_.dry_run && (engaged || preroll_);  // (the grace's commands: weight 0, the fields zero)
  for (std::size_t k = 0; k < motors_.size() && engaged; ++k) {
    if (motors_[k].hand >= 0) continue;
    max_kp_sent_ = std::max(max_kp_sent_, fields_[k].kp);
    max_kd_sent_ = std::max(max_kd_sent_, fields_[k].kd);
  }
  if (send) {
    if (go) {
      dds_->go_cmd->write(dds_->go_low);
    } else {
      dds_->hg_cmd->write(dds_->hg_low);
    }
    ++published_;
    preroll_published_ += preroll_ ? 1 : 0;
  }
  for (int s = 0; s < 2; ++s) {
    if (!hand_present_[s] || !engaged) continue;  // a hand has no weight: nothing before engagement
    auto& hc = dds_->hand[s].motor_cmd();
    for (std::size_t k = 0; k < motors_.size(); ++k) {
      const JointMotor& m = motors_[k];
      if (m.hand != s) continue;
      write_motor_cmd(dex3_mode(m.motor), fields_[k], hc[static_cast<std::size_t>(m.motor)]);
    }
    if (send) {
      dds_->hand_cmd[s]->write(dds_->hand[s]);
      ++hand_commands_;
    }
  }
  if (log_.is_open() && (steps_ % std::max(1, o_.log_every) == 0)) {
    nlohmann::json motors = nlohmann::json::array();
    for (std::size_t k = 0; k < motors_.size(); ++k) {
      const auto& f = fields_[k];
      motors.push_back({info_.joints[static_cast<std::size_t>(motors_[k].joint)].name,
                        motors_[k].hand < 0    ? "body"
                        : motors_[k].hand == 0 ? "left_hand"
                                               : "right_hand",
                        motors_[k].motor, f.q, f.dq, f.kp, f.kd, f.tau});
    }
    log_ << nlohmann::json{{"t", now},          {"phase", to_string(sup_.phase())},
                           {"weight", w},       {"crc", go ? dds_->go_low.crc() : dds_->hg_low.crc()},
                           {"published", send}, {"motors", motors}}
                .dump()
         << '\n';
  }
}

void UnitreeRobot::step() noexcept {
  const double now = time();
  take_states(now);
  sup_.engage(now);  // the first step engages (a no-op in every later phase)
  sup_.update(now);
  publish(now);
  ++steps_;
}

bool UnitreeRobot::release(const std::function<bool()>& cut_short) {
  sup_.release(time());
  const auto period = std::chrono::duration<double>(o_.period);
  auto next = std::chrono::steady_clock::now();
  // the ramp (or, damping after a fault, the weight's ramp out), then the released command
  // (weight 0) for release_hold more: the robot's reader is best effort, and one lost last
  // command would leave the weight above 0
  double back_at = -1.0;
  const auto pending = [&] {
    const double t = time();
    if (sup_.phase() == Phase::kReleasing) return true;
    if (!sup_.handed_back(t)) return sup_.phase() == Phase::kDamping && o_.supervisor.channel == Channel::kArmSdk;
    if (back_at < 0.0) back_at = t;
    return t - back_at < o_.release_hold;
  };
  while (pending()) {
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
    if (cut_short && cut_short()) return false;
    step();
  }
  if (dds_->hg_cmd) dds_->hg_cmd->wait_acknowledged(0.2);
  if (dds_->go_cmd) dds_->go_cmd->wait_acknowledged(0.2);
  return true;
}

void UnitreeRobot::release() { release(std::function<bool()>{}); }

bool UnitreeRobot::render(std::string_view camera, Image& out, std::string* error) {
  (void)camera;
  (void)out;
  if (error) *error = "the robot's cameras are not read through Unitree's interface (docs/unitree.md)";
  return false;
}

nlohmann::json UnitreeRobot::motor_fault_json() const {
  const auto [k, code] = sup_.first_motor_fault();
  if (k < 0 || static_cast<std::size_t>(k) >= motors_.size()) return nullptr;
  const JointMotor& m = motors_[static_cast<std::size_t>(k)];
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%x", code);
  return {{"joint", info_.joints[static_cast<std::size_t>(m.joint)].name},
          {"motor", m.motor},
          {"where", m.hand < 0    ? "body"
                    : m.hand == 0 ? "left_hand"
                                  : "right_hand"},
          {"code", hex}};
}

nlohmann::json UnitreeRobot::report() const {
  const auto& c = sup_.counts();
  long body = 0, hands = 0;
  for (const auto& m : motors_) (m.hand < 0 ? body : hands) += 1;
  nlohmann::json held = nlohmann::json::array();
  for (const auto& h : held_)
    held.push_back({{"motor", h.motor}, {"joint", board_.motors[static_cast<std::size_t>(h.motor)]}, {"q", h.q}});
  nlohmann::json warning = nullptr;
  if (first_warning_motor_ >= 0) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%x", first_warning_code_);
    const JointMotor& m = motors_[static_cast<std::size_t>(first_warning_motor_)];
    warning = {{"joint", info_.joints[static_cast<std::size_t>(m.joint)].name}, {"motor", m.motor}, {"code", hex}};
  }
  const double t = time();
  return {{"robot", board_.robot},
          {"dds_threads", dds_threads_},
          {"messages", o_.family == Family::kGo ? "unitree_go" : "unitree_hg"},
          {"channel", topic(o_.supervisor.channel)},
          {"domain", o_.domain},
          {"dry_run", o_.dry_run},
          {"motors", {{"body", body}, {"hand", hands}}},
          {"phase", to_string(sup_.phase())},
          {"fault", to_string(sup_.fault())},
          {"damping_since_s", sup_.damping_since()},
          {"states", c.states},
          {"state_crc_bad", c.state_crc_bad},
          {"state_non_finite", c.state_non_finite},
          {"state_lost_alarms", c.state_lost},
          {"max_state_gap_ms", 1e3 * c.max_state_gap},
          {"hand_states", {hand_states_[0], hand_states_[1]}},
          {"dex3_pressure_arrays", {pressure_arrays_[0], pressure_arrays_[1]}},
          {"dex3_pressure_rejected", {pressure_rejected_[0], pressure_rejected_[1]}},
          {"dex3_pressure_scale", o_.dex3.pressure_scale},
          {"commands_built", c.commands},
          {"commands_published", published_},
          {"preroll_commands", preroll_published_},
          {"hand_commands_published", hand_commands_},
          {"command_non_finite", c.command_non_finite},
          {"motor_faults", c.motor_faults},
          {"motor_warnings", c.motor_warnings},
          {"first_motor_warning", warning},
          {"held_motors", held},
          {"gains",
           {{"kp_max", o_.supervisor.kp_max},
            {"kd_max", o_.supervisor.kd_max},
            {"max_kp_sent", max_kp_sent_},
            {"max_kd_sent", max_kd_sent_},
            {"hold_kp", o_.supervisor.hold_kp},
            {"hold_kd", o_.supervisor.hold_kd}}},
          {"weight_at_end", sup_.weight(t)},
          {"handed_back", sup_.handed_back(t)},
          {"first_motor_fault", motor_fault_json()},
          {"second_writer", second_writer_[0] == '\0' ? nlohmann::json(nullptr) : nlohmann::json(second_writer_)},
          {"other_command_writers", dds_->command_writers()},
          {"clamped_values", c.clamped},
          {"state_timeout_ms", 1e3 * o_.supervisor.state_timeout},
          {"weight_ramp_s", o_.supervisor.weight_ramp}};
}

}  // namespace ulna::unitree
