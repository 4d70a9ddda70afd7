// Small text scanners for the tests that hold docs to the code (tests/docs/). Plain string
// searches, not <regex>: GCC 12's std::regex trips -Wmaybe-uninitialized in the -O1 sanitizer
// build, and these tables need no more than "every piece between two delimiters".
#pragma once

#include <string>
#include <vector>

namespace ulna::test {

/// Every piece of `text` that lies between an `open` and the next `close` after it, in order,
/// delimiters excluded ("`a` and `b`", "`", "`" -> {"a", "b"}). An unclosed last piece is dropped.
inline std::vector<std::string> pieces_between(const std::string& text, const std::string& open, const std::string& close) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while ((at = text.find(open, at)) != std::string::npos) {
    const std::size_t from = at + open.size();
    const std::size_t to = text.find(close, from);
    if (to == std::string::npos) break;
    out.push_back(text.substr(from, to - from));
    at = to + close.size();
  }
  return out;
}

/// The lines of `text`, without their '\n'.
inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t end = text.find('\n', at);
    out.push_back(text.substr(at, end == std::string::npos ? std::string::npos : end - at));
    if (end == std::string::npos) break;
    at = end + 1;
  }
  return out;
}

}  // namespace ulna::test
