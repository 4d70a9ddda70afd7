// ulna — authenticated joint commands: a sequence number and an HMAC-SHA256 over the
// command's contents with a key shared by the nodes (a key file). The robot node accepts
// a command only if its tag verifies and its sequence number is newer than the last one
// accepted; everything else is rejected and counted, never applied.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace ulna::dds {

using HmacTag = std::array<std::uint8_t, 32>;  // HMAC-SHA256 output, 32 bytes

/// What a signed command covers. The byte layout (little-endian, in this order): seq (8),
/// t_s (8), stamp_ns (8), mode (1), state_seq (8), n_q (4), q (8 n), n_tau (4), tau (8 n).
/// Everything the robot acts on is covered, so a tag cannot be moved onto other targets.
struct CommandView {
  std::uint64_t seq = 0;
  double t_s = 0.0;
  std::int64_t stamp_ns = 0;
  std::uint8_t mode = 0;        ///< 0 position targets, 1 torques
  std::uint64_t state_seq = 0;  ///< the robot state the torques were computed from
  const double* q = nullptr;
  std::uint32_t n_q = 0;
  const double* tau = nullptr;
  std::uint32_t n_tau = 0;
};

/// The shared key: 32 random bytes or more. Key files hold the key as hex (64+ hex digits,
/// whitespace ignored); load_key throws std::runtime_error with the path and the reason.
struct CommandKey {
  std::vector<std::uint8_t> bytes;
};
CommandKey load_key(const std::filesystem::path& file);
/// Writes a fresh key (32 bytes from the OS's random source) to `file`, mode 0600.
CommandKey generate_key(const std::filesystem::path& file);

HmacTag sign(const CommandKey& key, const CommandView& cmd);

/// Why a command was rejected.
enum class Verdict { kAccepted, kUnsigned, kBadSignature, kReplayed };
const char* to_string(Verdict v);

/// The robot node's gate: keeps per-reason counts. verify() runs in the robot node's receive
/// path, not in the control cycle; OpenSSL allocates its HMAC context there.
class CommandVerifier {
 public:
  explicit CommandVerifier(CommandKey key);
  ~CommandVerifier();
  CommandVerifier(const CommandVerifier&) = delete;
  CommandVerifier& operator=(const CommandVerifier&) = delete;

  Verdict verify(const CommandView& cmd, const HmacTag& tag);

  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t unsigned_count() const { return unsigned_; }
  std::uint64_t bad_signature() const { return bad_signature_; }
  std::uint64_t replayed() const { return replayed_; }
  std::uint64_t last_seq() const { return last_seq_; }

 private:
  CommandKey key_;
  bool have_seq_ = false;
  std::uint64_t last_seq_ = 0;
  std::uint64_t accepted_ = 0, unsigned_ = 0, bad_signature_ = 0, replayed_ = 0;
};

}  // namespace ulna::dds
