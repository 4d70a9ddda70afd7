#include "io/terminal_text.hpp"

#include <cstdint>
#include <cstdio>

namespace ulna::io {
namespace {

/// The length of the UTF-8 sequence at text[i] and its code point; 0 if it is not one.
std::size_t utf8_at(std::string_view text, std::size_t i, char32_t& cp) noexcept {
  const auto b = [&](std::size_t k) { return static_cast<std::uint8_t>(text[i + k]); };
  const std::uint8_t c = b(0);
  std::size_t len = 0;
  char32_t min = 0;
  if (c < 0x80) {
    cp = c;
    return 1;
  } else if (c >= 0xc2 && c <= 0xdf) {
    len = 2, cp = c & 0x1f, min = 0x80;
  } else if (c >= 0xe0 && c <= 0xef) {
    len = 3, cp = c & 0x0f, min = 0x800;
  } else if (c >= 0xf0 && c <= 0xf4) {
    len = 4, cp = c & 0x07, min = 0x10000;
  } else {
    return 0;
  }
  if (i + len > text.size()) return 0;
  for (std::size_t k = 1; k < len; ++k) {
    if ((b(k) & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (b(k) & 0x3f);
  }
  if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return 0;
  return len;
}

/// Code points a terminal acts on beyond C0: C1 controls, bidirectional embeddings,
/// overrides and isolates, line and paragraph separators.
bool acts_on_terminal(char32_t cp) noexcept {
  return (cp >= 0x80 && cp <= 0x9f) || (cp >= 0x202a && cp <= 0x202e) || (cp >= 0x2066 && cp <= 0x2069) || cp == 0x2028 ||
         cp == 0x2029 || cp == 0x200e || cp == 0x200f || cp == 0x061c;
}

}  // namespace

bool valid_utf8(std::string_view text) noexcept {
  char32_t cp = 0;
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t len = utf8_at(text, i, cp);
    if (len == 0) return false;
    i += len;
  }
  return true;
}

std::string terminal_safe(std::string_view text, std::size_t max_bytes) {
  const std::string_view shown = text.substr(0, max_bytes);
  std::string out;
  out.reserve(shown.size());
  char buf[16];
  char32_t cp = 0;
  for (std::size_t i = 0; i < shown.size();) {
    const std::size_t len = utf8_at(shown, i, cp);
    if (len == 0 || cp < 0x20 || cp == 0x7f) {  // not UTF-8, a C0 control or DEL: the byte
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(static_cast<std::uint8_t>(shown[i])));
      out += buf;
      ++i;
      continue;
    }
    if (acts_on_terminal(cp)) {
      std::snprintf(buf, sizeof buf, "\\u{%04x}", static_cast<unsigned>(cp));
      out += buf;
    } else if (cp == '\\') {
      out += "\\\\";
    } else {
      out.append(shown.substr(i, len));
    }
    i += len;
  }
  if (text.size() > shown.size()) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

}  // namespace ulna::io
