// Bringing up a Unitree robot safely (docs/unitree.md, "Bringing up a real G1 or H1"), against
// programs written with Cyclone DDS (the DDS Unitree's robots use), loopback only, serial:
//   - `ulna run --unitree-channel lowcmd` drives every motor only with the robot's locomotion
//     controller released: a fake motion switcher (tests/unitree/cyclone_motion_switcher.c,
//     types by idlc from idl/unitree_api.idl) answers CheckMode with an active mode, and ulna
//     refuses; with --release-locomotion it releases it (one ReleaseMode) and drives; with no
//     switcher at all it says the switcher did not answer; rt/arm_sdk needs none of this;
//   - `ulna unitree check`: ready against ulna's simulated G1 and the Cyclone G1, not ready
//     (no rt/lowstate) against nothing.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "unitree/loopback_child.hpp"

namespace ulna {
namespace {

using unitree_test::Child;
using unitree_test::kStderrToOwnFile;

int domain_for(int k) { return 200 + static_cast<int>((::getpid() + 3 * k) % 30); }

/// The fake motion switcher on `domain` with `mode` ("" released).
/// `how`: "" as a switcher should, "--stuck" (a release that does not take), "--wrong-id"
/// (every answer with another request's id).
std::vector<std::string> switcher(int domain, const char* mode, const char* how = "") {
  std::vector<std::string> a{ULNA_CYCLONE_SWITCHER, std::to_string(domain), "60", mode};
  if (*how) a.push_back(how);
  return a;
}

/// `ulna run --robot unitree-hg` on `domain` (reach, 2 s, the G1 model), with `extra`.
std::vector<std::string> ulna_run(int domain, std::vector<std::string> extra) {
  std::vector<std::string> a{
      ULNA_CLI,          "run",   "--robot",       "unitree-hg", "--model",  ULNA_MODEL_DIR "/unitree_g1/scene.xml",
      "--scenario",      "reach", "--duration",    "2",          "--domain", std::to_string(domain),
      "--state-timeout", "40",    "--weight-ramp", "0.5"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

/// The Cyclone G1 on `domain` for `seconds`.
std::vector<std::string> cyclone_g1(int domain, const char* seconds) {
  return {ULNA_CYCLONE_G1, std::to_string(domain), ULNA_MODEL_DIR "/unitree_g1/scene.xml", seconds};
}

TEST(UnitreeMotionSwitcher, LowCmdIsRefusedWhileALocomotionModeIsActive) {
  const int domain = domain_for(0);
  Child ms(switcher(domain, "ai"), kStderrToOwnFile);
  Child robot(cyclone_g1(domain, "60"), kStderrToOwnFile);
  ASSERT_TRUE(ms.ready(20.0));
  ASSERT_TRUE(robot.ready(20.0));
  Child ulna(ulna_run(domain, {"--unitree-channel", "lowcmd", "--switcher-timeout", "10"}), kStderrToOwnFile);
  ulna.wait(false);
  const nlohmann::json counts = ms.wait(true);
  const nlohmann::json g1 = robot.wait(true);
  std::fprintf(stderr, "switcher: %s\nulna: %s\n", counts.dump().c_str(), ulna.err().c_str());
  ASSERT_TRUE(g1.contains("lowcmd")) << g1.dump();
  EXPECT_EQ(g1["lowcmd"]["received"].get<long>() + g1["arm_sdk"]["received"].get<long>(), 0) << "not one command";
  EXPECT_EQ(ulna.exit_code, 1);
  EXPECT_NE(ulna.err().find("locomotion controller 'ai' is active"), std::string::npos) << ulna.err();
  EXPECT_NE(ulna.err().find("--release-locomotion"), std::string::npos) << "it says what to do";
  EXPECT_NE(ulna.err().find("arm_sdk"), std::string::npos);
  EXPECT_GE(counts["check_mode"].get<long>(), 1) << "CheckMode (resent until answered)";
  EXPECT_EQ(counts["release_mode"].get<long>(), 0) << "nothing released without --release-locomotion";
  EXPECT_EQ(counts["mode"], "ai");
}

TEST(UnitreeMotionSwitcher, ReleaseLocomotionReleasesOnceThenDrivesLowCmd) {
  const int domain = domain_for(1);
  Child ms(switcher(domain, "ai"), kStderrToOwnFile);
  Child robot(cyclone_g1(domain, "60"), kStderrToOwnFile);
  ASSERT_TRUE(ms.ready(20.0));
  ASSERT_TRUE(robot.ready(20.0));
  Child ulna(ulna_run(domain, {"--unitree-channel", "lowcmd", "--release-locomotion", "--switcher-timeout", "10", "--quiet"}),
             kStderrToOwnFile);
  ulna.wait(false);
  const nlohmann::json counts = ms.wait(true);
  const nlohmann::json g1 = robot.wait(true);
  std::fprintf(stderr, "switcher: %s\nrobot: %s\nulna: %s\n", counts.dump().c_str(), g1.dump().c_str(), ulna.err().c_str());
  EXPECT_EQ(ulna.exit_code, 0);
  EXPECT_NE(ulna.err().find("the robot must be hung"), std::string::npos) << ulna.err();
  EXPECT_EQ(counts["release_mode"].get<long>(), 1);
  EXPECT_GE(counts["check_mode"].get<long>(), 2) << "checked before and after the release";
  EXPECT_EQ(counts["mode"], "");
  ASSERT_TRUE(g1.contains("lowcmd")) << g1.dump();
  EXPECT_GT(g1["lowcmd"]["crc_ok"].get<long>(), 0) << "then it drove rt/lowcmd";
}

TEST(UnitreeMotionSwitcher, AReleaseThatDoesNotTakeIsRefused) {
  const int domain = domain_for(2);
  Child ms(switcher(domain, "ai", "--stuck"), kStderrToOwnFile);
  ASSERT_TRUE(ms.ready(20.0));
  Child ulna(ulna_run(domain, {"--unitree-channel", "lowcmd", "--release-locomotion", "--switcher-timeout", "10"}),
             kStderrToOwnFile);
  ulna.wait(false);
  const nlohmann::json counts = ms.wait(true);
  EXPECT_EQ(ulna.exit_code, 1);
  EXPECT_NE(ulna.err().find("still reports 'ai'"), std::string::npos) << ulna.err();
  EXPECT_EQ(counts["release_mode"].get<long>(), 1);
}

TEST(UnitreeMotionSwitcher, NoSwitcherIsTheTimeoutsMessage) {
  const int domain = domain_for(3);
  Child ulna(ulna_run(domain, {"--unitree-channel", "lowcmd", "--switcher-timeout", "1"}), kStderrToOwnFile);
  ulna.wait(false);
  EXPECT_EQ(ulna.exit_code, 1);
  EXPECT_NE(ulna.err().find("motion switcher did not answer CheckMode within 1.0 s on DDS domain " + std::to_string(domain)),
            std::string::npos)
      << ulna.err();
  EXPECT_NE(ulna.err().find("check the network"), std::string::npos);
}

// The request id is matched in the answer: an answer to another request is not taken.
TEST(UnitreeMotionSwitcher, AnAnswerToAnotherRequestIsNotTaken) {
  const int domain = domain_for(10);
  Child ms(switcher(domain, "", "--wrong-id"), kStderrToOwnFile);
  ASSERT_TRUE(ms.ready(20.0));
  Child ulna(ulna_run(domain, {"--unitree-channel", "lowcmd", "--switcher-timeout", "3"}), kStderrToOwnFile);
  ulna.wait(false);
  const nlohmann::json counts = ms.wait(true);
  EXPECT_EQ(ulna.exit_code, 1);
  EXPECT_NE(ulna.err().find("no answer carried this request's id"), std::string::npos) << ulna.err();
  EXPECT_GE(counts["check_mode"].get<long>(), 1) << "the requests arrived and were answered";
}

TEST(UnitreeMotionSwitcher, DryRunSaysWhatItWouldDoAndReleasesNothing) {
  const int domain = domain_for(4);
  Child ms(switcher(domain, "ai"), kStderrToOwnFile);
  Child robot(cyclone_g1(domain, "60"), kStderrToOwnFile);
  ASSERT_TRUE(ms.ready(20.0));
  ASSERT_TRUE(robot.ready(20.0));
  Child ulna(ulna_run(domain, {"--unitree-channel", "lowcmd", "--release-locomotion", "--dry-run", "--switcher-timeout", "10",
                               "--quiet"}),
             kStderrToOwnFile);
  ulna.wait(false);
  const nlohmann::json counts = ms.wait(true);
  const nlohmann::json g1 = robot.wait(true);
  EXPECT_EQ(ulna.exit_code, 0) << ulna.err();
  EXPECT_NE(ulna.err().find("a real run would release it"), std::string::npos) << ulna.err();
  EXPECT_EQ(counts["release_mode"].get<long>(), 0);
  EXPECT_EQ(counts["mode"], "ai");
  ASSERT_TRUE(g1.contains("lowcmd")) << g1.dump();
  EXPECT_EQ(g1["lowcmd"]["received"].get<long>(), 0);
}

TEST(UnitreeMotionSwitcher, ArmSdkNeedsNoSwitcher) {
  const int domain = domain_for(5);
  Child robot(cyclone_g1(domain, "60"), kStderrToOwnFile);
  ASSERT_TRUE(robot.ready(20.0));
  const std::string report = ::testing::TempDir() + "/switcher_arm_sdk_" + std::to_string(::getpid()) + ".json";
  Child ulna(ulna_run(domain, {"--report", report, "--quiet"}), kStderrToOwnFile);
  ulna.wait(false);
  const nlohmann::json g1 = robot.wait(true);
  std::ifstream f(report);
  const nlohmann::json r = f ? nlohmann::json::parse(f, nullptr, false) : nlohmann::json{{"error", "no report"}};
  std::filesystem::remove(report);
  EXPECT_EQ(ulna.exit_code, 0) << ulna.err();
  ASSERT_TRUE(r.contains("unitree")) << r.dump().substr(0, 300);
  EXPECT_EQ(r["unitree"]["channel"], "rt/arm_sdk");
  EXPECT_EQ(r["unitree"]["locomotion"].get<std::string>().rfind("not checked", 0), 0u);
  ASSERT_TRUE(g1.contains("arm_sdk")) << g1.dump();
  EXPECT_GT(g1["arm_sdk"]["crc_ok"].get<long>(), 0);
}

TEST(UnitreeMotionSwitcher, ReleaseLocomotionWithArmSdkIsAUsageError) {
  Child ulna(ulna_run(domain_for(6), {"--release-locomotion"}), kStderrToOwnFile);
  ulna.wait(false);
  EXPECT_EQ(ulna.exit_code, 2);
  EXPECT_NE(ulna.err().find("--release-locomotion"), std::string::npos) << ulna.err();
}

/// `ulna unitree check --json` on `domain`: the findings and the exit code.
nlohmann::json unitree_check(int domain, int& exit_code, std::string& text) {
  Child c(
      {ULNA_CLI, "unitree", "check", "--domain", std::to_string(domain), "--json", "--listen", "3", "--switcher-timeout", "3"},
      kStderrToOwnFile);
  const nlohmann::json j = c.wait(false);
  exit_code = c.exit_code;
  text = c.err();
  std::fprintf(stderr, "%s\n", text.c_str());
  return j;
}

/// What a ready robot's findings have in common: states, good CRCs, G1's motors.
void expect_ready(const nlohmann::json& j, int exit_code) {
  EXPECT_EQ(exit_code, 0);
  EXPECT_TRUE(j["ready"].get<bool>()) << j["not_ready"].dump();
  EXPECT_EQ(j["lowstate"]["type"], "unitree_hg::msg::dds_::LowState_");
  EXPECT_GT(j["lowstate"]["states"].get<long>(), 0);
  EXPECT_EQ(j["lowstate"]["crc_bad"].get<long>(), 0);
  EXPECT_EQ(j["lowstate"]["motors"].size(), 29u);
  EXPECT_TRUE(j["lowstate"].contains("mode_machine"));
}

TEST(UnitreeCheck, TheSimulatedG1NodeIsReady) {
  const int domain = domain_for(7);
  Child node({ULNA_CLI, "node", "robot", "--protocol", "unitree-hg", "--model", ULNA_MODEL_DIR "/unitree_g1/scene.xml",
              "--duration", "30", "--domain", std::to_string(domain)},
             kStderrToOwnFile);
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the model loaded, publishing
  int code = -1;
  std::string text;
  const nlohmann::json j = unitree_check(domain, code, text);
  const nlohmann::json robot = node.wait(true);
  expect_ready(j, code);
  EXPECT_EQ(j["locomotion"]["mode"], "none") << "the simulated G1's motion switcher: released";
  EXPECT_EQ(robot["commands"]["received"].get<long>(), 0) << "read-only: no command written";
  EXPECT_NE(text.find("\nready\n"), std::string::npos);
}

TEST(UnitreeCheck, TheCycloneG1IsReady) {
  const int domain = domain_for(8);
  Child robot(cyclone_g1(domain, "60"), kStderrToOwnFile);
  Child ms(switcher(domain, "ai"), kStderrToOwnFile);
  ASSERT_TRUE(robot.ready(20.0));
  ASSERT_TRUE(ms.ready(20.0));
  int code = -1;
  std::string text;
  const nlohmann::json j = unitree_check(domain, code, text);
  const nlohmann::json g1 = robot.wait(true);
  const nlohmann::json counts = ms.wait(true);
  expect_ready(j, code);
  EXPECT_EQ(j["locomotion"]["mode"], "ai");
  EXPECT_EQ(counts["release_mode"].get<long>(), 0) << "read-only: CheckMode only";
  ASSERT_TRUE(j["topics"].contains("rt/arm_sdk")) << j["topics"].dump();
  EXPECT_GE(j["topics"]["rt/arm_sdk"]["readers"].get<int>(), 1) << "the robot reads rt/arm_sdk";
  EXPECT_TRUE(j["topics"].contains("rt/dex3/left/state"));
  EXPECT_FALSE(j["arm_sdk_weight"]["readable"].get<bool>()) << "no one writes rt/arm_sdk";
  ASSERT_TRUE(g1.contains("arm_sdk") && g1.contains("lowcmd")) << g1.dump();
  EXPECT_EQ(g1["arm_sdk"]["received"].get<long>() + g1["lowcmd"]["received"].get<long>(), 0) << "no command written";
}

// While ulna drives the Cyclone G1 on rt/arm_sdk, the check reads the weight ulna sends (the
// robot does not publish the one it applies) and notes the other writer.
TEST(UnitreeCheck, TheArmSdkWeightIsReadWhileSomeoneWritesIt) {
  const int domain = domain_for(13);
  Child robot(cyclone_g1(domain, "60"), kStderrToOwnFile);
  ASSERT_TRUE(robot.ready(20.0));
  // ulna's report: how its run ended, when it did not end well
  const std::string report = ::testing::TempDir() + "/unitree_check_weight_" + std::to_string(::getpid()) + ".json";
  std::vector<std::string> run = ulna_run(domain, {"--quiet", "--report", report});
  run[std::find(run.begin(), run.end(), "--duration") - run.begin() + 1] = "12";  // past the check's end (its switcher wait)
  Child ulna(run, kStderrToOwnFile);
  std::this_thread::sleep_for(std::chrono::seconds(3));  // engaged, the weight ramped in (0.5 s); read after 2 s more
  int code = -1;
  std::string text;
  const nlohmann::json j = unitree_check(domain, code, text);
  ulna.wait(false);
  robot.wait(true);
  std::ifstream rf(report);
  const nlohmann::json r = rf ? nlohmann::json::parse(rf, nullptr, false) : nlohmann::json{{"error", "no report"}};
  std::filesystem::remove(report);
  const auto field = [&](const char* k) { return r.is_object() ? r.value(k, nlohmann::json()).dump() : std::string("?"); };
  EXPECT_EQ(ulna.exit_code, 0) << ulna.err() << "\nended " << field("ended") << ", error " << field("error") << ", unitree "
                               << field("unitree").substr(0, 1500);
  ASSERT_TRUE(j["arm_sdk_weight"]["readable"].get<bool>()) << j["arm_sdk_weight"].dump();
  EXPECT_EQ(j["arm_sdk_weight"]["weight"].get<double>(), 1.0) << "read 5 s into a 12 s run: the weight fully in";
  EXPECT_NE(j["notes"].dump().find("another writer on rt/arm_sdk"), std::string::npos) << j["notes"].dump();
}

// A motor reporting an error code (the Cyclone G1 told to fault G1's left elbow, motor 18, with
// 0x200, winding overheating, from t = 0): not ready, naming the joint, the motor and the code.
TEST(UnitreeCheck, AMotorsErrorCodeIsNotReady) {
  const int domain = domain_for(11);
  std::vector<std::string> argv = cyclone_g1(domain, "60");
  argv.insert(argv.end(), {"--fault-at", "0", "18", "0x200"});
  Child robot(argv, kStderrToOwnFile);
  ASSERT_TRUE(robot.ready(20.0));
  int code = -1;
  std::string text;
  const nlohmann::json j = unitree_check(domain, code, text);
  robot.wait(true);
  EXPECT_EQ(code, 1);
  EXPECT_FALSE(j["ready"].get<bool>());
  ASSERT_EQ(j["not_ready"].size(), 1u) << j["not_ready"].dump();
  EXPECT_EQ(j["not_ready"][0], "left_elbow_joint (motor 18): motorstate 0x200 (an error code, docs/unitree.md)");
  EXPECT_EQ(j["lowstate"]["motors"][18]["motorstate"], 0x200);
}

// An H1 (unitree_go's LowState_) where G1's messages are expected: not ready, naming both types.
TEST(UnitreeCheck, AnotherFamilysStateIsNotReady) {
  const int domain = domain_for(12);
  Child robot({ULNA_CYCLONE_H1, std::to_string(domain), ULNA_MODEL_DIR "/unitree_h1/scene.xml", "60"}, kStderrToOwnFile);
  ASSERT_TRUE(robot.ready(20.0));
  int code = -1;
  std::string text;
  const nlohmann::json j = unitree_check(domain, code, text);
  robot.wait(true);
  EXPECT_EQ(code, 1);
  ASSERT_FALSE(j["not_ready"].empty());
  EXPECT_EQ(j["not_ready"][0],
            "rt/lowstate is unitree_go::msg::dds_::LowState_, not unitree_hg::msg::dds_::LowState_: another "
            "robot or family (--robot)");
}

TEST(UnitreeCheck, NothingOnTheDomainIsNotReady) {
  const int domain = domain_for(9);
  int code = -1;
  std::string text;
  const nlohmann::json j = unitree_check(domain, code, text);
  EXPECT_EQ(code, 1);
  EXPECT_FALSE(j["ready"].get<bool>());
  ASSERT_FALSE(j["not_ready"].empty());
  EXPECT_EQ(j["not_ready"][0].get<std::string>().rfind("no rt/lowstate on DDS domain " + std::to_string(domain), 0), 0u)
      << j["not_ready"].dump();
  EXPECT_FALSE(j["locomotion"]["answered"].get<bool>());
  EXPECT_NE(text.find("NOT READY"), std::string::npos);
}

}  // namespace
}  // namespace ulna
