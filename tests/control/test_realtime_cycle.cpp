// The control cycle is real-time: no allocation, no locks, no I/O, no exceptions — over
// four scenarios, with avoidance, faults and grasping contacts. Allocation is counted by a global operator
// new; locks and writes by interposing pthread_mutex_lock and write in this binary.
#include <gtest/gtest.h>

#include <dlfcn.h>
#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "support/allocation_counter.hpp"
#include "ulna/control/controller.hpp"
#include "ulna/robot_poses.hpp"
#include "ulna/scenarios.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"

namespace {
std::atomic<bool> g_watch{false};
std::atomic<long> g_locks{0}, g_writes{0};
}  // namespace

extern "C" int pthread_mutex_lock(pthread_mutex_t* m) {
  using Fn = int (*)(pthread_mutex_t*);
  static Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "pthread_mutex_lock"));
  if (g_watch.load(std::memory_order_relaxed)) g_locks.fetch_add(1);
  return real(m);
}

extern "C" ssize_t write(int fd, const void* buf, size_t n) {
  using Fn = ssize_t (*)(int, const void*, size_t);
  static Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "write"));
  if (g_watch.load(std::memory_order_relaxed)) g_writes.fetch_add(1);
  return real(fd, buf, n);
}

namespace ulna {
namespace {

/// Every session sample due by robot time t (the session started at t0) into its slot, from
/// events[next] on (outside the cycle's watch: the operator side of the loop).
void deliver_due(const Session& s, double t0, double t, std::size_t& next, OperatorSlots& slots) {
  while (next < s.events.size() && s.events[next].t + t0 <= t + 1e-12) {
    const auto& e = s.events[next++];
    if (e.type == OperatorEvent::Type::kTracker) {
      TrackerSample ts = e.tracker;
      ts.t += t0;
      slots.tracker[e.side].write(ts);
    } else {
      GloveSample gs = e.glove;
      gs.t += t0;
      slots.glove[e.side].write(gs);
    }
  }
}

static_assert(noexcept(std::declval<control::Controller&>().step(
    0.0, std::declval<std::span<const double>>(), std::declval<std::span<const double>>(),
    std::declval<std::span<const double>>(), std::declval<OperatorSlots&>(), std::declval<std::span<double>>())));

TEST(RealTime, TheControlCycleAllocatesLocksAndWritesNothing) {
  sim::SimRobotOptions ro;
  ro.model_path = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  sim::SimRobot robot(ro);
  const sim::RobotContext ctx = sim::load_robot(ro.model_path);
  const std::array<ArmParams, 2>& arms = ctx.arms;
  long cycles = 0, allocations = 0;
  for (const char* name : {"cross-arms", "glitch", "fast-reach", "grasp"}) {
    control::ControlConfig cfg;
    if (std::string(name) == "fast-reach") {  // the control node's speed limited by stopping too
      cfg.interlock.stop_within = 0.02;
      cfg.interlock.stop_detection = 0.005;
    }
    control::Controller ctl(cfg, ctx.control_setup());
    robot.set_joint_positions(named_pose(robot.info(), "ready"));
    ctl.reset(robot.joint_positions(), robot.time());
    const Session s = make_scenario(name, arms);
    OperatorSlots slots;
    std::vector<double> tau(robot.info().joints.size());
    std::vector<double> motor_kp(tau.size()), motor_kd(tau.size()), motor_ff(tau.size());
    std::size_t next = 0;
    const double t0 = robot.time();
    for (int k = 0; k < 5000; ++k) {
      const double t = robot.time();
      deliver_due(s, t0, t, next, slots);
      // an external interlock (a lost geometry node) for 0.5 s mid-run: the braking path too
      const bool lock = std::string(name) == "fast-reach" && k >= 1500 && k < 2000;
      Eigen::internal::set_is_malloc_allowed(false);
      test::AllocationScope scope;
      g_watch = true;
      ctl.set_interlock(lock);
      ctl.step(t, robot.joint_positions(), robot.joint_velocities(), robot.touch(), slots, tau);
      // and the split for motors with their own PD (a Unitree robot's), as run_loop does it
      ctl.motor_commands(robot.joint_positions(), robot.joint_velocities(), tau, motor_kp, motor_kd, motor_ff);
      g_watch = false;
      allocations += scope.count();
      Eigen::internal::set_is_malloc_allowed(true);
      robot.command_torques(tau);
      robot.step();
      ++cycles;
    }
    if (std::string(name) == "fast-reach") {
      EXPECT_EQ(ctl.counters().interlock_cycles, 500);
    }
    // fast-reach's hard path is the interlock's braking (above): no pair of it comes near
    // enough for avoidance (docs/geometry.md, "Pair decisions")
    if (std::string(name) != "grasp" && std::string(name) != "fast-reach") {
      EXPECT_GT(ctl.counters().slowed_cycles + ctl.counters().stopped_cycles + ctl.counters().tracker.rejected, 0)
          << name << ": the cycle's hard paths ran";
    }
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(g_locks.load(), 0);
  EXPECT_EQ(g_writes.load(), 0);
  EXPECT_EQ(cycles, 20000);
}

// Arms that are not the seed's (Unitree H1's four joints, G1's five and its wrist): the chain's
// IK in the cycle allocates, locks and writes nothing either.
TEST(RealTime, TheControlCycleOnAnyRobotsArmsAllocatesLocksAndWritesNothing) {
  long cycles = 0, allocations = 0, tracked = 0;
  for (const char* model : {"unitree_h1", "unitree_g1"}) {
    sim::SimRobotOptions ro;
    ro.model_path = std::string(ULNA_MODEL_DIR) + "/" + model + "/scene.xml";
    sim::SimRobot robot(ro);
    const sim::RobotContext ctx = sim::load_robot(ro.model_path);
    ASSERT_FALSE(ctx.seed_arms()) << model;
    for (const char* name : {"cross-arms", "glitch"}) {
      control::Controller ctl(control::ControlConfig{}, ctx.control_setup());
      robot.set_joint_positions(ctx.pose("ready"));
      ctl.reset(robot.joint_positions(), robot.time());
      const Session s = make_scenario(name, ctx.arms);
      OperatorSlots slots;
      std::vector<double> tau(robot.info().joints.size());
      std::size_t next = 0;
      const double t0 = robot.time();
      for (int k = 0; k < 3000; ++k) {
        const double t = robot.time();
        deliver_due(s, t0, t, next, slots);
        Eigen::internal::set_is_malloc_allowed(false);
        test::AllocationScope scope;
        g_watch = true;
        ctl.step(t, robot.joint_positions(), robot.joint_velocities(), robot.touch(), slots, tau);
        g_watch = false;
        allocations += scope.count();
        Eigen::internal::set_is_malloc_allowed(true);
        tracked += ctl.mode(0) == control::SideMode::kTracking ? 1 : 0;
        for (double v : tau) ASSERT_TRUE(std::isfinite(v)) << model << " " << name;
        robot.command_torques(tau);
        robot.step();
        ++cycles;
      }
    }
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(g_locks.load(), 0);
  EXPECT_EQ(g_writes.load(), 0);
  EXPECT_EQ(cycles, 12000);
  EXPECT_GT(tracked, 6000) << "the arms tracked the operator";
}

// A robot with a neck (models/scene_neck.xml): the head samples' checks, the neck's solver,
// shaping, avoidance group and gravity hold, under the interlock and with the pitch unmeasured
// (its hold) too, allocate, lock and write nothing. (The neck's avoidance rescaling, an arm at the
// head, does not come up in this scenario.)
TEST(RealTime, TheNeckInTheCycleAllocatesLocksAndWritesNothing) {
  sim::SimRobotOptions ro;
  ro.model_path = std::string(ULNA_MODEL_DIR) + "/scene_neck.xml";
  sim::SimRobot robot(ro);
  const sim::RobotContext ctx = sim::load_robot(ro.model_path);
  control::Controller ctl(control::ControlConfig{}, ctx.control_setup());
  ASSERT_EQ(ctl.neck().chain.n, 2);
  robot.set_joint_positions(named_pose(robot.info(), "ready"));
  ctl.reset(robot.joint_positions(), robot.time());
  const Session s = make_scenario("glitch", ctx.arms);
  OperatorSlots slots;
  std::vector<double> tau(robot.info().joints.size());
  std::size_t next = 0;
  long allocations = 0;
  const int pitch = robot.info().joint_index("neck_pitch");
  std::vector<double> q_broken(robot.info().joints.size());  // a cycle with the neck's pitch unmeasured (its fault hold)
  const double t0 = robot.time();
  for (int k = 0; k < 4000; ++k) {
    const double t = robot.time();
    deliver_due(s, t0, t, next, slots);
    if (k % 11 == 0 && (k < 2500 || k > 3000)) {  // a head looking around at 90 Hz; half a second of silence
      HeadSample h;
      h.t = t;
      h.q_CH = Eigen::AngleAxisd(0.8 * std::sin(1.5 * t), Eigen::Vector3d::UnitZ()) *
               Eigen::AngleAxisd(0.3 * std::sin(2.1 * t), Eigen::Vector3d::UnitY());
      if (k == 1100) h.q_CH.w() = std::numeric_limits<double>::quiet_NaN();  // and a broken one
      slots.head.write(h);
    }
    Eigen::internal::set_is_malloc_allowed(false);
    test::AllocationScope scope;
    g_watch = true;
    ctl.set_interlock(k >= 1500 && k < 1800);
    std::copy(robot.joint_positions().begin(), robot.joint_positions().end(), q_broken.begin());
    if (k == 2200) q_broken[static_cast<std::size_t>(pitch)] = std::numeric_limits<double>::quiet_NaN();
    ctl.step(t, q_broken, robot.joint_velocities(), robot.touch(), slots, tau);
    g_watch = false;
    allocations += scope.count();
    Eigen::internal::set_is_malloc_allowed(true);
    for (double v : tau) ASSERT_TRUE(std::isfinite(v));
    robot.command_torques(tau);
    robot.step();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(g_locks.load(), 0);
  EXPECT_EQ(g_writes.load(), 0);
  EXPECT_GT(ctl.counters().head.samples, 300);
  EXPECT_EQ(ctl.counters().head.invalid, 1);
  EXPECT_EQ(ctl.counters().head.dropouts, 1);
  EXPECT_GE(ctl.counters().command_faults, 1) << "the unmeasured pitch's hold ran";
}

TEST(RealTime, TheInterposersWork) {
  pthread_mutex_t m = PTHREAD_MUTEX_INITIALIZER;
  g_watch = true;
  pthread_mutex_lock(&m);
  const ssize_t w = ::write(-1, "", 0);
  g_watch = false;
  pthread_mutex_unlock(&m);
  (void)w;
  EXPECT_GE(g_locks.load(), 1);
  EXPECT_GE(g_writes.load(), 1);
  g_locks = 0;
  g_writes = 0;
}

}  // namespace
}  // namespace ulna
