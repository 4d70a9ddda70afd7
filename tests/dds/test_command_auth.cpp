// Signed joint commands: the robot node's verifier accepts exactly the commands signed with
// the shared key, in increasing sequence order, and counts every rejection by reason.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include "dds/command_auth.hpp"

namespace ud = ulna::dds;

namespace {

struct Cmd {
  std::uint64_t seq;
  double t_s;
  std::int64_t stamp_ns;
  std::vector<double> q, tau;
  std::uint8_t mode = 1;
  std::uint64_t state_seq = 0;
  ud::CommandView view() const {
    return {seq,
            t_s,
            stamp_ns,
            mode,
            state_seq,
            q.data(),
            static_cast<std::uint32_t>(q.size()),
            tau.data(),
            static_cast<std::uint32_t>(tau.size())};
  }
};

Cmd random_cmd(std::mt19937_64& rng, std::uint64_t seq) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  Cmd c{seq, 0.002 * static_cast<double>(seq), static_cast<std::int64_t>(rng() >> 8), {}, {}};
  for (int i = 0; i < 54; ++i) c.q.push_back(u(rng));
  for (int i = 0; i < 54; ++i) c.tau.push_back(10.0 * u(rng));
  c.state_seq = seq + 7;
  return c;
}

std::filesystem::path temp_key_file(const char* name) {
  return std::filesystem::temp_directory_path() / (std::string("ulna_") + name + "_" + std::to_string(::getpid()));
}

}  // namespace

TEST(CommandAuth, KeyFileRoundTripsAndIsPrivate) {
  const auto f = temp_key_file("key");
  const ud::CommandKey k = ud::generate_key(f);
  EXPECT_EQ(k.bytes.size(), 32u);
  EXPECT_EQ(ud::load_key(f).bytes, k.bytes);
  const auto perms = std::filesystem::status(f).permissions();
  EXPECT_EQ(perms & (std::filesystem::perms::group_all | std::filesystem::perms::others_all), std::filesystem::perms::none);
  std::filesystem::remove(f);
}

TEST(CommandAuth, BadKeyFilesAreRefusedWithTheReason) {
  const auto f = temp_key_file("short");
  { std::ofstream(f) << "abcd\n"; }
  try {
    ud::load_key(f);
    FAIL() << "a 2-byte key was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("64 hex digits"), std::string::npos) << e.what();
  }
  { std::ofstream(f) << std::string(64, 'g') << "\n"; }
  EXPECT_THROW(ud::load_key(f), std::runtime_error);
  std::filesystem::remove(f);
  EXPECT_THROW(ud::load_key(f), std::runtime_error);  // missing file
}

TEST(CommandAuth, AcceptsSignedRejectsUnsignedForgedAndReplayed) {
  std::mt19937_64 rng(20261213);
  const auto f = temp_key_file("k1");
  const ud::CommandKey key = ud::generate_key(f);
  const auto other = temp_key_file("k2");
  const ud::CommandKey wrong = ud::generate_key(other);
  ud::CommandVerifier robot(key);

  int expect_ok = 0, expect_unsigned = 0, expect_bad = 0, expect_replay = 0;
  std::uint64_t seq = 0;
  for (int i = 0; i < 400; ++i) {
    Cmd c = random_cmd(rng, ++seq);
    const ud::HmacTag tag = ud::sign(key, c.view());
    switch (i % 6) {
      case 0: {  // unsigned (all-zero tag)
        EXPECT_EQ(robot.verify(c.view(), ud::HmacTag{}), ud::Verdict::kUnsigned);
        ++expect_unsigned;
        break;
      }
      case 1: {  // signed with another key
        EXPECT_EQ(robot.verify(c.view(), ud::sign(wrong, c.view())), ud::Verdict::kBadSignature);
        ++expect_bad;
        break;
      }
      case 2: {  // a valid tag moved onto tampered targets: one joint changed by 1e-9 rad
        // (rotating over the covered fields: a position, a torque, the mode, the state seq)
        Cmd t = c;
        switch ((i / 6) % 4) {
          case 0:
            t.q[rng() % t.q.size()] += 1e-9;
            break;
          case 1:
            t.tau[rng() % t.tau.size()] += 1e-9;
            break;
          case 2:
            t.mode = 0;
            break;
          default:
            t.state_seq += 1;
        }
        EXPECT_EQ(robot.verify(t.view(), tag), ud::Verdict::kBadSignature);
        ++expect_bad;
        break;
      }
      case 3: {  // good, then the same message again (replay)
        EXPECT_EQ(robot.verify(c.view(), tag), ud::Verdict::kAccepted);
        ++expect_ok;
        EXPECT_EQ(robot.verify(c.view(), tag), ud::Verdict::kReplayed);
        ++expect_replay;
        break;
      }
      case 4: {  // an old, genuinely signed command arriving late
        EXPECT_EQ(robot.verify(c.view(), tag), ud::Verdict::kAccepted);
        ++expect_ok;
        Cmd old = random_cmd(rng, seq - 1);
        EXPECT_EQ(robot.verify(old.view(), ud::sign(key, old.view())), ud::Verdict::kReplayed);
        ++expect_replay;
        break;
      }
      default: {
        EXPECT_EQ(robot.verify(c.view(), tag), ud::Verdict::kAccepted);
        ++expect_ok;
      }
    }
  }
  EXPECT_EQ(robot.accepted(), static_cast<std::uint64_t>(expect_ok));
  EXPECT_EQ(robot.unsigned_count(), static_cast<std::uint64_t>(expect_unsigned));
  EXPECT_EQ(robot.bad_signature(), static_cast<std::uint64_t>(expect_bad));
  EXPECT_EQ(robot.replayed(), static_cast<std::uint64_t>(expect_replay));
  std::filesystem::remove(f);
  std::filesystem::remove(other);
}

TEST(CommandAuth, AForgedSequenceNumberDoesNotBlockLaterCommands) {
  std::mt19937_64 rng(7);
  const auto f = temp_key_file("k3");
  const ud::CommandKey key = ud::generate_key(f);
  ud::CommandVerifier robot(key);
  Cmd forged = random_cmd(rng, ~0ull);  // huge seq, garbage tag
  ud::HmacTag junk{};
  junk[0] = 1;
  EXPECT_EQ(robot.verify(forged.view(), junk), ud::Verdict::kBadSignature);
  Cmd c = random_cmd(rng, 1);
  EXPECT_EQ(robot.verify(c.view(), ud::sign(key, c.view())), ud::Verdict::kAccepted);
  std::filesystem::remove(f);
}
