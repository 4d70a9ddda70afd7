#include "viewer/qr_text.hpp"

#include <cerrno>
#include <stdexcept>
#include <string>

#ifdef ULNA_HAVE_QRENCODE
#include <qrencode.h>
#endif

namespace ulna::viewer {

bool qr_available() {
#ifdef ULNA_HAVE_QRENCODE
  return true;
#else
  return false;
#endif
}

std::vector<std::vector<bool>> qr_modules(std::string_view text) {
  if (text.empty()) throw std::invalid_argument("QR code: empty text");
#ifdef ULNA_HAVE_QRENCODE
  const std::string s(text);  // NUL-terminated for libqrencode
  errno = 0;
  QRcode* code = QRcode_encodeData(static_cast<int>(s.size()), reinterpret_cast<const unsigned char*>(s.data()), 0, QR_ECLEVEL_M);
  if (!code) {
    if (errno == ERANGE)
      throw std::invalid_argument("QR code: " + std::to_string(s.size()) + " bytes are too many for a QR code");
    throw std::runtime_error("QR code: libqrencode failed (errno " + std::to_string(errno) + ")");
  }
  const int n = code->width;
  std::vector<std::vector<bool>> rows(n, std::vector<bool>(n));
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) rows[y][x] = (code->data[y * n + x] & 1) != 0;  // bit 0: dark
  }
  QRcode_free(code);
  return rows;
#else
  throw std::runtime_error("QR code: this build has no libqrencode (apt-get install libqrencode-dev, then cmake again)");
#endif
}

std::string qr_text(std::string_view text) {
  const auto rows = qr_modules(text);
  constexpr int kQuiet = 4;  // [modules] the quiet zone a reader needs around the code
  const int n = static_cast<int>(rows.size()), total = n + 2 * kQuiet;
  const auto light = [&](int x, int y) {  // in the code with its quiet zone; below the last row: light
    x -= kQuiet;
    y -= kQuiet;
    return x < 0 || y < 0 || x >= n || y >= n || !rows[y][x];
  };
  std::string out;
  for (int y = 0; y < total; y += 2) {
    for (int x = 0; x < total; ++x) {
      const bool top = light(x, y), bottom = light(x, y + 1);
      out += top && bottom ? "\u2588" : top ? "\u2580" : bottom ? "\u2584" : " ";
    }
    out += '\n';
  }
  return out;
}

}  // namespace ulna::viewer
