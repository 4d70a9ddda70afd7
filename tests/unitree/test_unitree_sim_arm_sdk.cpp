// ulna's simulated G1 and H1 behind Unitree's interface serve rt/arm_sdk (docs/unitree.md, "The
// simulated G1 behind Unitree's interface"): an independent client written with Cyclone DDS's
// C API (cyclone_client.c --arm-sdk, types by idlc) drives `ulna node robot --protocol
// unitree-hg` over rt/arm_sdk; `ulna run` on its default channel (arm_sdk) completes against
// the simulated G1 and H1. Real time, loopback, serial.
#include <gtest/gtest.h>

#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "unitree/loopback_child.hpp"

namespace ulna {
namespace {

using unitree_test::Child;

std::vector<std::string> node_args(const char* protocol, const char* model, int domain) {
  return {ULNA_CLI,     "node", "robot",    "--protocol",          protocol, "--model", std::string(ULNA_MODEL_DIR) + model,
          "--duration", "40",   "--domain", std::to_string(domain)};
}

TEST(UnitreeSimArmSdk, ACycloneClientDrivesTheSimulatedG1OverArmSdk) {
  const int domain = 140 + static_cast<int>(::getpid() % 30);
  Child node(node_args("unitree-hg", "/unitree_g1/scene.xml", domain));
  Child client({ULNA_CYCLONE_CLIENT, std::to_string(domain), "5", "--arm-sdk"});
  const nlohmann::json c = client.wait(false);
  const nlohmann::json r = node.wait(true);
  std::fprintf(stderr, "client: %s\nnode: %s\n", c.dump().c_str(), r.dump().c_str());
  ASSERT_TRUE(c.contains("left_elbow")) << c.dump();
  ASSERT_TRUE(r.contains("arm_sdk")) << r.dump();
  const auto& a = r["arm_sdk"];
  EXPECT_EQ(c["state_crc_bad"].get<long>(), 0);
  // best effort, as Unitree's: a command lost in transit is not received at all
  const long lost = c["sent"].get<long>() - a["received"].get<long>();
  EXPECT_GE(lost, 0);
  EXPECT_LE(a["crc_bad"].get<long>(), 10);
  EXPECT_GE(a["crc_bad"].get<long>(), 10 - lost) << "the corrupted CRCs dropped, counted";
  EXPECT_LE(a["non_finite"].get<long>(), 5);
  EXPECT_GE(a["non_finite"].get<long>(), 5 - lost) << "the NaN weights dropped, counted";
  EXPECT_LE(a["leg_fields_ignored"].get<long>(), 10);
  EXPECT_GE(a["leg_fields_ignored"].get<long>(), 10 - lost) << "the leg slot ignored, counted";
  EXPECT_EQ(a["received"].get<long>(), a["applied"].get<long>() + a["crc_bad"].get<long>() + a["non_finite"].get<long>());
  EXPECT_EQ(a["weight_max"].get<double>(), 1.0);
  EXPECT_EQ(a["weight_last"].get<double>(), 0.0);
  EXPECT_EQ(r["commands"]["received"].get<long>(), 0) << "nothing on rt/lowcmd";
  EXPECT_FALSE(r["low_level"].get<bool>());
  EXPECT_EQ(a["timeouts"].get<long>(), 1) << "the client fell silent for 1 s at the end: the weight decayed once";
  for (const char* side : {"left_elbow", "right_elbow"}) {
    const auto& e = c[side];  // start, after the dropped commands, end of the hold, weight 0, end [rad]
    const double start = e[0].get<double>(), after_bad = e[1].get<double>(), followed = e[2].get<double>();
    const double at_zero = e[3].get<double>(), end = e[4].get<double>();
    EXPECT_LT(std::abs(after_bad - start), 0.05) << side << ": the dropped commands (+1 rad) did not move it";
    // kp 60 N m/rad against the forearm's and hand's weight (under 8 N m, as for the lowcmd
    // client's kp 100): 8 / 60 = 0.13 rad from the target at most, 0.15 with the rounding
    EXPECT_NEAR(followed - start, -0.4, 0.15) << side << ": followed the ramp at weight 1";
    EXPECT_LT(std::abs(end - at_zero), 0.05) << side << ": the robot's own controller holds where it took back";
  }
  // the elbows' ramp is 0.4 rad/s, 0.0008 rad per 2 ms state; a jump (a hold target far from
  // where the arm is, taken at kp 60) would move an arm motor far faster: at most 5 times the ramp
  EXPECT_LT(c["max_step_rad"].get<double>(), 5 * 0.4 * 0.002) << "motor " << c["max_step_motor"];
}

// A model that is not the protocol's robot (G1's arms served as an H1's, or H1's as a G1's):
// refused before anything is served, naming the model and what is wrong; exit 1.
TEST(UnitreeSimArmSdk, AModelOfAnotherRobotIsRefused) {
  const std::string out = ::testing::TempDir() + "/sim_arm_sdk_refused_" + std::to_string(::getpid()) + ".txt";
  for (const auto& [protocol, model] :
       {std::pair{"unitree-go", "/unitree_g1/scene.xml"}, std::pair{"unitree-hg", "/unitree_h1/scene.xml"}}) {
    const std::string path = std::string(ULNA_MODEL_DIR) + model;
    const std::string cmd = std::string(ULNA_CLI) + " node robot --protocol " + protocol + " --model " + path +
                            " --duration 0.2 --domain 229 >" + out + " 2>&1";
    const int status = std::system(cmd.c_str());
    std::ifstream f(out);
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << protocol << " " << model << ": " << text;
    EXPECT_NE(text.find(path), std::string::npos) << "names the model: " << text;
    EXPECT_NE(text.find(" is not a"), std::string::npos) << "says why: " << text;
  }
  std::filesystem::remove(out);
}

struct SimRobot {
  const char* protocol;  // ulna node robot --protocol and ulna run --robot
  const char* model;
  long motors;
};

/// `ulna run --robot ... --scenario cross-arms` on its default channel (rt/arm_sdk) against
/// ulna's simulated robot behind Unitree's interface.
void cross_arms_on_arm_sdk(const SimRobot& s, const char* robot) {
  const int domain = 170 + static_cast<int>(::getpid() % 30);
  Child node(node_args(s.protocol, s.model, domain));
  const std::string report = ::testing::TempDir() + "/sim_arm_sdk_" + std::to_string(::getpid()) + ".json";
  Child ulna({ULNA_CLI, "run", "--robot", robot, "--model", std::string(ULNA_MODEL_DIR) + s.model, "--scenario", "cross-arms",
              "--domain", std::to_string(domain), "--report", report, "--quiet", "--state-timeout", "40"});
  ulna.wait(false);
  const nlohmann::json r = node.wait(true);
  std::ifstream f(report);
  const nlohmann::json j = f ? nlohmann::json::parse(f, nullptr, false) : nlohmann::json{{"error", "no report"}};
  std::filesystem::remove(report);
  ASSERT_TRUE(j.contains("unitree")) << j.dump().substr(0, 400);
  ASSERT_TRUE(r.contains("arm_sdk")) << r.dump();
  std::fprintf(stderr, "%s: node %s\n  ulna unitree %s\n  tracking %s\n", s.protocol, r.dump().c_str(),
               j["unitree"].dump().c_str(), j["tracking"].dump().c_str());
  EXPECT_EQ(ulna.exit_code, 0);
  EXPECT_EQ(j["unitree"]["channel"], "rt/arm_sdk");
  EXPECT_EQ(j["unitree"]["fault"], "none");
  EXPECT_EQ(j["unitree"]["phase"], "released");
  EXPECT_EQ(j["unitree"]["state_crc_bad"].get<long>(), 0);
  EXPECT_EQ(r["motors_mapped"].get<long>(), s.motors);
  EXPECT_GT(r["arm_sdk"]["applied"].get<long>(), 1000);
  EXPECT_EQ(r["arm_sdk"]["crc_bad"].get<long>(), 0) << "ulna's CRC, verified by the simulated robot";
  EXPECT_EQ(r["arm_sdk"]["leg_fields_ignored"].get<long>(), 0) << "ulna never commands a leg";
  EXPECT_EQ(r["arm_sdk"]["weight_max"].get<double>(), 1.0);
  EXPECT_EQ(r["arm_sdk"]["weight_last"].get<double>(), 0.0) << "released at the end";
  EXPECT_TRUE(r["alarm"].is_null());
  // reported, not compared: the tracking against ulna's own simulation is
  // UnitreeWire.UlnaDrivesTheCyclone*'s, on a robot written independently
  ASSERT_TRUE(j["tracking"]["joint_rms_free_rad"].is_number());
  EXPECT_LE(j["tracking"]["joint_rms_free_rad"].get<double>(), 0.1) << "the simulated robot follows";
  EXPECT_LE(j["unitree"]["gains"]["max_kp_sent"].get<double>(), 100.0) << "within Unitree's clients' stiffness";
}

TEST(UnitreeSimArmSdk, UlnaRunsCrossArmsOnArmSdkAgainstTheSimulatedG1) {
  cross_arms_on_arm_sdk({"unitree-hg", "/unitree_g1/scene.xml", 14}, "unitree-hg");
}

TEST(UnitreeSimArmSdk, UlnaRunsCrossArmsOnArmSdkAgainstTheSimulatedH1) {
  cross_arms_on_arm_sdk({"unitree-go", "/unitree_h1/scene.xml", 8}, "unitree-go");
}

}  // namespace
}  // namespace ulna
