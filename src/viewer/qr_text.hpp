#pragma once
// A URL as a QR code drawn in a terminal (docs/xr.md, "The headset URL as a QR code"): the
// headset scans it instead of its operator typing the control token. Encoded by libqrencode
// (optional: a build without it has no QR codes, qr_available() says so).
#include <string>
#include <string_view>
#include <vector>

namespace ulna::viewer {

/// Whether this build can make QR codes (libqrencode found at configure time).
bool qr_available();

/// text's QR code (byte mode, error correction M, the smallest version that holds it): n rows of n
/// modules, true where a module is dark. Throws std::invalid_argument if text is empty or too
/// long for a QR code (2331 bytes at M), std::runtime_error if !qr_available().
std::vector<std::vector<bool>> qr_modules(std::string_view text);

/// qr_modules(text) with a 4-module quiet zone, in Unicode half blocks (U+2580 upper, U+2584
/// lower, U+2588 full; a space dark): each character two modules of a column, light modules
/// drawn, so that a light-on-dark terminal shows dark modules on a light ground. One line per two
/// module rows, each ending in '\n'. Same throws as qr_modules.
std::string qr_text(std::string_view text);

}  // namespace ulna::viewer
