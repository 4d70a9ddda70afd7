// Session files: operator samples as JSON Lines (docs/formats.md).
#pragma once

#include <cstddef>
#include <iosfwd>
#include <string>

#include "ulna/hand/glove.hpp"
#include "ulna/scenarios.hpp"

namespace ulna::io {

/// A session's limits: time stamps in [0, kMaxSessionSeconds]; no gap between consecutive
/// samples (in time order) over kMaxSessionGap; at most kMaxSessionEvents samples (about
/// three hours of two trackers and two gloves at 100 Hz). The first sample may not be more
/// than kMaxSessionGap after t = 0 either.
inline constexpr double kMaxSessionSeconds = 86400.0;  ///< one day [s]
inline constexpr double kMaxSessionGap = 600.0;        ///< [s]
inline constexpr std::size_t kMaxSessionEvents = 4'000'000;
inline constexpr std::size_t kMaxSessionErrors = 100;  ///< messages kept; more bad lines are counted in one last message

/// Reads a session file. Lines that fail to parse (or whose "t" is not a finite time within
/// [0, kMaxSessionSeconds]) are reported in `errors` ("line n: why") and skipped; returns the
/// session (events sorted by time). Throws std::runtime_error if the file cannot be opened,
/// holds more than kMaxSessionEvents samples or has a gap over kMaxSessionGap (naming the line).
/// Lines with raw glove values ({"glove_raw": [...]}) are mapped with `glove` (an error
/// without one).
Session read_session(const std::string& path, std::vector<std::string>* errors = nullptr,
                     const hand::GloveMapper* glove = nullptr);
Session read_session(std::istream& in, std::vector<std::string>* errors = nullptr, const hand::GloveMapper* glove = nullptr);

/// Writes one event per line; non-finite numbers are written as null.
void write_session(std::ostream& out, const Session& session);
std::string event_line(const OperatorEvent& e);

}  // namespace ulna::io
