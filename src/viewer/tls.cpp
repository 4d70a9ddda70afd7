// ulna's viewer over TLS: the loopback policy and the self-signed certificate (viewer_server.hpp).
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <boost/asio/ip/address.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include <sys/stat.h>

#include "viewer/viewer_server.hpp"

namespace ulna::viewer {
namespace fs = std::filesystem;

bool is_loopback(const std::string& address) {
  boost::system::error_code ec;
  const auto a = boost::asio::ip::make_address(address, ec);
  return !ec && a.is_loopback();
}

void require_secure_address(const std::string& address, bool tls) {
  if (tls || is_loopback(address)) return;
  throw std::invalid_argument("--serve " + address +
                              " is reachable from other machines: add --tls (HTTPS and WSS; a "
                              "self-signed certificate is made on first use). Over plain HTTP the control token and the "
                              "operator's input would cross the network in clear, and a headset's browser gives WebXR only "
                              "to a secure page (docs/xr.md)");
}

std::string default_certificate_dir() {
  if (const char* x = std::getenv("XDG_CONFIG_HOME"); x && *x) return std::string(x) + "/ulna/tls";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.config/ulna/tls";
  return ".ulna-tls";
}

namespace {

struct Free {
  void operator()(EVP_PKEY* p) const { EVP_PKEY_free(p); }
  void operator()(X509* p) const { X509_free(p); }
  void operator()(FILE* f) const { std::fclose(f); }
};

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error("--tls: " + what); }

std::string fingerprint(X509* cert) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (X509_digest(cert, EVP_sha256(), md, &n) != 1) return "";
  std::string out;
  char hex[4];
  for (unsigned i = 0; i < n; ++i) {
    std::snprintf(hex, sizeof hex, i + 1 < n ? "%02X:" : "%02X", md[i]);
    out += hex;
  }
  return out;
}

std::unique_ptr<X509, Free> read_cert(const std::string& path) {
  std::unique_ptr<FILE, Free> f(std::fopen(path.c_str(), "r"));
  if (!f) return nullptr;
  return std::unique_ptr<X509, Free>(PEM_read_X509(f.get(), nullptr, nullptr, nullptr));
}

/// The pair given with --tls-cert and --tls-key (both, or neither).
CertificateFiles given_certificate(const std::string& cert, const std::string& key) {
  CertificateFiles out;
  if (cert.empty() || key.empty()) fail("give both --tls-cert and --tls-key, or neither (a self-signed pair is then made)");
  out.cert = cert;
  out.key = key;
  auto c = read_cert(cert);
  if (!c) fail("cannot read a PEM certificate from " + cert);
  out.sha256 = fingerprint(c.get());
  return out;
}

/// A random positive 128-bit serial number for x.
void set_random_serial(X509* x) {
  unsigned char serial[16];
  std::unique_ptr<FILE, Free> urandom(std::fopen("/dev/urandom", "rb"));
  if (!urandom || std::fread(serial, 1, sizeof serial, urandom.get()) != sizeof serial) fail("cannot read /dev/urandom");
  serial[0] &= 0x7F;  // a positive serial
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(x));
  BN_free(bn);
}

/// x's extensions: names for localhost and the address, a server's leaf certificate.
void add_extensions(X509* x, const std::string& address) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, x, x, nullptr, nullptr, 0);
  std::string san = "DNS:localhost,IP:127.0.0.1";
  if (address != "127.0.0.1" && address != "localhost") san += ",IP:" + address;
  for (const auto& [nid, value] : {std::pair<int, std::string>{NID_subject_alt_name, san},
                                   {NID_basic_constraints, "critical,CA:FALSE"},
                                   {NID_key_usage, "critical,digitalSignature"},
                                   {NID_ext_key_usage, "serverAuth"}}) {
    X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value.c_str());
    if (!ext) fail("cannot add the certificate extension " + value);
    X509_add_ext(x, ext, -1);
    X509_EXTENSION_free(ext);
  }
}

/// A certificate for address, valid for a year, signed with its own key pkey.
std::unique_ptr<X509, Free> self_signed(const std::string& address, EVP_PKEY* pkey) {
  std::unique_ptr<X509, Free> x(X509_new());
  if (!x) fail("cannot make a certificate");
  X509_set_version(x.get(), 2);  // v3: extensions
  set_random_serial(x.get());
  X509_gmtime_adj(X509_getm_notBefore(x.get()), -60);
  X509_gmtime_adj(X509_getm_notAfter(x.get()), 365L * 24 * 3600);
  X509_set_pubkey(x.get(), pkey);
  X509_NAME* subject = X509_get_subject_name(x.get());
  const std::string cn = "ulna " + address;
  X509_NAME_add_entry_by_txt(subject, "CN", MBSTRING_UTF8, reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_NAME_add_entry_by_txt(subject, "O", MBSTRING_UTF8, reinterpret_cast<const unsigned char*>("ulna (self-signed)"), -1, -1,
                             0);
  X509_set_issuer_name(x.get(), subject);
  add_extensions(x.get(), address);
  if (X509_sign(x.get(), pkey, EVP_sha256()) == 0) fail("cannot sign the certificate");
  return x;
}

/// The key to path, readable by its owner only, through a ".partial" file renamed when whole.
void write_key(const std::string& path, EVP_PKEY* pkey) {
  std::error_code ec;
  const std::string tmp = path + ".partial";
  const mode_t old = ::umask(077);  // the key readable by its owner only
  std::unique_ptr<FILE, Free> f(std::fopen(tmp.c_str(), "w"));
  ::umask(old);
  if (!f || PEM_write_PrivateKey(f.get(), pkey, nullptr, nullptr, 0, nullptr, nullptr) != 1) fail("cannot write " + tmp);
  f.reset();
  fs::rename(tmp, path, ec);
  if (ec) fail("cannot write " + path + ": " + ec.message());
}

/// The certificate to path, through a ".partial" file renamed when whole.
void write_cert(const std::string& path, X509* x) {
  std::error_code ec;
  const std::string tmp = path + ".partial";
  std::unique_ptr<FILE, Free> f(std::fopen(tmp.c_str(), "w"));
  if (!f || PEM_write_X509(f.get(), x) != 1) fail("cannot write " + tmp);
  f.reset();
  fs::rename(tmp, path, ec);
  if (ec) fail("cannot write " + path + ": " + ec.message());
}

}  // namespace

CertificateFiles ensure_certificate(const std::string& dir, const std::string& address, const std::string& cert,
                                    const std::string& key) {
  if (!cert.empty() || !key.empty()) return given_certificate(cert, key);
  CertificateFiles out;
  std::string name = address;  // one pair per address: ':' of IPv6 is no file name character
  for (char& ch : name) {
    if (ch == ':') ch = '_';
  }
  out.cert = dir + "/ulna-" + name + ".crt.pem";
  out.key = dir + "/ulna-" + name + ".key.pem";
  if (fs::exists(out.cert) && fs::exists(out.key)) {
    auto c = read_cert(out.cert);
    if (c && X509_cmp_time(X509_get0_notAfter(c.get()), nullptr) > 0) {  // still valid: reused
      out.sha256 = fingerprint(c.get());
      return out;
    }
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) fail("cannot create " + dir + ": " + ec.message());
  std::unique_ptr<EVP_PKEY, Free> pkey(EVP_EC_gen("P-256"));
  if (!pkey) fail("cannot make a P-256 key");
  const std::unique_ptr<X509, Free> x = self_signed(address, pkey.get());
  write_key(out.key, pkey.get());
  write_cert(out.cert, x.get());
  out.created = true;
  out.sha256 = fingerprint(x.get());
  return out;
}

}  // namespace ulna::viewer
