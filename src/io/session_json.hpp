// Session files: operator samples as JSON Lines (docs/formats.md).
#pragma once

#include <iosfwd>
#include <string>

#include "ulna/hand/glove.hpp"
#include "ulna/scenarios.hpp"

namespace ulna::io {

/// Reads a session file. Lines that fail to parse are reported in `errors` ("line n: why")
/// and skipped; returns the session (events sorted by time). Throws std::runtime_error if
/// the file cannot be opened.
/// Lines with raw glove values ({"glove_raw": [...]}) are mapped with `glove` (an error
/// without one).
Session read_session(const std::string& path, std::vector<std::string>* errors = nullptr,
                     const hand::GloveMapper* glove = nullptr);
Session read_session(std::istream& in, std::vector<std::string>* errors = nullptr,
                     const hand::GloveMapper* glove = nullptr);

/// Writes one event per line; non-finite numbers are written as null.
void write_session(std::ostream& out, const Session& session);
std::string event_line(const OperatorEvent& e);

}  // namespace ulna::io
