// Bounded JSON input: every JSON reader of ulna goes through here, so that no input can
// make a reader use unbounded memory, recurse without bound or crash (fuzz/ checks it).
//
//   JSON Lines (sessions, poses, joint angles, glove samples): each line at most
//   kMaxJsonLineBytes long and kMaxJsonLineDepth deep; a bad line is an error naming its
//   number, the other lines are read on.
//   JSON documents (reports, operator and glove configurations): at most kMaxJsonFileBytes
//   and kMaxJsonFileDepth deep; a syntax error names the file, line and column.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <iosfwd>
#include <string>
#include <string_view>

namespace ulna::io {

inline constexpr std::size_t kMaxJsonLineBytes = 1u << 20;  ///< one JSON Lines line [bytes] (1 MiB)
inline constexpr int kMaxJsonLineDepth = 16;                ///< nesting of arrays/objects in one line
inline constexpr std::size_t kMaxJsonFileBytes =
    64u << 20;  ///< one JSON document [bytes] (64 MiB; an hour's run report is about 15 MB)
inline constexpr int kMaxJsonFileDepth = 64;

struct JsonLimits {
  std::size_t max_bytes = kMaxJsonLineBytes;
  int max_depth = kMaxJsonLineDepth;
};

/// The deepest nesting of arrays and objects in a JSON text (strings skipped; the text need
/// not be valid). Stops counting at `stop_at`.
int json_depth(std::string_view text, int stop_at) noexcept;

/// Parses one JSON text within `limits`. Returns the value, or a discarded value with
/// `error` saying why (too long, too deep, or the syntax error and its column).
nlohmann::json parse_json(std::string_view text, const JsonLimits& limits, std::string& error);

/// Reads one line of at most `max_bytes` (without the '\n'); a longer line is consumed to
/// its end and `too_long` set. Returns false at the end of the stream.
bool read_line(std::istream& in, std::string& line, std::size_t max_bytes, bool& too_long);

/// JSON Lines: one value per line; blank lines and lines starting with '#' are skipped.
class JsonLinesReader {
 public:
  explicit JsonLinesReader(std::istream& in, JsonLimits limits = {}) : in_(in), limits_(limits) {}
  /// The next non-blank line's value: false at the end of the input. On a bad line `value`
  /// is discarded and `error` says why (without the line number: line()).
  bool next(nlohmann::json& value, std::string& error);
  long line() const noexcept { return line_; }

 private:
  std::istream& in_;
  JsonLimits limits_;
  std::string text_;
  long line_ = 0;
};

/// Reads a whole JSON document. Throws std::runtime_error "cannot open {what} {path}",
/// "{path}: larger than ..." or "{path}:{line}:{column}: {why}".
nlohmann::json read_json_file(const std::string& path, const std::string& what,
                              JsonLimits limits = {kMaxJsonFileBytes, kMaxJsonFileDepth});

// --- checked field access: an error message naming the key, or "" -------------------------

/// A member of an object, or null when it is missing or `j` is not an object (never
/// operator[] on a const object: a missing key there is undefined behaviour).
const nlohmann::json& member(const nlohmann::json& j, const char* key) noexcept;

/// `j[key]` as a finite number; "" on success. With `required` false a missing key leaves
/// `out` as it is.
std::string get_finite(const nlohmann::json& j, const char* key, double& out, bool required = true);
/// `j[key]` as a string.
std::string get_string(const nlohmann::json& j, const char* key, std::string& out, bool required = true);

}  // namespace ulna::io
