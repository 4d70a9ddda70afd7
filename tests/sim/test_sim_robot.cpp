// The simulated robot: the model, its consistency with ulna's kinematics, touch, hold, render.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "ulna/arm_kinematics.hpp"
#include "ulna/robot_poses.hpp"
#include "sim/mujoco_model.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::sim {
namespace {

const std::string kScene = std::string(ULNA_MODEL_DIR) + "/scene.xml";
const std::string kRobot = std::string(ULNA_MODEL_DIR) + "/ulna_robot.xml";

SimRobotOptions scene_options() {
  SimRobotOptions o;
  o.model_path = kScene;
  return o;
}

Eigen::Vector3d vec(const double* p) { return {p[0], p[1], p[2]}; }
Eigen::Matrix3d mat(const double* R) {
  Eigen::Matrix3d M;
  M << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
  return M;
}

// --- the model ---------------------------------------------------------------------------

TEST(Model, LoadsWithoutWarningsAndStepsCleanly) {
  for (const auto& path : {kScene, kRobot}) {
    std::vector<std::string> warnings;
    ModelPtr m = load_model(path, &warnings);
    ASSERT_TRUE(m);
    EXPECT_TRUE(warnings.empty()) << path << ": " << (warnings.empty() ? "" : warnings.front());
    DataPtr d(mj_makeData(m.get()));
    for (int k = 0; k < 500; ++k) mj_step(m.get(), d.get());
    for (int w = 0; w < mjNWARNING; ++w) EXPECT_EQ(d->warning[w].number, 0) << path << " warning " << w;
  }
}

TEST(Model, LoadErrorsSayWhy) {
  EXPECT_THROW(load_model("/nonexistent/scene.xml"), std::runtime_error);
  const std::string bad = testing::TempDir() + "ulna_bad.xml";
  std::ofstream(bad) << "<mujoco><worldbody><frame/></worldbody></mujoco>";
  try {
    load_model(bad);
    FAIL() << "a <frame> (not in MuJoCo 2.2.2) should not load";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot load model"), std::string::npos);
  }
}

TEST(Model, HasTheSeedsArmHandUnit) {
  SimRobot robot(scene_options());
  const RobotInfo& info = robot.info();
  const mjModel* m = robot.model();
  // 2 arms x 7 joints (q1..q6 and wrist yaw) + 2 hands x 20 joints, one torque motor each
  EXPECT_EQ(info.joints.size(), 54u);
  EXPECT_EQ(m->nu, 54);
  for (const char* side : {"right", "left"}) {
    const std::string s(side);
    int hand_joints = 0;
    for (const auto& j : info.joints) {
      for (const char* f : {"_thumb_", "_index_", "_middle_", "_ring_", "_little_"}) {
        if (j.name.rfind(s + f, 0) == 0) ++hand_joints;
      }
      EXPECT_GT(j.effort_limit, 0.0) << j.name;
      EXPECT_LT(j.lower, j.upper) << j.name;
    }
    EXPECT_EQ(hand_joints, 20) << side;
    for (const char* f : {"thumb", "index", "middle", "ring", "little", "palm"}) {
      EXPECT_GE(info.touch_index(s + "_" + f + "_touch"), 0) << s << " " << f;
    }
    // human-like masses: upper arm 2 kg, forearm 1.2 kg, hand (subtree) 0.5 kg
    EXPECT_NEAR(m->body_mass[require_id(m, mjOBJ_BODY, s + "_upper_arm")], 2.0, 1e-9);
    EXPECT_NEAR(m->body_mass[require_id(m, mjOBJ_BODY, s + "_forearm")], 1.2, 1e-9);
    EXPECT_NEAR(m->body_subtreemass[require_id(m, mjOBJ_BODY, s + "_hand")], 0.5, 0.01);
    // the elbow bends one way
    const int elbow = require_id(m, mjOBJ_JOINT, s + "_elbow");
    EXPECT_LE(m->jnt_range[2 * elbow + 1], 0.0);
  }
  EXPECT_EQ(info.touch_sensors.size(), 12u);
  // shoulders 0.40 m apart; stereo baseline 6.5 cm
  const ArmModel r = arm_model(m, Side::kRight), l = arm_model(m, Side::kLeft);
  EXPECT_NEAR((r.p_BS_B - l.p_BS_B).norm(), 0.40, 1e-12);
  const int cl = require_id(m, mjOBJ_CAMERA, "head_left"), cr = require_id(m, mjOBJ_CAMERA, "head_right");
  EXPECT_NEAR((vec(m->cam_pos + 3 * cl) - vec(m->cam_pos + 3 * cr)).norm(), 0.065, 1e-12);
  // every geom is named after its body
  for (int g = 0; g < m->ngeom; ++g) {
    const char* gn = mj_id2name(m, mjOBJ_GEOM, g);
    ASSERT_NE(gn, nullptr) << "geom " << g << " has no name";
    const int b = m->geom_bodyid[g];
    if (b == 0) continue;  // world geoms (the floor)
    EXPECT_EQ(std::string(gn).rfind(mj_id2name(m, mjOBJ_BODY, b), 0), 0u) << gn;
  }
  // graspable objects
  EXPECT_GE(mj_name2id(m, mjOBJ_BODY, "cube"), 0);
  EXPECT_GE(mj_name2id(m, mjOBJ_BODY, "cylinder"), 0);
}

TEST(Model, ArmParametersAreReadFromTheModel) {
  SimRobot robot(scene_options());
  for (Side side : {Side::kRight, Side::kLeft}) {
    const ArmModel a = arm_model(robot.model(), side);
    EXPECT_DOUBLE_EQ(a.params.upper_arm, 0.30);
    EXPECT_DOUBLE_EQ(a.params.forearm, 0.25);
    EXPECT_NEAR(a.p_BS_B.y(), side == Side::kRight ? -0.20 : 0.20, 1e-12);
    EXPECT_DOUBLE_EQ(a.params.limits.lower[kElbow], -2.62);
    EXPECT_GE(a.wrist_yaw_id, 0);
  }
}

TEST(Model, AnArmWithoutTheSeedsStructureIsRejected) {
  std::ifstream in(kRobot);
  std::string xml((std::istreambuf_iterator<char>(in)), {});
  const std::string from = "name=\"right_shoulder_roll\" class=\"shoulder_roll\" axis=\"1 0 0\"";
  ASSERT_NE(xml.find(from), std::string::npos);
  xml.replace(xml.find(from), from.size(), "name=\"right_shoulder_roll\" class=\"shoulder_roll\" axis=\"0 1 0\"");
  const std::string path = testing::TempDir() + "ulna_wrong_axis.xml";
  std::ofstream(path) << xml;
  ModelPtr m = load_model(path);
  try {
    arm_model(m.get(), Side::kRight);
    FAIL() << "a wrong axis should be rejected";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("right_shoulder_roll has the wrong axis"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(arm_model(m.get(), Side::kLeft));
}

// --- kinematic consistency: MuJoCo's anchors and orientations = ulna's FK ------------------

TEST(Kinematics, MujocoEqualsUlnaForwardKinematicsBothArms) {
  SimRobot robot(scene_options());
  const mjModel* m = robot.model();
  mjData* d = robot.data();
  std::mt19937_64 rng(3);
  double worst = 0;
  for (Side side : {Side::kRight, Side::kLeft}) {
    const ArmModel a = arm_model(m, side);
    const std::string s(to_string(side));
    const int elbow_j = a.joint_ids[kElbow], wrist_j = a.joint_ids[kWristPitch];
    const int tracker_site = require_id(m, mjOBJ_SITE, s + "_tracker");
    for (int n = 0; n < 2000; ++n) {
      ArmAngles q;
      mj_resetData(m, d);
      for (int i = 0; i < kArmDof; ++i) {
        const int j = a.joint_ids[i];
        std::uniform_real_distribution<double> u(m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
        q[i] = u(rng);
        d->qpos[m->jnt_qposadr[j]] = q[i];
      }
      mj_kinematics(m, d);
      const ArmFrames f = forward_kinematics(a.params, q);
      const Eigen::Vector3d origin = a.p_BS_B;  // the torso is at the world origin
      const double errs[] = {
          (vec(d->xanchor + 3 * elbow_j) - origin - f.elbow.p).norm(),
          (vec(d->xanchor + 3 * wrist_j) - origin - f.tracker.p).norm(),
          (vec(d->site_xpos + 3 * tracker_site) - origin - f.tracker.p).norm(),
          (mat(d->xmat + 9 * a.upper_arm_body) - f.upper_arm.R).cwiseAbs().maxCoeff(),
          (mat(d->xmat + 9 * a.forearm_body) - f.forearm.R).cwiseAbs().maxCoeff(),
          (mat(d->site_xmat + 9 * tracker_site) - f.tracker.R).cwiseAbs().maxCoeff(),
          (mat(d->xmat + 9 * a.hand_body) - f.hand.R).cwiseAbs().maxCoeff(),  // wrist yaw is 0
      };
      for (double e : errs) {
        worst = std::max(worst, e);
        ASSERT_LE(e, 1e-9) << s << " n = " << n;
      }
      // and ulna's IK recovers the angles from MuJoCo's tracker site
      Pose X;
      X.p = vec(d->site_xpos + 3 * tracker_site) - origin;
      X.R = mat(d->site_xmat + 9 * tracker_site);
      const IkResult r = solve_ik(a.params, X, q);
      ASSERT_NE(r.status, IkStatus::kInvalidInput);
      ASSERT_NE(r.status, IkStatus::kInconsistent);
      for (int i = 0; i < kTrackedDof; ++i) ASSERT_NEAR(r.q[i], q[i], 1e-7) << s << " joint " << i;
    }
  }
  RecordProperty("worst_error", testing::PrintToString(worst));
}

// --- dynamics ---------------------------------------------------------------------------------

TEST(Dynamics, GravityHoldKeepsEveryJointWithin1e3Rad) {
  SimRobot robot(scene_options());
  const auto q0 = named_pose(robot.info(), "ready");
  robot.set_joint_positions(q0);
  robot.command_positions(q0);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    robot.step();
    EXPECT_EQ(robot.self_contact_count(), 0);
    for (std::size_t i = 0; i < q0.size(); ++i) worst = std::max(worst, std::abs(robot.joint_positions()[i] - q0[i]));
  }
  EXPECT_NEAR(robot.time(), 2.0, 1e-9);
  EXPECT_LE(worst, 1e-3);
  RecordProperty("worst_deviation_rad", testing::PrintToString(worst));
}

TEST(Dynamics, TorqueCommandsAreClampedToEffortLimits) {
  SimRobot robot(scene_options());
  std::vector<double> tau(robot.info().joints.size(), 1e6);
  tau[3] = std::numeric_limits<double>::quiet_NaN();
  robot.command_torques(tau);
  robot.step();
  const mjData* d = robot.data();
  for (std::size_t i = 0; i < tau.size(); ++i) {
    EXPECT_LE(std::abs(d->ctrl[i]), robot.info().joints[i].effort_limit + 1e-12);
  }
  EXPECT_EQ(d->ctrl[3], 0.0);  // a NaN torque is replaced by zero
}

TEST(Touch, RespondsWhenTheCubeIsDroppedOnAFingertip) {
  SimRobot robot(scene_options());
  const RobotInfo& info = robot.info();
  // Right arm forward, straight, rolled palm-up (q3 + q5 = pi about the arm axis); fingers straight.
  std::vector<double> q(info.joints.size(), 0.0);
  q[info.joint_index("right_shoulder_pitch")] = -1.5707963;
  q[info.joint_index("right_shoulder_yaw")] = 1.5707963;
  q[info.joint_index("right_forearm_roll")] = 1.5707963;
  robot.set_joint_positions(q);
  robot.command_positions(q);
  const mjModel* m = robot.model();
  mjData* d = robot.data();
  const int tip = require_id(m, mjOBJ_SITE, "right_index_touch");
  const int cube = require_id(m, mjOBJ_BODY, "cube");
  const int qadr = m->jnt_qposadr[m->body_jntadr[cube]];
  const int sensor = info.touch_index("right_index_touch");
  ASSERT_GE(sensor, 0);
  EXPECT_EQ(robot.touch()[sensor], 0.0);
  // cube 3 cm above the fingertip pad
  const Eigen::Vector3d above = vec(d->site_xpos + 3 * tip) + Eigen::Vector3d(0, 0, 0.03 + 0.025);
  for (int k = 0; k < 3; ++k) d->qpos[qadr + k] = above[k];
  d->qpos[qadr + 3] = 1;
  d->qpos[qadr + 4] = d->qpos[qadr + 5] = d->qpos[qadr + 6] = 0;
  mj_forward(m, d);
  double peak = 0, other_hand = 0;
  for (int k = 0; k < 300; ++k) {
    robot.step();
    peak = std::max(peak, robot.touch()[sensor]);
    for (std::size_t s = 0; s < info.touch_sensors.size(); ++s) {
      if (info.touch_sensors[s].rfind("left_", 0) == 0) other_hand = std::max(other_hand, robot.touch()[s]);
    }
  }
  EXPECT_GT(peak, 0.1) << "the 0.1 kg cube weighs 0.98 N";
  EXPECT_EQ(other_hand, 0.0);
  RecordProperty("peak_touch_N", testing::PrintToString(peak));
}

// --- rendering ---------------------------------------------------------------------------------

double differing_fraction(const Image& a, const Image& b) {
  long n = 0;
  for (std::size_t i = 0; i + 2 < a.rgb.size(); i += 3) {
    const int dr = std::abs(a.rgb[i] - b.rgb[i]), dg = std::abs(a.rgb[i + 1] - b.rgb[i + 1]),
              db = std::abs(a.rgb[i + 2] - b.rgb[i + 2]);
    if (dr + dg + db > 30) ++n;
  }
  return static_cast<double>(n) / (a.rgb.size() / 3);
}

TEST(Render, StereoImagesShowTheRobotAgainstTheBackground) {
  SimRobot robot(scene_options());
  robot.set_joint_positions(named_pose(robot.info(), "ready"));
  Image pair, left, right, bg_pair, bg_left, bg_right;
  std::string err;
  ASSERT_TRUE(robot.render_stereo(pair, &err)) << err;
  EXPECT_EQ(pair.width, 1280);
  EXPECT_EQ(pair.height, 480);
  split_pair(pair, left, right);
  // background only: hide the robot's geom group
  robot.renderer()->options().geomgroup[1] = 0;
  ASSERT_TRUE(robot.render_stereo(bg_pair, &err));
  robot.renderer()->options().geomgroup[1] = 1;
  split_pair(bg_pair, bg_left, bg_right);
  for (const auto* img : {&left, &right}) {
    // not blank: the pixel values vary
    std::set<int> values(img->rgb.begin(), img->rgb.end());
    EXPECT_GT(values.size(), 50u);
  }
  const double fl = differing_fraction(left, bg_left), fr = differing_fraction(right, bg_right);
  EXPECT_GT(fl, 0.05) << "the robot should cover more than 5% of the left image";
  EXPECT_GT(fr, 0.05);
  // the two eyes see different images (6.5 cm baseline)
  EXPECT_GT(differing_fraction(left, right), 0.01);
  RecordProperty("robot_fraction_left", testing::PrintToString(fl));
}

TEST(Render, UnknownCameraIsAClearError) {
  SimRobot robot(scene_options());
  Image img;
  std::string err;
  EXPECT_FALSE(robot.render("no_such_camera", img, &err));
  EXPECT_EQ(err, "the model has no camera named \"no_such_camera\"");
}

}  // namespace
}  // namespace ulna::sim
