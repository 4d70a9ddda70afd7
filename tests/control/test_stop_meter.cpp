// The interlock's stop meter (src/teleop/run_metrics.hpp, StopMeter): when the commanded arm
// motion stopped, when the measured arms came to rest, and the longest step of robot time
// between two cycles from the stop's reference time on (a control node not run for a while).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sim/robot_context.hpp"
#include "teleop/run_metrics.hpp"

namespace ulna::teleop {
namespace {

struct Meter {
  sim::RobotContext ctx = sim::load_robot(std::string(ULNA_MODEL_DIR) + "/scene.xml");
  control::ControlSetup setup = ctx.control_setup();
  std::size_t n = setup.joint_info.size();
  StopMeter meter{setup, 0.001};
  std::vector<double> q = std::vector<double>(n, 0.0), qd = std::vector<double>(n, 0.0), tau = std::vector<double>(n, 0.0);
  int arm = setup.joints[0][0];  ///< the right shoulder's first joint (robot order)

  /// One cycle at t [s]: the arm commanded at speed v_cmd and measured at qd_arm [rad/s].
  void cycle(double t, bool interlock, double t_ref, double v_cmd, double qd_arm) {
    q[static_cast<std::size_t>(arm)] += v_cmd * 0.001;
    qd[static_cast<std::size_t>(arm)] = qd_arm;
    meter.add(t, interlock, t_ref, q, qd, tau);
  }
};

TEST(StopMeter, TimesTheStopFromItsReference) {
  Meter m;
  for (int k = 1; k <= 100; ++k) m.cycle(0.001 * k, false, 0.0, 1.0, 1.0);  // moving at 1 rad/s
  // the loss at 0.095 s; the interlock at 0.101 s, the arm at 0.5 rad/s; the commands stop at
  // 0.11 s, the arm at 0.115 s
  for (int k = 101; k <= 140; ++k) {
    const double t = 0.001 * k;
    m.cycle(t, true, 0.095, k < 110 ? 0.5 : 0.0, k < 115 ? 0.5 : 0.0);
  }
  const auto r = m.meter.report("after");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_NEAR(r[0]["after"]["interlock"].get<double>(), 6.0, 1e-6);
  EXPECT_NEAR(r[0]["after"]["commands_stopped"].get<double>(), 15.0, 1e-6);
  EXPECT_NEAR(r[0]["after"]["arms_at_rest"].get<double>(), 20.0, 1e-6);
  EXPECT_NEAR(r[0]["arm_speed_at_interlock_rad_s"].get<double>(), 0.5, 1e-12);  // measured in its first cycle
  EXPECT_NEAR(r[0]["longest_cycle_gap_ms"].get<double>(), 1.0, 1e-6) << "every cycle run";
}

TEST(StopMeter, CountsACycleGapBeforeOrDuringTheStop) {
  for (const double stall_at : {0.097, 0.103}) {  // after the loss but before the interlock; during the stop
    Meter m;
    double t = 0.0;
    bool stalled = false;
    for (int k = 1; t < 0.14; ++k) {
      t += 0.001;
      if (!stalled && t >= stall_at) t += 0.020, stalled = true;  // 20 ms without a cycle
      const bool locked = t >= 0.1;
      m.cycle(t, locked, 0.095, locked ? 0.0 : 1.0, t < 0.13 ? 1.0 : 0.0);
    }
    const auto r = m.meter.report("after");
    ASSERT_EQ(r.size(), 1u);
    EXPECT_NEAR(r[0]["longest_cycle_gap_ms"].get<double>(), 21.0, 1e-6) << "stalled at " << stall_at;
  }
  Meter m;  // a gap before the loss is not the stop's: its cycles 1 ms apart
  for (int k = 1; k <= 140; ++k)
    m.cycle(0.001 * k + (k > 50 ? 0.02 : 0.0), 0.001 * k + (k > 50 ? 0.02 : 0.0) >= 0.12, 0.115, 0.0, 0.0);
  EXPECT_NEAR(m.meter.report("after")[0]["longest_cycle_gap_ms"].get<double>(), 1.0, 1e-6);
}

TEST(StopMeter, ARestartedRobotsTimelineBringsNoOldGap) {
  // a 20 ms gap late in the first timeline (robot time to 1.2 s), then the robot restarts at 0:
  // a stop at 0.1 s of the new timeline had every cycle, and says 1 ms
  Meter m;
  for (int k = 1; k <= 1200; ++k) m.cycle(0.001 * k + (k > 1100 ? 0.02 : 0.0), false, 0.0, 0.0, 0.0);
  for (int k = 1; k <= 140; ++k) m.cycle(0.001 * k, k >= 100, 0.095, 0.0, k < 120 ? 0.5 : 0.0);
  const auto r = m.meter.report("after");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_NEAR(r[0]["longest_cycle_gap_ms"].get<double>(), 1.0, 1e-6);
}

}  // namespace
}  // namespace ulna::teleop
