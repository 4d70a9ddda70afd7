// The robot's neck aimed by the operator's head (include/ulna/control/neck.hpp): the solver
// against closed forms and round trips on random necks, the head samples' checks on a fake
// clock, and the controller on the bundled robot with a neck (models/scene_neck.xml) in
// MuJoCo: the head looks where the operator's head looks (MuJoCo's own head frame), holds its
// weight, holds when the input stops, rejects bad samples, stops under the interlock and for
// an arm in its way.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>

#include "teleop/teleop.hpp"
#include "ulna/control/avoidance.hpp"
#include "ulna/control/controller.hpp"
#include "ulna/control/neck.hpp"
#include "ulna/robot_poses.hpp"
#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::control {
namespace {

const std::string kNeckModel = std::string(ULNA_MODEL_DIR) + "/scene_neck.xml";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double a) { return Eigen::AngleAxisd(a, axis.normalized()).toRotationMatrix(); }

NeckChain chain_of(std::initializer_list<Eigen::Vector3d> axes, double limit) {
  NeckChain c;
  for (const auto& a : axes) {
    c.axis_B[c.n] = a.normalized();
    c.lower[c.n] = -limit;
    c.upper[c.n] = limit;
    ++c.n;
  }
  return c;
}

TEST(NeckSolver, AYawPitchNeckAimsTheHeadAsTheClosedFormDoes) {
  // yaw about Z, then pitch about the yawed Y (positive: nose down): the forward axis
  // g = (cos p cos y, cos p sin y, -sin p), so y = atan2(g_y, g_x), p = atan2(-g_z, |g_xy|),
  // whatever the head's roll
  const NeckChain c = chain_of({Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY()}, 1.5);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> yaw(-1.4, 1.4), pitch(-1.2, 1.2), roll(-0.6, 0.6);
  std::array<double, kMaxNeckJoints> theta{};
  double worst = 0.0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Matrix3d R = rot(Eigen::Vector3d::UnitZ(), yaw(rng)) * rot(Eigen::Vector3d::UnitY(), pitch(rng)) *
                              rot(Eigen::Vector3d::UnitX(), roll(rng));
    const Eigen::Vector3d g = R.col(0);
    if (i % 50 == 0) theta = {};  // cold starts too
    const double residual = solve_neck(c, R, theta);
    EXPECT_LT(residual, 1e-9);
    worst = std::max({worst, std::abs(theta[0] - std::atan2(g.y(), g.x())),
                      std::abs(theta[1] - std::atan2(-g.z(), std::hypot(g.x(), g.y())))});
    EXPECT_EQ(theta[2], 0.0) << "no third joint";
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(NeckSolver, AThreeJointNeckComesBackFromItsOwnRotation) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0), a(-1.0, 1.0);
  for (int i = 0; i < 300; ++i) {
    // yaw-pitch-roll, and necks of random axes (each a little off the others)
    const NeckChain c = i < 100 ? chain_of({Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()}, 1.2)
                                : chain_of({Eigen::Vector3d(u(rng), u(rng), 1.5), Eigen::Vector3d(u(rng), 1.5, u(rng)),
                                            Eigen::Vector3d(1.5, u(rng), u(rng))},
                                           1.2);
    const std::array<double, 3> truth{a(rng), 0.9 * a(rng), a(rng)};
    const Eigen::Matrix3d R = neck_rotation(c, truth);
    // from a nearby start (the last cycle's solution)
    std::array<double, kMaxNeckJoints> theta{truth[0] + 0.2 * a(rng), truth[1] + 0.2 * a(rng), truth[2] + 0.2 * a(rng)};
    EXPECT_LT(solve_neck(c, R, theta), 1e-9) << i;
    EXPECT_LT(rotation_distance(neck_rotation(c, theta), R), 1e-9);
    if (i < 100) {  // Z-Y-X angles are unique while |pitch| < 90 degrees
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(theta[k], truth[k], 1e-9) << i << " joint " << k;
    }
  }
}

TEST(NeckSolver, StaysInsideItsLimitsAndAOneJointNeckTurnsToward) {
  const NeckChain c = chain_of({Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY()}, 0.5);
  std::array<double, kMaxNeckJoints> theta{};
  const Eigen::Matrix3d far = rot(Eigen::Vector3d::UnitZ(), 1.2) * rot(Eigen::Vector3d::UnitY(), -0.9);
  const double residual = solve_neck(c, far, theta);
  EXPECT_EQ(theta[0], 0.5);
  EXPECT_EQ(theta[1], -0.5);
  EXPECT_GT(residual, 0.5) << "what it cannot reach, it says";
  const NeckChain yaw = chain_of({Eigen::Vector3d::UnitZ()}, 1.5);
  theta = {};
  solve_neck(yaw, rot(Eigen::Vector3d::UnitZ(), 0.7) * rot(Eigen::Vector3d::UnitY(), 0.4), theta);
  EXPECT_NEAR(theta[0], 0.7, 1e-9) << "the gaze's heading";
}

HeadSample head_at(double t, const Eigen::Matrix3d& R) {
  HeadSample h;
  h.t = t;
  h.q_CH = Eigen::Quaterniond(R);
  return h;
}

TEST(HeadCheck, RejectsAndCountsBadSamplesOnAFakeClock) {
  const NeckConfig c;
  HeadTrack track;
  const Eigen::Matrix3d look = rot(Eigen::Vector3d::UnitZ(), 0.3);
  EXPECT_EQ(check_head(c, track, head_at(0.00, look), 0.00), InputVerdict::kAccepted);
  HeadSample nan = head_at(0.01, look);
  nan.q_CH.x() = kNaN;
  EXPECT_EQ(check_head(c, track, nan, 0.01), InputVerdict::kInvalid);
  HeadSample scaled = head_at(0.01, look);
  scaled.q_CH.coeffs() *= 1.5;
  EXPECT_EQ(check_head(c, track, scaled, 0.01), InputVerdict::kInvalid) << "not a unit quaternion";
  EXPECT_EQ(check_head(c, track, head_at(0.01, rot(Eigen::Vector3d::UnitZ(), 2.5)), 0.01), InputVerdict::kOutside)
      << "looking behind: the operator turned away";
  EXPECT_EQ(check_head(c, track, head_at(0.00, look), 0.01), InputVerdict::kFrozen) << "the same time stamp";
  // 1.2 rad further, samples 2 ms apart: beyond jump_angle + turn_rate * (time since the last
  // accepted one) for all jump_confirm of them
  const Eigen::Matrix3d away = rot(Eigen::Vector3d::UnitZ(), 1.5);
  ASSERT_GT(1.2, c.jump_angle + c.turn_rate * 0.002 * c.jump_confirm);
  double t = 0.0;
  for (int k = 1; k < c.jump_confirm; ++k) {
    t += 0.002;
    EXPECT_EQ(check_head(c, track, head_at(t, away), t), InputVerdict::kJump) << k;
  }
  t += 0.002;
  EXPECT_EQ(check_head(c, track, head_at(t, away), t), InputVerdict::kReanchored) << "confirmed: the head is there";
  EXPECT_LT(track.last.angularDistance(Eigen::Quaterniond(away)), 1e-12);
  EXPECT_EQ(track.t_seen, t);
}

/// A robot with a neck (the bundled one by default: its torso and head bodies, its neck's yaw
/// and pitch joints), its controller, driven cycle by cycle.
struct NeckModel {
  std::string path = kNeckModel;
  std::string torso = "torso", head = "head", yaw = "neck_yaw", pitch = "neck_pitch";
};
struct NeckRig {
  NeckModel m;
  sim::RobotContext ctx;
  sim::SimRobot robot;
  ControlConfig config;
  Controller ctl;
  OperatorSlots slots;
  std::vector<double> tau = std::vector<double>(robot.info().joints.size(), 0.0);
  int yaw = robot.info().joint_index(m.yaw), pitch = robot.info().joint_index(m.pitch);

  explicit NeckRig(bool avoidance = true, NeckModel model = {})
      : m(std::move(model)),
        ctx(sim::load_robot(m.path)),
        robot([&] {
          sim::SimRobotOptions ro;
          ro.model_path = m.path;
          return ro;
        }()),
        config([&] {
          ControlConfig c;
          c.avoidance.enabled = avoidance;
          return c;
        }()),
        ctl(config, ctx.control_setup()) {
    robot.set_joint_positions(ctx.pose("ready"));
    ctl.reset(robot.joint_positions(), robot.time());
  }
  void cycle() {
    ctl.step(robot.time(), robot.joint_positions(), robot.joint_velocities(), robot.touch(), slots, tau);
    robot.command_torques(tau);
    robot.step();
  }
  /// `seconds` of cycles with a head sample at 90 Hz (none if `R` is null).
  void run(double seconds, const Eigen::Matrix3d* R) {
    const int cycles = static_cast<int>(std::lround(seconds / robot.info().control_period));
    for (int k = 0; k < cycles; ++k) {
      if (R && k % 11 == 0) slots.head.write(head_at(robot.time(), *R));
      cycle();
    }
  }
  /// The head turning from `from` to `to` in `seconds` (slerp, 90 Hz samples), then still there.
  void turn(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to, double seconds) {
    const Eigen::Quaterniond a(from), b(to);
    const int cycles = static_cast<int>(std::lround(seconds / robot.info().control_period));
    for (int k = 0; k < cycles; ++k) {
      if (k % 11 == 0) slots.head.write(head_at(robot.time(), a.slerp(static_cast<double>(k) / cycles, b).toRotationMatrix()));
      cycle();
    }
  }
  /// The head's forward axis in the torso's frame, from MuJoCo's own kinematics.
  Eigen::Vector3d mujoco_gaze() {
    mjData* d = robot.data();
    mj_kinematics(robot.model(), d);
    const int head = mj_name2id(robot.model(), mjOBJ_BODY, m.head.c_str());
    const int torso = mj_name2id(robot.model(), mjOBJ_BODY, m.torso.c_str());
    Eigen::Matrix3d R_WH, R_WT;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        R_WH(r, c) = d->xmat[9 * head + 3 * r + c];
        R_WT(r, c) = d->xmat[9 * torso + 3 * r + c];
      }
    }
    return R_WT.transpose() * R_WH.col(0);
  }
};

TEST(Neck, IsFoundByNameOnTheBundledNeckAndNowhereElse) {
  NeckRig rig;
  const NeckSetup& n = rig.ctl.neck();
  ASSERT_EQ(n.chain.n, 2);
  EXPECT_EQ(n.joints[0], rig.yaw) << "from the torso out";
  EXPECT_EQ(n.joints[1], rig.pitch);
  EXPECT_NEAR((n.chain.axis_B[0] - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((n.chain.axis_B[1] - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  // another robot's, by its own names (Booster T1's AAHead_yaw and Head_pitch)
  const sim::RobotContext t1 = sim::load_robot(std::string(ULNA_SOURCE_DIR) + "/tests/data/booster_t1_arms.xml");
  const NeckSetup t1_neck = t1.control_setup().neck;
  ASSERT_EQ(t1_neck.chain.n, 2);
  EXPECT_EQ(t1.info.joints[static_cast<std::size_t>(t1_neck.joints[0])].name, "AAHead_yaw");
  EXPECT_EQ(t1.info.joints[static_cast<std::size_t>(t1_neck.joints[1])].name, "Head_pitch");
  for (const char* model : {"/scene.xml", "/unitree_g1/scene.xml", "/unitree_h1/scene.xml"}) {
    EXPECT_EQ(sim::load_robot(std::string(ULNA_MODEL_DIR) + model).control_setup().neck.chain.n, 0) << model;
  }
}

// The neck's joints and bodies change nothing else: with no head input the robot with a neck
// runs cross-arms exactly as the robot without (once, the neck's capsule touching the
// world-fixed torso, a contact MuJoCo keeps, changed the arms' command tracking threefold)
TEST(Neck, WithoutAHeadTheRobotWithANeckRunsAsTheOneWithout) {
  auto run = [](const std::string& model) {
    teleop::RunOptions o;
    o.model = std::string(ULNA_MODEL_DIR) + model;
    o.scenario = "cross-arms";
    return teleop::run(o);
  };
  const nlohmann::json plain = run("/scene.xml"), neck = run("/scene_neck.xml");
  for (const char* k : {"joint_rms_rad", "command_rms_rad", "wrist_pos_rms_m"}) {
    // to rounding: the neck's model reaches the head through the neck's bodies, a sum of other
    // offsets, so the head's distances (measured by the avoidance) differ in their last bits
    const double a = neck["tracking"][k].get<double>(), b = plain["tracking"][k].get<double>();
    EXPECT_NEAR(a, b, 1e-12 * std::abs(b)) << k;
  }
  EXPECT_EQ(neck["self_contacts"], plain["self_contacts"]);
  EXPECT_EQ(neck["avoidance"], plain["avoidance"]);
  EXPECT_EQ(neck["neck"]["joints"], nlohmann::json({"neck_yaw", "neck_pitch"}));
  EXPECT_EQ(neck["neck"]["head_samples"], 0);
  EXPECT_FALSE(plain.contains("neck"));
}

TEST(Neck, TheHeadLooksWhereTheOperatorLooksAndHoldsItsWeight) {
  for (const NeckModel& model :
       {NeckModel{},
        // Booster T1 (MuJoCo Menagerie's, tests/data): AAHead_yaw, then Head_pitch
        NeckModel{std::string(ULNA_SOURCE_DIR) + "/tests/data/booster_t1_arms.xml", "Trunk", "H2", "AAHead_yaw", "Head_pitch"}}) {
    SCOPED_TRACE(model.path);
    NeckRig rig(true, model);
    ASSERT_EQ(rig.ctl.neck().chain.n, 2);
    // without a head sample the neck holds its rest, the head's weight held
    rig.run(1.0, nullptr);
    EXPECT_LT(std::abs(rig.robot.joint_positions()[rig.pitch]), 0.01);
    std::mt19937 rng(4);
    const NeckChain& chain = rig.ctl.neck().chain;  // looks within this neck's reach
    std::uniform_real_distribution<double> yaw(-1.2, 1.2),
        pitch(std::max(-0.5, chain.lower[1] + 0.05), std::min(0.6, chain.upper[1] - 0.05)), roll(-0.3, 0.3);
    Eigen::Matrix3d last = Eigen::Matrix3d::Identity();
    for (int i = 0; i < 4; ++i) {
      const Eigen::Matrix3d R = rot(Eigen::Vector3d::UnitZ(), yaw(rng)) * rot(Eigen::Vector3d::UnitY(), pitch(rng)) *
                                rot(Eigen::Vector3d::UnitX(), roll(rng));
      rig.turn(last, R, 0.5);  // a person's head turns in about half a second
      rig.run(1.5, &R);
      last = R;
      const Eigen::Vector3d g = rig.mujoco_gaze();
      const double gaze_error = std::atan2(g.cross(R.col(0)).norm(), g.dot(R.col(0)));
      std::printf("  look %d: MuJoCo's head forward axis %.2e rad from the operator's (neck %.3f, %.3f rad)\n", i, gaze_error,
                  rig.robot.joint_positions()[rig.yaw], rig.robot.joint_positions()[rig.pitch]);
      EXPECT_LT(gaze_error, 0.01) << "MuJoCo's head looks where the operator's head looks, look " << i;
      EXPECT_LT(rig.ctl.neck_residual(), 1e-9);
      EXPECT_TRUE(rig.ctl.neck_following());
    }
    const auto& c = rig.ctl.counters();
    EXPECT_GT(c.head.samples, 700);
    EXPECT_EQ(c.head.rejected, 0);
    EXPECT_EQ(c.nan_commands, 0);
  }
}

// The head's samples are One Euro filtered as a tracker's: a headset's jitter reaches the neck's
// targets smaller
TEST(Neck, TheHeadsJitterIsFiltered) {
  NeckRig rig;
  std::mt19937 rng(6);
  std::normal_distribution<double> jitter(0.0, 0.005);  // [rad] per axis
  const Eigen::Matrix3d R = rot(Eigen::Vector3d::UnitZ(), 0.3);
  rig.run(1.0, &R);
  double in2 = 0.0, out2 = 0.0;
  long n = 0;
  for (int k = 0; k < 3000; ++k) {
    if (k % 11 == 0) {
      const double e = jitter(rng);
      rig.slots.head.write(
          head_at(rig.robot.time(), rot(Eigen::Vector3d::UnitZ(), 0.3 + e) * rot(Eigen::Vector3d::UnitY(), jitter(rng))));
      in2 += e * e;
      ++n;
    }
    rig.cycle();
    if (k % 11 == 5) out2 += std::pow(rig.ctl.targets()[rig.yaw] - 0.3, 2);
  }
  const double in = std::sqrt(in2 / n), out = std::sqrt(out2 / n);
  std::printf("  jitter: head yaw RMS %.4f rad, the neck's yaw target RMS %.4f rad\n", in, out);
  EXPECT_LT(out, 0.5 * in);
}

TEST(Neck, HoldsWhenTheHeadStopsAndNeverMovesOnABadSample) {
  NeckRig rig;
  const Eigen::Matrix3d R = rot(Eigen::Vector3d::UnitZ(), 0.6) * rot(Eigen::Vector3d::UnitY(), 0.3);
  rig.run(2.0, &R);
  const double yaw0 = rig.ctl.commands()[rig.yaw], pitch0 = rig.ctl.commands()[rig.pitch];
  // the headset stops sending: the neck holds where it is (counted once)
  rig.run(1.5, nullptr);
  EXPECT_EQ(rig.ctl.counters().head.dropouts, 1);
  EXPECT_FALSE(rig.ctl.neck_following());
  EXPECT_NEAR(rig.ctl.commands()[rig.yaw], yaw0, 1e-3);
  EXPECT_NEAR(rig.ctl.commands()[rig.pitch], pitch0, 1e-3);
  EXPECT_NEAR(rig.robot.joint_positions()[rig.pitch], pitch0, 0.01) << "the head's weight held";
  // NaN, a jump, a look behind: rejected, counted, nothing moves
  const Eigen::Matrix3d ahead = rot(Eigen::Vector3d::UnitZ(), 0.6) * rot(Eigen::Vector3d::UnitY(), 0.3);
  rig.run(0.5, &ahead);  // the input back, where the head is
  const long rejected0 = rig.ctl.counters().head.rejected;
  double moved = 0.0;  // the neck's command, as far as it got from where it was, while the spikes came
  auto measure = [&] {
    rig.cycle();
    moved = std::max({moved, std::abs(rig.ctl.commands()[rig.yaw] - yaw0), std::abs(rig.ctl.commands()[rig.pitch] - pitch0)});
  };
  auto spike = [&](const HeadSample& h) {
    rig.slots.head.write(h);
    measure();
  };
  HeadSample bad = head_at(rig.robot.time(), ahead);
  bad.q_CH.w() = kNaN;
  spike(bad);
  spike(head_at(rig.robot.time(), rot(Eigen::Vector3d::UnitZ(), -0.6)));  // 1.2 rad in 1 ms
  spike(head_at(rig.robot.time(), rot(Eigen::Vector3d::UnitZ(), 3.0)));
  for (int k = 0; k < 100; ++k) {  // and 0.1 s on, the good samples again
    if (k % 11 == 0) rig.slots.head.write(head_at(rig.robot.time(), ahead));
    measure();
  }
  EXPECT_LT(moved, 1e-3) << "the spikes never reached the command";
  const auto& c = rig.ctl.counters();
  EXPECT_EQ(c.head.rejected - rejected0, 3);
  EXPECT_EQ(c.head.invalid, 1);
  EXPECT_EQ(c.head.jumps, 1);
  EXPECT_EQ(c.head.outside, 1);
  EXPECT_NEAR(rig.ctl.commands()[rig.yaw], yaw0, 1e-3) << "the spikes never reached the command";
  EXPECT_EQ(c.nan_commands, 0);
}

// After a gap in the head's samples the neck follows again: at once after a short one (a
// headset's Wi-Fi hiccup), its velocity limit ramped up from 0 after one as long as an arm's
// safe stop (stale_stop)
TEST(Neck, AShortGapFollowsAtOnceALongOneRampsUp) {
  NeckRig rig;
  const auto& c = rig.config;
  // the head turning left at 2 rad/s from `from` for 0.25 s: the neck's fastest command velocity
  auto turn_from = [&](double from) {
    const double t0 = rig.robot.time();
    double fastest = 0.0;
    for (int k = 0; k < 250; ++k) {
      if (k % 11 == 0)
        rig.slots.head.write(head_at(rig.robot.time(), rot(Eigen::Vector3d::UnitZ(), from + 2.0 * (rig.robot.time() - t0))));
      rig.cycle();
      fastest = std::max(fastest, rig.ctl.command_velocities()[rig.yaw]);
    }
    return fastest;
  };
  const Eigen::Matrix3d ahead = Eigen::Matrix3d::Identity();
  rig.run(1.5, &ahead);
  rig.run(2 * c.mode.stale_hold, nullptr);  // a short gap: stale, then back
  EXPECT_EQ(rig.ctl.counters().head.dropouts, 1);
  const double after_short = turn_from(0.0);
  const double yaw = 0.5;  // where that turn ended
  const Eigen::Matrix3d there = rot(Eigen::Vector3d::UnitZ(), yaw);
  rig.run(1.0, &there);
  rig.run(2 * c.mode.stale_stop, nullptr);  // a long gap
  const double after_long = turn_from(yaw);
  std::printf("  the neck's fastest command in 0.25 s of a 2 rad/s turn: %.2f rad/s after a %.2f s gap, %.2f after %.2f s\n",
              after_short, 2 * c.mode.stale_hold, after_long, 2 * c.mode.stale_stop);
  EXPECT_GT(after_short, 1.5) << "a short gap: the neck follows at once";
  EXPECT_LE(after_long, c.neck.max_velocity * 0.25 / c.shaping.ramp_time + 1e-9) << "a long one: the velocity limit ramps from 0";
}

TEST(Neck, AMeasuredNaNHoldsTheNeckWithFiniteTorques) {
  NeckRig rig;
  const Eigen::Matrix3d R =
      rot(Eigen::Vector3d::UnitZ(), 0.4) * rot(Eigen::Vector3d::UnitY(), 0.4);  // nodding: the head's weight on the pitch
  rig.run(1.0, &R);
  std::vector<double> q(rig.robot.joint_positions().begin(), rig.robot.joint_positions().end());
  q[static_cast<std::size_t>(rig.pitch)] = kNaN;
  rig.ctl.step(rig.robot.time(), q, rig.robot.joint_velocities(), rig.robot.touch(), rig.slots, rig.tau);
  for (double t : rig.tau) ASSERT_TRUE(std::isfinite(t));
  EXPECT_EQ(rig.ctl.counters().command_faults, 1);
  // the pitch (unmeasured) holds its last command with the head's weight there: the model's
  // gravity torque at that configuration, independently from MuJoCo (the bias force at rest)
  {
    mjData* d = rig.robot.data();
    std::vector<double> qvel(static_cast<std::size_t>(rig.robot.model()->nv));
    std::copy(d->qvel, d->qvel + rig.robot.model()->nv, qvel.begin());
    std::fill(d->qvel, d->qvel + rig.robot.model()->nv, 0.0);
    d->qpos[rig.robot.qpos_adr(rig.pitch)] = rig.ctl.commands()[rig.pitch];
    mj_forward(rig.robot.model(), d);
    const double gravity = d->qfrc_bias[rig.robot.dof_adr(rig.pitch)];
    std::copy(qvel.begin(), qvel.end(), d->qvel);
    EXPECT_NEAR(rig.tau[rig.pitch], gravity, 1e-6 + 1e-6 * std::abs(gravity)) << "MuJoCo's gravity on the pitch";
    EXPECT_NE(rig.tau[rig.pitch], 0.0);
  }
  rig.robot.command_torques(rig.tau);
  rig.robot.step();
  rig.run(1.0, &R);
  EXPECT_NEAR(rig.robot.joint_positions()[rig.yaw], 0.4, 0.01) << "and follows again";
}

TEST(Neck, TheInterlockStopsTheNeck) {
  NeckRig rig;
  const Eigen::Matrix3d left = rot(Eigen::Vector3d::UnitZ(), -1.0), right = rot(Eigen::Vector3d::UnitZ(), 1.0);
  rig.run(1.5, &left);
  // the head turns fast toward the right; the interlock engages halfway
  rig.run(0.15, &right);
  rig.ctl.set_interlock(true);
  const double at = rig.ctl.commands()[rig.yaw];
  rig.run(1.0, &right);
  const double v = rig.ctl.command_velocities()[rig.yaw];
  EXPECT_LT(std::abs(v), 1e-6) << "at rest";
  // from at most max_velocity, stopped within max_acceleration: v^2 / 2a further on
  const auto& n = rig.config.neck;
  EXPECT_LT(std::abs(rig.ctl.commands()[rig.yaw] - at), n.max_velocity * n.max_velocity / (2 * n.max_acceleration) + 1e-6);
  EXPECT_LT(rig.ctl.commands()[rig.yaw], 0.9) << "did not go on to the head";
  rig.ctl.set_interlock(false);
  rig.run(2.0, &right);
  EXPECT_NEAR(rig.robot.joint_positions()[rig.yaw], 1.0, 0.01) << "released: it follows again";
}

TEST(Neck, AvoidanceStopsTheHeadTurningIntoAnArm) {
  // the head nodding toward a hand held before the face is slowed and never reaches it; nodding
  // away is free (the pitch moves the head's sphere; the yaw turns it about its own centre)
  const sim::RobotContext ctx = sim::load_robot(kNeckModel);
  const geometry::GeometryModel& G = ctx.geometry;
  const ControlSetup setup = ctx.control_setup();
  const int head_body = G.joints[static_cast<std::size_t>(G.joint_index("neck_yaw"))].body;
  const int head_end = G.bodies[static_cast<std::size_t>(head_body)].subtree_end;
  auto in_head = [&](int b) { return b >= head_body && b < head_end; };
  AvoidanceConfig ac;
  ShapingConfig sc;
  const std::size_t n = ctx.info.joints.size();
  std::vector<double> q(n, 0.0), v(n, 0.0), a(n, 0.0), q_prev(n, 0.0), v_prev(n, 0.0), config = ctx.config0;
  // a posture with the right hand near the head: random arm postures until one is 15-40 mm away
  std::mt19937 rng(5);
  geometry::GeometryData data = geometry::make_data(G);
  const std::vector<double> ready = named_pose(ctx.info, "ready");
  bool found = false;
  for (int tries = 0; tries < 20000 && !found; ++tries) {
    q = ready;
    for (int k = 0; k < kArmDof; ++k) {
      const int i = setup.joints[0][k];
      q[i] = std::uniform_real_distribution<double>(ctx.info.joints[i].lower, ctx.info.joints[i].upper)(rng);
    }
    ctx.write_configuration(q, config);
    geometry::forward_kinematics(G, data, config);
    geometry::check_interference(G, data, {0.06});
    const double d = data.min_distance[static_cast<int>(geometry::Category::kBody)];
    double head_d = std::numeric_limits<double>::infinity();
    for (std::size_t p = 0; p < G.pairs.size(); ++p) {
      const int ba = G.geoms[G.pairs[p].a].body, bb = G.geoms[G.pairs[p].b].body;
      const bool head_pair = in_head(ba) || in_head(bb);
      if (head_pair && data.pairs[p].exact) head_d = std::min(head_d, data.pairs[p].distance);
    }
    found = head_d > 0.015 && head_d < 0.04 && d > 0.0 && d == head_d;
  }
  ASSERT_TRUE(found) << "no posture with the hand beside the head";
  const int pitch = ctx.info.joint_index("neck_pitch");
  const std::array<int, 2> neck_joints{ctx.info.joint_index("neck_yaw"), pitch};
  const AvoidanceNeck neck{neck_joints, 30.0};
  // which way is toward the hand: the distance after a small turn each way
  auto head_distance_after = [&](double dpitch) {
    std::vector<double> qq = q;
    qq[pitch] += dpitch;
    ctx.write_configuration(qq, config);
    geometry::forward_kinematics(G, data, config);
    geometry::check_interference(G, data, {0.06});
    return data.min_distance[static_cast<int>(geometry::Category::kBody)];
  };
  const double toward = head_distance_after(0.05) < head_distance_after(-0.05) ? 1.0 : -1.0;
  double end_distance = 0.0;
  auto turn = [&](double dir) {
    Avoidance av(G, head_body);
    std::vector<double> qc = q, qp = q, vc(n, 0.0), vp(n, 0.0), acc(n, 0.0);
    for (int k = 0; k < 100; ++k) {  // still: the distances known, the first cycle's caution released
      av.apply(ac, sc, setup.joints, neck, ctx.robot_to_config, config, false, 0.001, {qc, vc, acc, qp, vp});
    }
    for (int k = 0; k < 300; ++k) {  // the neck commanded at 1 rad/s, 0.3 rad in all
      qp = qc;
      vp = vc;
      qc[pitch] += dir * 0.001;
      vc[pitch] = dir;
      av.apply(ac, sc, setup.joints, neck, ctx.robot_to_config, config, false, 0.001, {qc, vc, acc, qp, vp});
    }
    end_distance = av.predicted_min_distance()[static_cast<int>(geometry::Category::kBody)];
    return std::abs(qc[pitch] - q[pitch]);
  };
  const double free_turn = turn(-toward);
  EXPECT_NEAR(free_turn, 0.3, 1e-9) << "nodding away is never slowed";
  const double blocked_turn = turn(toward);
  std::printf("  nodding 0.3 rad: away %.4f rad, toward the hand %.4f rad, the head then %.1f mm from it\n", free_turn,
              blocked_turn, 1e3 * end_distance);
  EXPECT_LT(blocked_turn, free_turn - 0.01) << "nodding toward the hand is slowed";
  EXPECT_GT(end_distance, 0.0) << "and never reaches it";
}

}  // namespace
}  // namespace ulna::control
