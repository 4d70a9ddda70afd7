#include "dds/command_auth.hpp"

#include <openssl/crypto.h>
#include <openssl/core_names.h>
#include <openssl/evp.h>
#include <openssl/params.h>
#include <openssl/rand.h>
#include <sys/stat.h>

#include <bit>
#include <cctype>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ulna::dds {
namespace {

// Streams the command's bytes into an HMAC-SHA256 (OpenSSL 3 EVP_MAC) without building a buffer.
class Mac {
 public:
  explicit Mac(const CommandKey& key) {
    mac_ = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
    ctx_ = mac_ ? EVP_MAC_CTX_new(mac_) : nullptr;
    char digest[] = "SHA256";
    const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string("digest", digest, 0), OSSL_PARAM_construct_end()};
    if (ctx_ == nullptr || EVP_MAC_init(ctx_, key.bytes.data(), key.bytes.size(), params) != 1)
      throw std::runtime_error("command signing: OpenSSL HMAC-SHA256 unavailable");
  }
  ~Mac() {
    EVP_MAC_CTX_free(ctx_);
    EVP_MAC_free(mac_);
  }
  Mac(const Mac&) = delete;
  Mac& operator=(const Mac&) = delete;
  template <class T>
  void add(const T& v) {  // little-endian hosts only (x86-64, aarch64): bytes as in memory
    EVP_MAC_update(ctx_, reinterpret_cast<const unsigned char*>(&v), sizeof(T));
  }
  void add(const double* p, std::uint32_t n) {
    add(n);
    if (n > 0) EVP_MAC_update(ctx_, reinterpret_cast<const unsigned char*>(p), sizeof(double) * n);
  }
  HmacTag finish() {
    HmacTag tag{};
    std::size_t len = 0;
    EVP_MAC_final(ctx_, tag.data(), &len, tag.size());
    return tag;
  }

 private:
  EVP_MAC* mac_ = nullptr;
  EVP_MAC_CTX* ctx_ = nullptr;
};

static_assert(std::endian::native == std::endian::little, "command signing assumes little-endian");

}  // namespace

CommandKey load_key(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("command key " + file.string() + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string hex;
  for (char c : ss.str())
    if (!std::isspace(static_cast<unsigned char>(c))) hex.push_back(c);
  if (hex.size() % 2 != 0 || hex.size() < 64)
    throw std::runtime_error("command key " + file.string() + ": need at least 64 hex digits (32 bytes), got " +
                             std::to_string(hex.size()));
  CommandKey key;
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    auto nib = [&](char c) -> int {
      if (c >= '0' && c <= '9') return c - '0';
      c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (c >= 'a' && c <= 'f') return c - 'a' + 10;
      throw std::runtime_error("command key " + file.string() + ": not hex: '" + std::string(1, c) + "'");
    };
    key.bytes.push_back(static_cast<std::uint8_t>(nib(hex[i]) * 16 + nib(hex[i + 1])));
  }
  return key;
}

CommandKey generate_key(const std::filesystem::path& file) {
  CommandKey key;
  key.bytes.resize(32);
  if (RAND_bytes(key.bytes.data(), 32) != 1) throw std::runtime_error("command key: no random bytes from OpenSSL");
  {
    std::ofstream out(file, std::ios::trunc);
    if (!out) throw std::runtime_error("command key " + file.string() + ": cannot write");
    static const char* d = "0123456789abcdef";
    for (auto b : key.bytes) out << d[b >> 4] << d[b & 15];
    out << '\n';
  }
  ::chmod(file.c_str(), 0600);
  return key;
}

HmacTag sign(const CommandKey& key, const CommandView& cmd) {
  Mac mac(key);
  mac.add(cmd.seq);
  mac.add(cmd.t_s);
  mac.add(cmd.stamp_ns);
  mac.add(cmd.mode);
  mac.add(cmd.state_seq);
  mac.add(cmd.q, cmd.n_q);
  mac.add(cmd.tau, cmd.n_tau);
  return mac.finish();
}

const char* to_string(Verdict v) {
  switch (v) {
    case Verdict::kAccepted:
      return "accepted";
    case Verdict::kUnsigned:
      return "unsigned";
    case Verdict::kBadSignature:
      return "bad_signature";
    case Verdict::kReplayed:
      return "replayed";
  }
  return "?";
}

CommandVerifier::CommandVerifier(CommandKey key) : key_(std::move(key)) {
  if (key_.bytes.size() < 32) throw std::invalid_argument("CommandVerifier: key shorter than 32 bytes");
}
CommandVerifier::~CommandVerifier() { OPENSSL_cleanse(key_.bytes.data(), key_.bytes.size()); }

Verdict CommandVerifier::verify(const CommandView& cmd, const HmacTag& tag) {
  bool all_zero = true;
  for (auto b : tag) all_zero = all_zero && b == 0;
  if (all_zero) {
    ++unsigned_;
    return Verdict::kUnsigned;
  }
  const HmacTag expect = sign(key_, cmd);
  if (CRYPTO_memcmp(expect.data(), tag.data(), tag.size()) != 0) {
    ++bad_signature_;
    return Verdict::kBadSignature;
  }
  if (have_seq_ && cmd.seq <= last_seq_) {  // checked after the tag: a forged seq cannot poison it
    ++replayed_;
    return Verdict::kReplayed;
  }
  have_seq_ = true;
  last_seq_ = cmd.seq;
  ++accepted_;
  return Verdict::kAccepted;
}

}  // namespace ulna::dds
