// Any robot's arm (include/ulna/arm_chain.hpp, src/sim/arm_chain_mujoco.hpp), checked against
// MuJoCo's own kinematics: the chain read from the model, its product of exponentials, and the
// elbow-first inverse on the bundled robot, the Unitree H1 and G1 and on arms written here
// with tilted axes, offsets, fewer joints and other naming schemes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <tuple>

#include "sim/arm_chain_mujoco.hpp"
#include "sim/robot_context.hpp"
#include "ulna/scenarios.hpp"
#include "sim/mujoco_model.hpp"
#include "support/allocation_counter.hpp"

namespace ulna {
namespace {

const std::string kModels = std::string(ULNA_SOURCE_DIR) + "/models/";

/// An MJCF of two arms on a torso: `arm` is one arm's bodies (the text "SIDE" becomes r or
/// l, "S" the sign of y), mirrored for the left.
std::string two_arms(const std::string& arm_right, const std::string& arm_left) {
  return "<mujoco model=\"arms\"><compiler angle=\"radian\" autolimits=\"true\"/><worldbody><body name=\"torso\" pos=\"0 0 1\">"
         "<geom type=\"box\" size=\"0.1 0.1 0.2\" mass=\"10\"/>" +
         arm_right + arm_left + "</body></worldbody></mujoco>";
}

std::string write_model(const std::string& name, const std::string& xml) {
  const std::string path = testing::TempDir() + name + ".xml";
  std::ofstream(path) << xml;
  return path;
}

/// A near-seed arm: a tilted shoulder pitch axis, roll and yaw joints apart from it, an elbow
/// off the upper-arm axis, a roll that misses the elbow (offsets in cm, like a real humanoid's).
std::string near_arm(const char* side, double s, bool roll, const char* names) {
  std::string n = names;  // "snake": right_shoulder_pitch_joint; "camel": RShoulderPitch
  auto J = [&](const char* what) {
    if (n == "camel") return std::string(side[0] == 'r' ? "R" : "L") + what;
    std::string w = what, out = side;
    for (char ch : w) {
      if (std::isupper(static_cast<unsigned char>(ch))) out += '_';
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    }
    return out + "_joint";
  };
  char buf[2048];
  std::snprintf(
      buf, sizeof buf,
      "<body name=\"%s_shoulder_pitch_link\" pos=\"0.0 %g 0.25\" quat=\"0.976296 %g 0 0\">"
      "<joint name=\"%s\" axis=\"0 1 0\" range=\"-2.9 2.9\"/><geom type=\"sphere\" size=\"0.04\" mass=\"1\"/>"
      "<body name=\"%s_shoulder_roll_link\" pos=\"0 %g -0.02\">"
      "<joint name=\"%s\" axis=\"1 0 0\" range=\"-1.6 1.6\"/><geom type=\"sphere\" size=\"0.03\" mass=\"0.5\"/>"
      "<body name=\"%s_shoulder_yaw_link\" pos=\"0.01 0 -0.05\">"
      "<joint name=\"%s\" axis=\"0 0 1\" range=\"-2.6 2.6\"/><geom type=\"capsule\" fromto=\"0 0 0 0 0 -0.2\" size=\"0.03\" "
      "mass=\"1\"/>"
      "<body name=\"%s_elbow_link\" pos=\"0.019 0 -0.22\">"
      "<joint name=\"%s\" axis=\"0 1 0\" range=\"-1.2 2.6\"/><geom type=\"capsule\" fromto=\"0 0 0 0.2 0 0\" size=\"0.025\" "
      "mass=\"0.6\"/>"
      "%s"
      "</body></body></body></body>",
      side, s * 0.15, s * 0.216440, J("ShoulderPitch").c_str(), side, s * 0.057, J("ShoulderRoll").c_str(), side,
      J("ShoulderYaw").c_str(), side, J("Elbow").c_str(),
      roll ? (std::string("<body name=\"") + side + "_wrist_roll_link\" pos=\"0.1 " + std::to_string(s * 0.002) +
              " -0.01\"><joint name=\"" + J("WristRoll") +
              "\" axis=\"1 0 0\" range=\"-2 2\"/>"
              "<geom type=\"capsule\" fromto=\"0 0 0 0.1 0 0\" size=\"0.02\" mass=\"0.3\"/>"
              "<body name=\"" +
              side + "_hand\" pos=\"0.1 0 0\"><joint name=\"" + J("WristPitch") +
              "\" axis=\"0 1 0\" range=\"-1.6 1.6\"/><geom type=\"box\" size=\"0.04 0.02 0.05\" mass=\"0.3\"/></body></body>")
                 .c_str()
           : "");
  return buf;
}

struct RoundTrip {
  long total = 0, exact = 0, flagged = 0, wrong_but_ok = 0;
  double worst_exact = 0.0, median_iterations = 0.0;
};

/// MuJoCo's tracker pose for random joints within limits -> the inverse -> MuJoCo's pose of
/// the returned joints; for chains of 5 or more joints the whole pose must come back (1e-9 m,
/// 1e-9 rad), for 4-joint chains the elbow and the forearm's direction.
RoundTrip round_trip(const mjModel* m, const ArmChain& c, int n, std::uint64_t seed) {
  mjData* d = mj_makeData(m);
  std::mt19937_64 rng(seed);
  ChainIkSolver ik(c);
  RoundTrip out;
  std::vector<int> iterations;
  for (int k = 0; k < n; ++k) {
    ChainAngles q{};
    for (int i = 0; i < c.size(); ++i) {
      const auto& j = c.joints[static_cast<std::size_t>(i)];
      q[i] = std::uniform_real_distribution<double>(j.lower, j.upper)(rng);
    }
    const sim::MujocoChainPose want = sim::mujoco_chain_pose(m, d, c, q);
    const ChainIkResult r = ik.solve(want.X_WT);
    const sim::MujocoChainPose got = sim::mujoco_chain_pose(m, d, c, r.q);
    double err = (got.p_WE - want.p_WE).norm();
    const Eigen::Vector3d fa = got.X_WT.R * c.f_T, fb = want.X_WT.R * c.f_T;
    err = std::max(err, std::atan2(fa.cross(fb).norm(), fa.dot(fb)));
    if (c.size() >= 5) err = std::max({err, (got.X_WT.p - want.X_WT.p).norm(), rotation_distance(got.X_WT.R, want.X_WT.R)});
    ++out.total;
    iterations.push_back(r.iterations);
    if (err <= 1e-9) {
      ++out.exact;
      out.worst_exact = std::max(out.worst_exact, err);
    } else if (r.status != IkStatus::kOk) {
      ++out.flagged;
    } else {
      ++out.wrong_but_ok;
    }
  }
  std::sort(iterations.begin(), iterations.end());
  out.median_iterations = iterations[iterations.size() / 2];
  mj_deleteData(d);
  return out;
}

void expect_round_trips(const std::string& path, const std::array<ChainClass, 2>& classes, int n = 2000) {
  const sim::ModelPtr m = sim::load_model(path);
  const auto chains = sim::read_arm_chains(m.get());
  for (int s = 0; s < 2; ++s) {
    const ArmChain& c = chains[static_cast<std::size_t>(s)];
    EXPECT_EQ(c.cls, classes[static_cast<std::size_t>(s)]) << path << " " << to_string(c.side) << ": " << to_string(c.cls);
    // the product of exponentials is MuJoCo's kinematics
    mjData* d = mj_makeData(m.get());
    std::mt19937_64 rng(11);
    double worst = 0;
    for (int k = 0; k < 200; ++k) {
      ChainAngles q{};
      for (int i = 0; i < c.size(); ++i) {
        q[i] = std::uniform_real_distribution<double>(c.joints[i].lower, c.joints[i].upper)(rng);
      }
      const ChainPose a = chain_fk(c, q);
      const sim::MujocoChainPose b = sim::mujoco_chain_pose(m.get(), d, c, q);
      worst = std::max({worst, (a.X_WT.p - b.X_WT.p).norm(), rotation_distance(a.X_WT.R, b.X_WT.R)});
    }
    mj_deleteData(d);
    EXPECT_LE(worst, 1e-12) << path << ": the chain's kinematics against MuJoCo's";
    const RoundTrip r = round_trip(m.get(), c, n, 100 + static_cast<std::uint64_t>(s));
    EXPECT_GE(r.exact, r.total * 999 / 1000)
        << path << " " << to_string(c.side) << ": " << r.exact << " of " << r.total << " exact";
    EXPECT_EQ(r.wrong_but_ok, 0) << path << ": every pose not reached carries a status";
    testing::Test::RecordProperty(to_string(c.side).data() + std::string("_exact"),
                                  std::to_string(r.exact) + "/" + std::to_string(r.total));
    testing::Test::RecordProperty(to_string(c.side).data() + std::string("_median_iterations"),
                                  std::to_string(r.median_iterations));
  }
}

TEST(ArmChain, TheBundledRobotsArmsAreTheSeedsClassAndSolvedInClosedForm) {
  expect_round_trips(kModels + "scene.xml", {ChainClass::kSeed, ChainClass::kSeed});
  const sim::ModelPtr m = sim::load_model(kModels + "scene.xml");
  const ArmChain c = sim::read_arm_chain(m.get(), Side::kRight);
  ASSERT_EQ(c.size(), 5);
  EXPECT_EQ(c.joints[3].name, "right_elbow");
  EXPECT_EQ(c.joints[4].name, "right_forearm_roll");
  EXPECT_EQ(c.tracker_site, "right_tracker");
  ASSERT_EQ(c.wrist.size(), 2u);
  EXPECT_EQ(c.wrist[0].name, "right_wrist_pitch");
  EXPECT_NEAR(c.upper_arm, 0.30, 1e-12);
  EXPECT_NEAR(c.forearm, 0.25, 1e-12);
  EXPECT_LE(c.shoulder_miss, 1e-12);
  // seed-class poses need no Levenberg-Marquardt step
  ChainIkSolver ik(c);
  ChainAngles q{};
  q[0] = -0.7, q[1] = -0.3, q[2] = 0.4, q[3] = -1.1, q[4] = 0.5;
  const ChainIkResult r = ik.solve(chain_fk(c, q).X_WT);
  EXPECT_EQ(r.status, IkStatus::kOk);
  EXPECT_EQ(r.iterations, 0);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r.q[i], q[i], 1e-9) << i;
}

TEST(ArmChain, UnitreeH1sFourJointArmsGetTheElbowAndTheForearmDirection) {
  expect_round_trips(kModels + "unitree_h1/scene.xml", {ChainClass::kNoRoll, ChainClass::kNoRoll});
}

TEST(ArmChain, UnitreeG1sArmsAreNearTheSeedAndSolvedExactly) {
  expect_round_trips(kModels + "unitree_g1/scene.xml", {ChainClass::kNearSeed, ChainClass::kNearSeed});
  const sim::ModelPtr m = sim::load_model(kModels + "unitree_g1/scene.xml");
  const ArmChain c = sim::read_arm_chain(m.get(), Side::kLeft);
  EXPECT_EQ(c.joints[3].name, "left_elbow_joint");
  EXPECT_EQ(c.joints[4].name, "left_wrist_roll_joint");
  EXPECT_EQ(c.wrist.size(), 2u) << "wrist pitch and yaw; the fingers are not the arm's";
}

TEST(ArmChain, ArmsWithTiltedAxesAndOffsetsUnderOtherNamingSchemes) {
  // snake_case with _joint suffixes, 5 joints (a roll that misses the elbow) and 4
  const std::string snake =
      write_model("snake", two_arms(near_arm("right", -1, true, "snake"), near_arm("left", 1, true, "snake")));
  expect_round_trips(snake, {ChainClass::kNearSeed, ChainClass::kNearSeed});
  const std::string four =
      write_model("four", two_arms(near_arm("right", -1, false, "snake"), near_arm("left", 1, false, "snake")));
  expect_round_trips(four, {ChainClass::kNoRoll, ChainClass::kNoRoll});
  // RShoulderPitch / RElbow / RWristRoll (camel case, one-letter sides)
  const std::string camel = write_model("camel", two_arms(near_arm("r", -1, true, "camel"), near_arm("l", 1, true, "camel")));
  const sim::ModelPtr m = sim::load_model(camel);
  const ArmChain c = sim::read_arm_chain(m.get(), Side::kRight);
  ASSERT_EQ(c.size(), 5);
  EXPECT_EQ(c.joints[0].name, "RShoulderPitch");
  EXPECT_EQ(c.joints[4].name, "RWristRoll");
  expect_round_trips(camel, {ChainClass::kNearSeed, ChainClass::kNearSeed}, 500);
}

TEST(ArmChain, GivenChainsAndTrackerBodiesOverrideTheNames) {
  const std::string path =
      write_model("given", two_arms(near_arm("right", -1, true, "snake"), near_arm("left", 1, true, "snake")));
  const sim::ModelPtr m = sim::load_model(path);
  std::array<sim::ChainSpec, 2> specs;
  sim::parse_chain_option("right=right_shoulder_pitch_joint,right_shoulder_roll_joint,right_shoulder_yaw_joint,right_elbow_joint",
                          specs, false);
  sim::parse_chain_option("right=right_hand", specs, true);
  const ArmChain c = sim::read_arm_chain(m.get(), Side::kRight, specs[0]);
  EXPECT_EQ(c.size(), 4);
  EXPECT_EQ(c.tracker_body, "right_hand");
  EXPECT_THROW(sim::parse_chain_option("middle=a,b", specs, false), std::runtime_error);
  specs[0].joints = {"right_elbow_joint", "right_shoulder_pitch_joint"};
  EXPECT_THROW(sim::read_arm_chain(m.get(), Side::kRight, specs[0]), std::runtime_error) << "out of the tree's order";
  specs[0].joints = {"no_such_joint"};
  EXPECT_THROW(sim::read_arm_chain(m.get(), Side::kRight, specs[0]), std::runtime_error);
  // a model without elbows says what it looked for
  const std::string none = write_model("none", two_arms("", ""));
  const sim::ModelPtr mn = sim::load_model(none);
  try {
    sim::read_arm_chain(mn.get(), Side::kLeft);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no left elbow: looked for"), std::string::npos) << e.what();
  }
}

// A given chain is one path down the tree: a joint named twice (it was once solved ok: fk
// sets that joint once, the IK moved it twice), or joints out of order, is a ChainSpecError;
// ArmChain::classify refuses a joint twice from any source.
TEST(ArmChain, AGivenChainNamesEachJointOnceOnOnePath) {
  const std::string path =
      write_model("twice", two_arms(near_arm("right", -1, true, "snake"), near_arm("left", 1, true, "snake")));
  const sim::ModelPtr m = sim::load_model(path);
  sim::ChainSpec spec;
  for (const auto& joints : std::vector<std::vector<std::string>>{
           {"right_shoulder_pitch_joint", "right_shoulder_pitch_joint", "right_shoulder_yaw_joint", "right_elbow_joint"},
           {"right_shoulder_pitch_joint", "right_shoulder_roll_joint", "right_shoulder_pitch_joint", "right_elbow_joint"},
           {"right_shoulder_pitch_joint", "right_shoulder_roll_joint", "left_shoulder_yaw_joint", "right_elbow_joint"},
           {"right_shoulder_roll_joint", "right_shoulder_pitch_joint", "right_shoulder_yaw_joint", "right_elbow_joint"}}) {
    spec.joints = joints;
    EXPECT_THROW(sim::read_arm_chain(m.get(), Side::kRight, spec), sim::ChainSpecError)
        << joints[0] << ", " << joints[1] << ", " << joints[2];
  }
  std::array<sim::ChainSpec, 2> specs;
  EXPECT_THROW(sim::parse_chain_option("right=a,b,a", specs, false), sim::ChainSpecError);
  EXPECT_THROW(sim::parse_chain_option("right=", specs, true), sim::ChainSpecError) << "no tracker body";
  sim::parse_chain_option("left=a,b", specs, false);
  EXPECT_THROW(sim::parse_chain_option("left=c,d", specs, false), sim::ChainSpecError) << "a side given twice";
  ArmChain c = sim::read_arm_chain(m.get(), Side::kRight);
  c.joints[2] = c.joints[1];
  EXPECT_THROW(c.classify(c.joints.back().point + c.joints.back().axis), std::invalid_argument);
}

TEST(ArmChain, UnnamedJointsOneArmAndARollAtTheElbowAreReadAsTheyAre) {
  // a one-armed robot whose joints and bodies have no names but the elbow, and whose forearm
  // roll sits at the elbow with nothing after it
  const std::string arm =
      "<body name=\"upper\" pos=\"0 -0.2 0.3\"><joint axis=\"0 1 0\" range=\"-3 3\"/><joint axis=\"1 0 0\" range=\"-1.5 1.5\"/>"
      "<joint axis=\"0 0 1\" range=\"-3 3\"/><geom type=\"capsule\" fromto=\"0 0 0 0 0 -0.3\" size=\"0.03\" mass=\"1\"/>"
      "<body pos=\"0 0 -0.3\"><joint name=\"right_elbow\" axis=\"0 1 0\" range=\"-2.5 0\"/><joint axis=\"0 0 1\" range=\"-3 3\"/>"
      "<geom type=\"capsule\" fromto=\"0 0 0 0 0 -0.25\" size=\"0.025\" mass=\"0.8\"/></body></body>";
  const std::string path = write_model("onearm", two_arms(arm, ""));
  const sim::ModelPtr m = sim::load_model(path);
  const ArmChain c = sim::read_arm_chain(m.get(), Side::kRight);
  ASSERT_EQ(c.size(), 5);
  EXPECT_EQ(c.roll, 4) << "the roll at the elbow, its axis along the forearm (from the body's centre of mass)";
  EXPECT_EQ(c.cls, ChainClass::kSeed);
  EXPECT_THROW(sim::read_arm_chain(m.get(), Side::kLeft), std::runtime_error) << "no left arm";
  // MuJoCo's kinematics through the ids, not the made-up names
  mjData* d = mj_makeData(m.get());
  ChainAngles q{};
  q[0] = 0.3, q[1] = -0.2, q[2] = 0.4, q[3] = -1.0, q[4] = 0.7;
  const sim::MujocoChainPose a = sim::mujoco_chain_pose(m.get(), d, c, q);
  const ChainPose b = chain_fk(c, q);
  EXPECT_LE((a.X_WT.p - b.X_WT.p).norm() + rotation_distance(a.X_WT.R, b.X_WT.R), 1e-12);
  mj_deleteData(d);
  const RoundTrip r = round_trip(m.get(), c, 500, 7);
  EXPECT_EQ(r.exact, r.total);
}

TEST(ArmChain, AUrdfIsReadThroughMuJoCosLoader) {
  std::string u =
      "<robot name=\"arms\"><mujoco><compiler discardvisual=\"true\" fusestatic=\"false\"/></mujoco>"
      "<link name=\"torso\"><inertial><mass value=\"10\"/><inertia ixx=\"0.1\" iyy=\"0.1\" izz=\"0.1\" ixy=\"0\" ixz=\"0\" "
      "iyz=\"0\"/></inertial></link>";
  const char* names[] = {"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "forearm_roll", "wrist_pitch"};
  const char* axes[] = {"0 1 0", "1 0 0", "0 0 1", "0 1 0", "0 0 1", "0 1 0"};
  for (const std::string side : {"right", "left"}) {
    const std::string y = side == "right" ? "-0.2" : "0.2";
    const std::string origins[] = {"0 " + y + " 0.3", "0 0 0", "0.01 0 -0.05", "0 0 -0.25", "0 0 0", "0 0 -0.22"};
    std::string parent = "torso";
    for (int i = 0; i < 6; ++i) {
      const std::string link = side + "_link" + std::to_string(i);
      u += "<link name=\"" + link +
           "\"><inertial><mass value=\"0.5\"/><origin xyz=\"0 0 -0.05\"/><inertia ixx=\"0.001\" iyy=\"0.001\" "
           "izz=\"0.001\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision><geometry><sphere "
           "radius=\"0.03\"/></geometry></collision></link>";
      u += "<joint name=\"" + side + "_" + names[i] + "\" type=\"revolute\"><parent link=\"" + parent + "\"/><child link=\"" +
           link + "\"/><origin xyz=\"" + origins[i] + "\"/><axis xyz=\"" + axes[i] +
           "\"/><limit lower=\"-2.5\" upper=\"2.5\" effort=\"20\" velocity=\"3\"/></joint>";
      parent = link;
    }
  }
  const std::string path = testing::TempDir() + "arms.urdf";
  std::ofstream(path) << u + "</robot>";
  const sim::ModelPtr m = sim::load_model(path);
  const auto chains = sim::read_arm_chains(m.get());
  for (const ArmChain& c : chains) {
    ASSERT_EQ(c.size(), 5) << "to the forearm roll; the wrist pitch after it";
    EXPECT_EQ(c.cls, ChainClass::kNearSeed) << "the yaw joint 1 cm off the shoulder";
    const RoundTrip r = round_trip(m.get(), c, 1000, 9);
    EXPECT_GE(r.exact, 999) << to_string(c.side);
    EXPECT_EQ(r.wrong_but_ok, 0);
    RecordProperty(std::string(to_string(c.side)) + "_exact", std::to_string(r.exact) + "/" + std::to_string(r.total));
  }
}

TEST(ArmChain, UnreachablePosesPlaceTheElbowFirstAndSayHowFarTheRestIs) {
  const sim::ModelPtr m = sim::load_model(kModels + "unitree_h1/scene.xml");
  const ArmChain c = sim::read_arm_chain(m.get(), Side::kRight);
  ChainIkSolver ik(c);
  ChainAngles q = zero_configuration(c);
  q[0] = -0.5, q[1] = -0.3, q[2] = 0.2, q[3] = 1.0;
  Pose X = chain_fk(c, q).X_WT;
  // turn the forearm about the elbow point: the elbow stays reachable, the direction does not
  // (the 4-joint arm cannot follow a forearm rolled and tilted out of its plane)
  const Eigen::Vector3d e = X.R * c.p_TE + X.p;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.4).normalized()).toRotationMatrix();
  X.R = turn * X.R;
  X.p = turn * (X.p - e) + e;
  const ChainIkResult r = ik.solve(X);
  EXPECT_LE(r.residual_elbow, 1e-9) << "the elbow first";
  EXPECT_GT(r.residual_direction, 1e-3);
  EXPECT_NE(r.status, IkStatus::kOk);
  // an elbow beyond the upper arm's reach: placed as near as the arm comes
  Pose far = chain_fk(c, q).X_WT;
  far.p += Eigen::Vector3d(0.5, 0, 0);
  const ChainIkResult f = ik.solve(far);
  EXPECT_NE(f.status, IkStatus::kOk);
  EXPECT_GT(f.residual_elbow, 0.1);
  // NaN is refused, nothing solved
  Pose bad = far;
  bad.p.x() = std::nan("");
  EXPECT_EQ(ik.solve(bad).status, IkStatus::kInvalidInput);
}

TEST(ArmChain, TheHumanoidsAreRobotsToTheSimulatorTheirBaseFoundWithoutATorsoBody) {
  for (const auto& [file, joints, touch] :
       {std::tuple{"unitree_h1/scene.xml", 8u, 0u}, std::tuple{"unitree_g1/scene.xml", 28u, 8u}}) {
    const sim::ModelPtr m = sim::load_model(kModels + file);
    EXPECT_STREQ(mj_id2name(m.get(), mjOBJ_BODY, sim::robot_root_body(m.get())), "pelvis") << file;
    const sim::RobotJoints r = sim::robot_joints(m.get());
    EXPECT_EQ(r.info.joints.size(), joints) << file << ": every motor's joint, the table's objects not";
    EXPECT_EQ(r.info.touch_sensors.size(), touch) << file;
    EXPECT_FALSE(sim::is_robot_body(m.get(), mj_name2id(m.get(), mjOBJ_BODY, "cube"))) << file;
  }
}

// A third-party humanoid not written for ulna (Booster T1, from MuJoCo Menagerie's parameters):
// two joints named for the elbow, of which the one whose axis runs across the upper arm bends
// it; the arm reads as three shoulder joints and an elbow (no roll) and round-trips through
// MuJoCo's kinematics like H1's.
TEST(ArmChain, ABoosterT1sArmsAreReadByTheirGeometryNotTheirNames) {
  const std::string path = std::string(ULNA_SOURCE_DIR) + "/tests/data/booster_t1_arms.xml";
  expect_round_trips(path, {ChainClass::kNoRoll, ChainClass::kNoRoll});
  const sim::ModelPtr m = sim::load_model(path);
  const ArmChain c = sim::read_arm_chain(m.get(), Side::kRight);
  ASSERT_EQ(c.size(), 4);
  EXPECT_EQ(c.joints[static_cast<std::size_t>(c.elbow)].name, "Right_Elbow_Yaw");
}

TEST(ArmChain, SolvingAllocatesNothing) {
  const sim::ModelPtr m = sim::load_model(kModels + "unitree_g1/scene.xml");
  const ArmChain c = sim::read_arm_chain(m.get(), Side::kRight);
  ChainIkSolver ik(c);
  ChainAngles q = zero_configuration(c);
  q[3] = 0.8;
  const Pose X = chain_fk(c, q).X_WT;
  Eigen::internal::set_is_malloc_allowed(false);
  test::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    ik.reset(zero_configuration(c));
    (void)ik.solve(X);
    (void)chain_fk(c, q);
  }
  const long allocations = scope.count();
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(allocations, 0);
  static_assert(noexcept(ik.solve(X)));
}

// The controller drives any arm with the seed's targets (seed_map, drive_chain): the seed's
// tracker pose for random seed angles, mapped onto the chain and solved, puts the chain's elbow
// on the seed arm's upper-arm ray from the shoulder centre (at the chain's own distance) and its
// forearm the same way (and, with a roll, the whole forearm orientation), wherever the chain's
// limits allow; and the chain's zero configuration is the seed's with the roll at 0.
TEST(ArmChain, TheSeedsTargetsPlaceAnyArmsElbowAndForearm) {
  for (const char* robot : {"unitree_h1", "unitree_g1"}) {
    const sim::ModelPtr m = sim::load_model(kModels + robot + "/scene.xml");
    const auto arms = sim::robot_arm_models(m.get());
    for (int s = 0; s < 2; ++s) {
      ASSERT_TRUE(arms[s].chain) << robot;
      const ArmChain& c = *arms[s].chain;
      const SeedMap& map = arms[s].seed;
      EXPECT_DOUBLE_EQ(map.params.upper_arm, c.upper_arm);
      EXPECT_DOUBLE_EQ(map.params.forearm, c.forearm);
      // the zero configuration is its own target
      const ChainAngles z = zero_configuration(c);
      const ChainPose fz = chain_fk(c, z);
      EXPECT_LT(std::abs((map.X_WS.R.transpose() * (fz.p_WE - map.X_WS.p)).norm() - c.upper_arm), 1e-12) << robot;
      std::mt19937 rng(11 + s);
      ChainIkSolver ik(c);
      int ok = 0;
      for (int k = 0; k < 500; ++k) {
        ArmAngles qs{};  // the seed's arm anywhere on its branch
        qs[0] = std::uniform_real_distribution<double>(-2.0, 1.0)(rng);
        qs[1] = std::uniform_real_distribution<double>(-0.5, 0.5)(rng);
        qs[2] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
        qs[3] = std::uniform_real_distribution<double>(-2.0, -0.2)(rng);
        qs[4] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
        const Pose X_ST = tracker_pose(map.params, qs);
        ik.reset(z);
        const ChainIkResult r = drive_chain(ik, map, X_ST);
        if (r.status != IkStatus::kOk) continue;  // beyond the chain's limits: clamped, said so
        ++ok;
        const ChainPose g = chain_fk(c, r.q);
        const Eigen::Vector3d u = (X_ST.p + map.params.forearm * X_ST.R.col(2)).normalized();
        const Eigen::Vector3d elbow_S = map.X_WS.R.transpose() * (g.p_WE - map.X_WS.p);
        const Eigen::Vector3d f_S = map.X_WS.R.transpose() * g.X_WT.R * c.f_T;
        EXPECT_LT((elbow_S - u * u.dot(elbow_S)).norm(), 1e-9) << robot << ": the elbow on the ray";
        EXPECT_GT(u.dot(elbow_S), 0.5 * c.upper_arm) << robot;
        EXPECT_LT((f_S + X_ST.R.col(2)).norm(), 1e-9) << robot << ": the forearm's direction";
        if (c.roll >= 0) {  // and the roll: the whole orientation
          EXPECT_LT(rotation_distance(map.X_WS.R.transpose() * g.X_WT.R * map.R_TsT.transpose(), X_ST.R), 1e-9) << robot;
        }
      }
      EXPECT_GT(ok, 0) << robot << ": no seed pose within the chain's reach";
    }
  }
}

// The forward kinematics' Denavit-Hartenberg frames (ArmChain::classify) against the product of
// exponentials written out here, on chains with the awkward pairs: parallel axes apart,
// coincident axes, antiparallel axes, intersecting axes, skew axes, nearly parallel axes,
// random tilts and points.
TEST(ArmChain, ForwardKinematicsEqualsTheProductOfExponentialsOnAnyAxes) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rodrigues = [](const Eigen::Vector3d& w, double a) { return Eigen::AngleAxisd(a, w).toRotationMatrix(); };
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  // axes and points per chain: the fixed awkward one, then random ones
  std::vector<std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>> chains = {
      {{Y, {0, 0, 0}}, {Y, {0, 0, -0.1}}, {Y, {0, 0, -0.1}}, {-Y, {0.02, 0, -0.3}}, {Z, {0.02, 0, -0.3}}},
      {{Z, {0, 0, 0}}, {X, {0, 0, 0}}, {Y, {0, 0.01, -0.05}}, {Y, {0.03, 0, -0.25}}, {X, {0, 0, -0.3}}},
  };
  // nearly parallel neighbours, 1e-10 to 0.1 rad apart (the common normal's feet ill-conditioned),
  // on both sides of where the kinematics turns to the whole transform (1e-2)
  for (double tilt : {1e-10, 1e-8, 1e-6, 1e-4, 1e-3, 9.9e-3, 1.01e-2, 3e-2, 0.1}) {
    const Eigen::Vector3d Yt = (Y + tilt * X).normalized(), Zt = (Z + tilt * Y).normalized();
    chains.push_back(
        {{Y, {0, 0, 0}}, {Yt, {0.02, 0.01, -0.1}}, {Zt, {0.02, 0.0, -0.3}}, {Z, {0.03, 0.01, -0.3}}, {Yt, {0.0, 0.0, -0.5}}});
  }
  for (int k = 0; k < 20; ++k) {
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> c;
    const int n = 1 + k % 8;
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d axis(u(rng), u(rng), u(rng));
      if (i > 0 && k % 3 == 0) axis = c.back().first;  // parallel to the one before
      c.push_back({axis.normalized(), 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng))});
    }
    chains.push_back(c);
  }
  for (std::size_t k = 0; k < chains.size(); ++k) {
    ArmChain c;
    for (std::size_t i = 0; i < chains[k].size(); ++i) {
      ChainJoint j;
      j.name = "j";
      j.name += std::to_string(i);  // (not "j" + ...: GCC 12's -Wrestrict false positive)
      j.axis = chains[k][i].first;
      j.point = chains[k][i].second;
      j.q0 = 0.1 * static_cast<double>(i);
      c.joints.push_back(j);
    }
    c.elbow = c.size() > 1 ? c.size() - 1 : 0;
    c.X_WT0.R = rodrigues(Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized(), 1.0);
    c.X_WT0.p = Eigen::Vector3d(0.05, -0.02, -0.55);
    if (c.size() > 1) {
      c.classify(Eigen::Vector3d(0.1, 0.0, -0.6));
    } else {  // classify needs an elbow after a shoulder joint: derive the frames through a two-joint chain's first
      ArmChain two = c;
      ChainJoint extra;
      extra.name = "extra";
      extra.point = Eigen::Vector3d(0, 0, -0.3);
      two.joints.push_back(extra);
      two.elbow = 1;
      two.classify(Eigen::Vector3d(0.1, 0.0, -0.6));
      c = two;
    }
    for (int trial = 0; trial < 200; ++trial) {
      ChainAngles q{};
      for (int i = 0; i < c.size(); ++i) q[i] = 4.0 * u(rng);
      Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
      Eigen::Vector3d t = Eigen::Vector3d::Zero();
      for (int i = 0; i < c.size(); ++i) {  // X = exp(xi_1 (q_1 - q0_1)) ... X_WT0
        const ChainJoint& j = c.joints[static_cast<std::size_t>(i)];
        const Eigen::Matrix3d Ri = rodrigues(j.axis, q[i] - j.q0);
        t = R * (j.point - Ri * j.point) + t;
        R = R * Ri;
      }
      const ChainPose f = chain_fk(c, q);
      EXPECT_LT((f.X_WT.p - (R * c.X_WT0.p + t)).norm(), 1e-12) << "chain " << k << ", trial " << trial;
      EXPECT_LT(rotation_distance(f.X_WT.R, R * c.X_WT0.R), 1e-12) << "chain " << k << ", trial " << trial;
    }
  }
}

TEST(ArmChain, OnlyArmsOfTheSeedsRolesAreDrivenByTheController) {
  ArmChain c;
  c.side = Side::kRight;
  for (int i = 0; i < 6; ++i) {
    ChainJoint j;
    j.name = std::string(1, static_cast<char>('a' + i));
    j.axis = i % 2 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    j.point = Eigen::Vector3d(0, 0, -0.1 * (i >= 4 ? i - 2 : 0));
    c.joints.push_back(j);
  }
  c.elbow = 4;  // a clavicle: four joints before the elbow
  c.X_WT0.p = Eigen::Vector3d(0, 0, -0.5);
  c.classify(Eigen::Vector3d(0, 0, -0.5));
  try {
    (void)seed_map(c, Eigen::Matrix3d::Identity());
    ADD_FAILURE() << "a chain of six joints was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("seed's roles"), std::string::npos) << e.what();
  }
}

// Unitree G1's Dex3-1 hands driven through their map (models/unitree_g1/hand.json): the
// controller's hand slots are G1's seven hand joints, and closing the operator's hand
// (scenarios' hand_closure) closes both robot hands: the thumb meets the fingertips, by
// MuJoCo's own kinematics.
TEST(ArmChain, UnitreeG1sHandsCloseWithTheOperatorsThroughTheirMap) {
  const sim::RobotContext ctx = sim::load_robot(kModels + "unitree_g1/scene.xml");
  ASSERT_TRUE(ctx.hand_map);
  const control::ControlSetup setup = ctx.control_setup();
  const mjModel* m = ctx.model.get();
  const sim::DataPtr d(mj_makeData(m));
  const hand::GloveMapper mapper(hand::builtin_layout("joint-angles"), *ctx.hand_map);
  auto site = [&](const std::string& n) {
    const int i = mj_name2id(m, mjOBJ_SITE, n.c_str());
    return Eigen::Vector3d(d->site_xpos[3 * i], d->site_xpos[3 * i + 1], d->site_xpos[3 * i + 2]);
  };
  for (int s = 0; s < 2; ++s) {
    const std::string side = s == 0 ? "right_" : "left_";
    int driven = 0;
    for (int k = kArmDof + 1; k < control::kSideJoints; ++k) {
      const int i = setup.joints[s][k];
      if (i >= static_cast<int>(ctx.info.joints.size())) continue;
      ++driven;
      EXPECT_EQ(ctx.info.joints[i].name.rfind(side + "hand_", 0), 0u) << ctx.info.joints[i].name;
    }
    EXPECT_EQ(driven, 7) << side;
    double last = 1e9;
    for (double c : {0.0, 0.25, 0.5, 0.75}) {
      std::array<double, hand::kHumanJoints> raw{};
      const auto h = hand_closure(c);
      for (int k = 0; k < kHandJoints; ++k) raw[static_cast<std::size_t>(2 + k)] = h[static_cast<std::size_t>(k)];
      const GloveSample g = mapper.map(0.0, raw, s == 1);
      mj_resetData(m, d.get());
      for (int k = 0; k < kHandJoints; ++k) {
        const int i = setup.joints[s][kArmDof + 1 + k];
        if (i >= static_cast<int>(ctx.info.joints.size())) continue;
        const int j = mj_name2id(m, mjOBJ_JOINT, ctx.info.joints[i].name.c_str());
        d->qpos[m->jnt_qposadr[j]] =
            std::clamp(g.hand[static_cast<std::size_t>(k)], ctx.info.joints[i].lower, ctx.info.joints[i].upper);
      }
      mj_kinematics(m, d.get());
      const double gap = (site(side + "thumb_touch") - site(side + "index_touch")).norm();
      EXPECT_LT(gap, last) << side << " closure " << c;
      last = gap;
    }
    EXPECT_LT(last, 0.04) << side << ": the thumb meets the index finger";
  }
}

}  // namespace
}  // namespace ulna
