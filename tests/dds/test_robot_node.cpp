// The robot node behind its command gate, as a separate process (`ulna node robot`): only
// commands signed with the shared key and newer than the last accepted one move the robot;
// unsigned, wrongly signed, replayed and malformed commands are rejected and counted; when
// commands stop the robot holds where it is.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "dds/command_auth.hpp"
#include "dds/convert.hpp"
#include "dds/wait_for.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ud = ulna::dds;
using namespace std::chrono_literals;
using ulna::test::wait_for;

TEST(RobotNode, RejectsAndCountsEveryBadCommandAndHoldsWhenCommandsStop) {
  const int domain = 160 + static_cast<int>(::getpid() % 30);
  const auto dir = std::filesystem::temp_directory_path();
  const auto key_file = dir / ("ulna_robot_node_" + std::to_string(::getpid()) + ".key");
  const auto wrong_file = dir / ("ulna_robot_node_wrong_" + std::to_string(::getpid()) + ".key");
  const ud::CommandKey key = ud::generate_key(key_file);
  const ud::CommandKey wrong = ud::generate_key(wrong_file);

  const std::string cmdline = std::string(ULNA_CLI) + " node robot --duration 4 --stale 0.05 --domain " + std::to_string(domain) +
                              " --key " + key_file.string() + " 2>/dev/null";
  FILE* node = ::popen(cmdline.c_str(), "r");
  ASSERT_NE(node, nullptr);

  std::string report_text;
  {
    ud::Participant p(domain, "control");
    ud::Writer<ulna::msg::JointCommandPubSubType> w(p, ud::kTopicCommand, ud::stream_writer_qos(0.1, 1.0));
    ud::Reader<ulna::msg::RobotStatePubSubType> state(p, ud::kTopicState, ud::stream_reader_qos(0.1, 1.0));
    ASSERT_TRUE(wait_for([&] { return w.matched() == 1 && state.matched_writers() == 1; }, 20000ms))
        << "the robot node did not come up";
    ulna::msg::RobotState s0;
    ASSERT_TRUE(wait_for([&] { return state.take_latest(s0); }, 5000ms));
    ASSERT_EQ(s0.q().size(), 54u);
    std::this_thread::sleep_for(100ms);  // both sides matched for certain before commanding

    constexpr int kJoint = 3;      // one arm joint, moved by 0.1 rad
    constexpr double kStep = 0.1;  // [rad]
    ulna::msg::JointCommand c;
    c.q().assign(s0.q().begin(), s0.q().end());
    c.q()[kJoint] += kStep;
    c.mode(0);  // position targets for the robot's own servo
    auto send = [&](ulna::msg::JointCommand& m) {
      w.write(m);
      std::this_thread::sleep_for(20ms);
    };
    std::uint64_t seq = 0;
    int expect_unsigned = 0, expect_bad = 0, expect_ok = 0, expect_replay = 0, expect_malformed = 0;
    // 1. unsigned, then signed with another key, then tampered after signing
    for (int i = 0; i < 4; ++i, ++expect_unsigned) {
      c.seq(++seq);
      c.hmac().fill(0);
      send(c);
    }
    for (int i = 0; i < 4; ++i, ++expect_bad) {
      c.seq(++seq);
      ud::sign(wrong, c);
      send(c);
    }
    for (int i = 0; i < 3; ++i, ++expect_bad) {
      c.seq(++seq);
      ud::sign(key, c);
      c.q()[kJoint] += 0.5;  // a man in the middle moves the target
      send(c);
      c.q()[kJoint] -= 0.5;
    }
    // 2. nothing so far may have moved the robot
    ulna::msg::RobotState s;
    ASSERT_TRUE(wait_for([&] { return state.take_latest(s); }, 1000ms));
    EXPECT_LT(std::abs(s.q()[kJoint] - s0.q()[kJoint]), 0.02) << "a rejected command moved the robot";
    // 3. good commands for 0.6 s, with a replay of an earlier one in between
    ulna::msg::JointCommand early;
    for (int i = 0; i < 30; ++i, ++expect_ok) {
      c.seq(++seq);
      ud::sign(key, c);
      if (i == 5) early = c;
      send(c);
      if (i == 15) {
        send(early);
        ++expect_replay;
      }
    }
    // 4. a signed command with the wrong number of joints
    {
      ulna::msg::JointCommand bad = c;
      bad.q().resize(10);
      bad.seq(++seq);
      ud::sign(key, bad);
      send(bad);
      ++expect_malformed;
    }
    ASSERT_TRUE(wait_for([&] { return state.take_latest(s); }, 1000ms));
    EXPECT_NEAR(s.q()[kJoint], s0.q()[kJoint] + kStep, 0.03) << "accepted commands did not move the robot";

    report_text.resize(4096);
    const std::size_t got = std::fread(report_text.data(), 1, report_text.size(), node);
    report_text.resize(got);
    ::pclose(node);
    const auto report = nlohmann::json::parse(report_text, nullptr, false);
    ASSERT_FALSE(report.is_discarded()) << report_text;
    const auto& cmds = report["commands"];
    EXPECT_EQ(cmds["accepted"], expect_ok);
    EXPECT_EQ(cmds["rejected_unsigned"], expect_unsigned);
    EXPECT_EQ(cmds["rejected_bad_signature"], expect_bad);
    EXPECT_EQ(cmds["rejected_replayed"], expect_replay);
    EXPECT_EQ(cmds["rejected_malformed"], expect_malformed);
    EXPECT_EQ(report["holds"], 1) << "commands stopped once: the robot should have held once";
    EXPECT_EQ(report["self_contact_steps"], 0);
  }
  std::filesystem::remove(key_file);
  std::filesystem::remove(wrong_file);
}

// One writer per command topic: a second controller's commands interleaved with the first's
// (both signed with the shared key) are an alarm at the robot, which holds its arms from then
// on whatever either sends, says so in its report and exits 1.
TEST(RobotNode, ASecondControllerIsAnAlarmAndTheArmsHold) {
  const int domain = 130 + static_cast<int>(::getpid() % 30);
  const auto key_file = std::filesystem::temp_directory_path() / ("ulna_robot_node_two_" + std::to_string(::getpid()) + ".key");
  const ud::CommandKey key = ud::generate_key(key_file);
  const std::string cmdline = std::string(ULNA_CLI) + " node robot --duration 4 --stale 0.05 --domain " + std::to_string(domain) +
                              " --key " + key_file.string() + " 2>/dev/null";
  FILE* node = ::popen(cmdline.c_str(), "r");
  ASSERT_NE(node, nullptr);
  std::string report_text;
  {
    // two controllers as two writers of one participant: two participants in one process can
    // deadlock Fast DDS 2.9 when their endpoints are deleted (docs/distributed.md, "Transports")
    ud::Participant pa(domain, "control_a");
    ud::Writer<ulna::msg::JointCommandPubSubType> a(pa, ud::kTopicCommand, ud::stream_writer_qos(0.1, 1.0));
    ud::Writer<ulna::msg::JointCommandPubSubType> b(pa, ud::kTopicCommand, ud::stream_writer_qos(0.1, 1.0));
    ud::Reader<ulna::msg::RobotStatePubSubType> state(pa, ud::kTopicState, ud::stream_reader_qos(0.1, 1.0));
    ASSERT_TRUE(wait_for([&] { return a.matched() == 1 && b.matched() == 1 && state.matched_writers() == 1; }, 20000ms))
        << "the robot node did not come up";
    ulna::msg::RobotState s0, s;
    ASSERT_TRUE(wait_for([&] { return state.take_latest(s0); }, 5000ms));
    std::this_thread::sleep_for(100ms);
    constexpr int kJoint = 3;
    ulna::msg::JointCommand c;
    c.q().assign(s0.q().begin(), s0.q().end());
    c.mode(0);
    std::uint64_t seq = 0;
    // the first controller alone moves the joint by 0.1 rad
    c.q()[kJoint] = s0.q()[kJoint] + 0.1;
    for (int i = 0; i < 25; ++i) {
      c.seq(++seq);
      ud::sign(key, c);
      a.write(c);
      std::this_thread::sleep_for(20ms);
    }
    ASSERT_TRUE(wait_for([&] { return state.take_latest(s); }, 1000ms));
    EXPECT_NEAR(s.q()[kJoint], s0.q()[kJoint] + 0.1, 0.03) << "one controller drives the robot";
    const double held = s.q()[kJoint];
    // then both, interleaved, asking for 0.3 rad more: the robot must not follow
    c.q()[kJoint] = s0.q()[kJoint] + 0.4;
    for (int i = 0; i < 40; ++i) {
      c.seq(++seq);
      ud::sign(key, c);
      (i % 2 == 0 ? b : a).write(c);
      std::this_thread::sleep_for(10ms);
    }
    ASSERT_TRUE(wait_for([&] { return state.take_latest(s); }, 1000ms));
    EXPECT_NEAR(s.q()[kJoint], held, 0.03) << "the robot followed two controllers";
    report_text.resize(8192);
    report_text.resize(std::fread(report_text.data(), 1, report_text.size(), node));
  }
  const int status = ::pclose(node);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << "an alarm is a failed run: exit 1";
  const auto report = nlohmann::json::parse(report_text, nullptr, false);
  ASSERT_FALSE(report.is_discarded()) << report_text;
  ASSERT_TRUE(report["alarm"].is_string()) << report.dump();
  EXPECT_NE(report["alarm"].get<std::string>().find(ud::kTopicCommand), std::string::npos) << report["alarm"];
  EXPECT_EQ(report["command_writers"], 2);
  std::filesystem::remove(key_file);
}
