// Gloves and hands: calibration, mapping, force feedback.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "io/glove_json.hpp"
#include "ulna/hand/force_feedback.hpp"
#include "ulna/hand/glove.hpp"

namespace ulna::hand {
namespace {

/// A synthetic calibration sequence of a glove whose true gains and offsets are `truth`'s.
std::vector<CalibrationSample> sequence(const GloveLayout& truth, int per_pose, double noise, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::vector<CalibrationSample> out;
  for (const auto& [pose, angles] : truth.poses) {
    for (int k = 0; k < per_pose; ++k) {
      std::vector<double> a = angles;
      for (double& v : a) v = std::isnan(v) ? 0.2 * n(rng) : v;
      auto raw = raw_for_sensor_angles(truth, a);
      for (double& r : raw) r += n(rng);
      out.push_back({pose, raw});
    }
  }
  return out;
}

TEST(GloveCalibration, RecoversKnownGainsAndOffsetsWithNoise) {
  for (const char* name : {"cyberglove-22", "cyberglove-18"}) {
    GloveLayout truth = builtin_layout(name);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> ge(0.8, 1.25), oe(-25.0, 25.0);
    for (std::size_t i = 0; i < truth.sensors.size(); ++i) {
      truth.gain[i] *= ge(rng);
      truth.offset[i] += oe(rng);
    }
    const CalibrationResult r = calibrate(builtin_layout(name), sequence(truth, 30, 1.0, 4));
    ASSERT_TRUE(r.ok) << name << ": " << (r.problems.empty() ? "" : r.problems.front());
    for (std::size_t i = 0; i < truth.sensors.size(); ++i) {
      EXPECT_NEAR(r.gain[i] / truth.gain[i], 1.0, 0.02) << name << " " << truth.sensors[i];
      EXPECT_NEAR(r.offset[i], truth.offset[i], 1.5) << name << " " << truth.sensors[i];  // raw units
      EXPECT_LT(r.residual[i], 2.0 * M_PI / 180.0);
    }
  }
}

TEST(GloveCalibration, SaysWhenTheSequenceIsNotGoodEnough) {
  const GloveLayout g = builtin_layout("cyberglove-22");
  std::vector<CalibrationSample> s;
  for (const auto& c : sequence(g, 5, 0.5, 1)) {
    if (c.pose == "flat" || c.pose == "fist") s.push_back(c);  // no spread, thumb or wrist poses
  }
  const CalibrationResult r = calibrate(g, s);
  EXPECT_FALSE(r.ok);
  bool abduction = false, wrist = false;
  for (const auto& p : r.problems) {
    abduction = abduction || p.find("middle_index_abduction") != std::string::npos;
    wrist = wrist || p.find("wrist_pitch") != std::string::npos;
  }
  EXPECT_TRUE(abduction);
  EXPECT_TRUE(wrist);
  // a pose held badly shows in the residual of a sensor the sequence moves to several angles
  auto bad = sequence(g, 10, 0.5, 2);
  for (auto& c : bad) {
    if (c.pose == "opposition") c.raw[g.sensor_index("thumb_rotation")] -= 80.0;
  }
  const CalibrationResult rb = calibrate(g, bad);
  EXPECT_FALSE(rb.ok);
}

TEST(GloveMapping, MatchesTheGlovesJointAnglesWithinOneDegree) {
  // Human joint angles within the robot hand's limits -> the sensor angles a 22-sensor glove
  // reads -> raw -> the mapper -> robot targets: equal to the human angles.
  const GloveLayout g = builtin_layout("cyberglove-22");
  RobotHandMap robot = ulna_hand_map();
  std::mt19937_64 rng(5);
  const Eigen::MatrixXd pinv = g.sensor_to_human.completeOrthogonalDecomposition().pseudoInverse();
  for (int h = 0; h < kHumanJoints; ++h) {  // robot-like limits
    robot.lower[h] = -0.3;
    robot.upper[h] = 1.4;
  }
  const GloveMapper m(g, robot);
  double worst = 0;
  for (int n = 0; n < 2000; ++n) {
    Eigen::VectorXd human(kHumanJoints);
    for (int h = 0; h < kHumanJoints; ++h) human[h] = std::uniform_real_distribution<double>(-0.3, 1.4)(rng);
    human[human_joint_index("middle_mcp_abduction")] = 0.0;  // the glove's reference finger
    const Eigen::VectorXd sensors = pinv * human;
    ASSERT_LE((g.sensor_to_human * sensors - human).cwiseAbs().maxCoeff(), 1e-9) << "the glove can measure it";
    const auto raw = raw_for_sensor_angles(g, std::vector<double>(sensors.data(), sensors.data() + sensors.size()));
    const GloveSample s = m.map(0.0, raw);
    worst = std::max({worst, std::abs(s.wrist_pitch - human[0]), std::abs(s.wrist_yaw - human[1])});
    for (int k = 0; k < kHandJoints; ++k) worst = std::max(worst, std::abs(s.hand[k] - human[2 + k]));
  }
  EXPECT_LE(worst, M_PI / 180.0);
  RecordProperty("worst_mapping_error_rad", testing::PrintToString(worst));
}

TEST(GloveMapping, ClampsToTheRobotsLimitsAndCouplesAnEighteenSensorGlovesDip) {
  const GloveLayout g = builtin_layout("cyberglove-18");
  RobotHandMap robot = ulna_hand_map();
  const int pip = human_joint_index("index_pip"), dip = human_joint_index("index_dip");
  robot.upper[pip] = 1.2;
  const GloveMapper m(g, robot);
  std::vector<double> angles(g.sensors.size(), 0.0);
  angles[g.sensor_index("index_pip")] = 1.5;
  const GloveSample s = m.map(0.0, raw_for_sensor_angles(g, angles));
  EXPECT_NEAR(s.hand[pip - 2], 1.2, 1e-12);              // clamped
  EXPECT_NEAR(s.hand[dip - 2], 1.5 * 2.0 / 3.0, 1e-12);  // DIP follows the PIP sensor
}

TEST(GloveConfig, ADifferentRobotHandIsAConfiguration) {
  // a four-finger robot hand with a coupled DIP, described in JSON only
  const nlohmann::json j = nlohmann::json::parse(R"({
    "layout": "joint-angles",
    "robot_hand": {
      "joints": ["index_pip", "index_dip"],
      "map": [{"robot": "index_pip", "human": "index_pip", "weight": 1.0},
              {"robot": "index_dip", "human": "index_pip", "weight": 0.6}]
    }})");
  const io::GloveConfig c = io::glove_config_from_json(j);
  const GloveMapper m(c.layout, c.robot);
  std::vector<double> raw(kHumanJoints, 0.0);
  raw[human_joint_index("index_pip")] = 1.0;
  std::vector<double> human(kHumanJoints), robot(2);
  m.human_angles(raw, human);
  m.robot_targets(human, robot);
  EXPECT_NEAR(robot[0], 1.0, 1e-12);
  EXPECT_NEAR(robot[1], 0.6, 1e-12);
  EXPECT_THROW(io::glove_config_from_json(nlohmann::json::parse(R"({"layout": "mitten"})")), std::invalid_argument);
  EXPECT_THROW(
      io::glove_config_from_json(nlohmann::json::parse(R"({"sensors": ["a"], "map": [{"human": "nose", "sensor": "a"}]})")),
      std::runtime_error);
}

// A robot hand whose joints are not named as ulna's (Unitree's Dex3-1) takes the free hand
// slots in the map's order; a mirrored hand's left weights are its own ("side").
TEST(GloveConfig, AnotherRobotsHandTakesTheFreeSlotsAndEachSideItsOwnWeights) {
  const nlohmann::json j = nlohmann::json::parse(R"({
    "layout": "joint-angles",
    "robot_hand": {
      "joints": ["wrist_pitch", "finger_a", "finger_b"],
      "map": [{"robot": "wrist_pitch", "human": "wrist_pitch"},
              {"robot": "finger_a", "human": "index_mcp_flexion", "weight": 1.0, "side": "right"},
              {"robot": "finger_a", "human": "index_mcp_flexion", "weight": -1.0, "side": "left"},
              {"robot": "finger_b", "human": "middle_pip", "weight": 0.5}]
    }})");
  const io::GloveConfig c = io::glove_config_from_json(j);
  EXPECT_TRUE(c.robot_given);
  const std::vector<int> slots = sample_slots(c.robot);
  EXPECT_EQ(slots, (std::vector<int>{0, 2, 3}));
  const GloveMapper m(c.layout, c.robot);
  std::vector<double> raw(kHumanJoints, 0.0);
  raw[human_joint_index("wrist_pitch")] = 0.1;
  raw[human_joint_index("index_mcp_flexion")] = 0.8;
  raw[human_joint_index("middle_pip")] = 0.6;
  const GloveSample right = m.map(0.0, raw, false), left = m.map(0.0, raw, true);
  EXPECT_NEAR(right.wrist_pitch, 0.1, 1e-12);
  EXPECT_NEAR(right.hand[0], 0.8, 1e-12);
  EXPECT_NEAR(left.hand[0], -0.8, 1e-12);
  EXPECT_NEAR(right.hand[1], 0.3, 1e-12);
  EXPECT_NEAR(left.hand[1], 0.3, 1e-12);  // no side: both hands
  EXPECT_THROW(
      io::glove_config_from_json(nlohmann::json::parse(
          R"({"layout": "joint-angles", "robot_hand": {"joints": ["a"], "map": [{"robot": "a", "human": "index_pip", "side": "up"}]}})")),
      std::runtime_error);
}

TEST(ForceFeedback, IsZeroWithoutContactAndMonotonicInForce) {
  const FeedbackConfig c;
  // no contact: zero, whatever the (small) sensor noise below the threshold
  ForceFeedback f;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> tiny(0.0, 0.02);
  for (int k = 0; k < 2000; ++k) {
    const auto& out = f.update(k * 1e-3, 1e-3, {tiny(rng), tiny(rng), 0, 0, 0}, 0.0, c);
    for (double v : out.force) ASSERT_EQ(v, 0.0);
  }
  // steady contact: the command grows with the force, saturates at the actuator's limit
  double last = -1;
  for (double force : {0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0}) {
    ForceFeedback g;
    for (int k = 0; k < 100; ++k) g.update(k * 1e-3, 1e-3, {0, 0, 0, 0, 0}, 0.0, c);  // baseline
    for (int k = 100; k < 400; ++k) g.update(k * 1e-3, 1e-3, {0, force, 0, 0, 0}, 0.0, c);
    const double v = g.command().force[1];
    EXPECT_GT(v, last) << force;
    EXPECT_LE(v, c.max_force);
    EXPECT_EQ(g.command().force[0], 0.0);
    last = v;
  }
  EXPECT_NEAR(last, c.max_force, 1e-9);
}

TEST(ForceFeedback, IsRateLimitedAndSubtractsTheBaseline) {
  FeedbackConfig c;
  ForceFeedback f;
  for (int k = 0; k < 100; ++k) f.update(k * 1e-3, 1e-3, {0.3, 0, 0, 0, 0}, 0.0, c);  // a sensor that reads 0.3 N at rest
  for (int k = 100; k < 200; ++k) f.update(k * 1e-3, 1e-3, {0.3, 0, 0, 0, 0}, 0.0, c);
  EXPECT_EQ(f.command().force[0], 0.0);
  double prev = 0;
  for (int k = 200; k < 260; ++k) {  // a 10 N step
    const double v = f.update(k * 1e-3, 1e-3, {10.3, 0, 0, 0, 0}, 0.0, c).force[0];
    EXPECT_LE(v - prev, c.rate_limit * 1e-3 + 1e-12);
    prev = v;
  }
  EXPECT_GT(f.command().vibration, 0.0);  // the step is a transient
}

}  // namespace
}  // namespace ulna::hand
