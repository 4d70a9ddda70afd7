#include "io/json_input.hpp"

#include <cmath>
#include <fstream>
#include <istream>
#include <sstream>
#include <stdexcept>

namespace ulna::io {

using nlohmann::json;

int json_depth(std::string_view text, int stop_at) noexcept {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > deepest) deepest = depth;
      if (deepest >= stop_at) return deepest;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

namespace {

/// nlohmann's message without its "[json.exception.parse_error.101] " prefix.
std::string exception_text(const json::exception& e) {
  std::string what = e.what();
  if (const auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
  return what;
}

}  // namespace

json parse_json(std::string_view text, const JsonLimits& limits, std::string& error) {
  error.clear();
  if (text.size() > limits.max_bytes) {
    error = "longer than " + std::to_string(limits.max_bytes) + " bytes";
    return json(json::value_t::discarded);
  }
  if (json_depth(text, limits.max_depth + 1) > limits.max_depth) {
    error = "nested deeper than " + std::to_string(limits.max_depth) + " levels";
    return json(json::value_t::discarded);
  }
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // one line: its column is what helps ("parse error at line 1, column 7: ..." -> "column 7: ...")
    std::string why = exception_text(e);
    if (const auto p = why.find("column "); p != std::string::npos) why = why.substr(p);
    error = "malformed JSON at " + why;
  } catch (const json::exception& e) {  // e.g. a number too large for a double (1e400)
    error = std::string("malformed JSON: ") + exception_text(e);
  }
  return json(json::value_t::discarded);
}

bool read_line(std::istream& in, std::string& line, std::size_t max_bytes, bool& too_long) {
  line.clear();
  too_long = false;
  std::streambuf* sb = in.rdbuf();
  if (!sb) return false;
  bool any = false;
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return any;
    }
    any = true;
    if (c == '\n') return true;
    if (line.size() < max_bytes) {
      line.push_back(static_cast<char>(c));
    } else {
      too_long = true;  // consume the rest of the line, keep nothing more
    }
  }
}

bool JsonLinesReader::next(json& value, std::string& error) {
  bool too_long = false;
  while (read_line(in_, text_, limits_.max_bytes, too_long)) {
    ++line_;
    if (too_long) {
      value = json(json::value_t::discarded);
      error = "longer than " + std::to_string(limits_.max_bytes) + " bytes";
      return true;
    }
    const auto first = text_.find_first_not_of(" \t\r");
    if (first == std::string::npos || text_[first] == '#') continue;
    value = parse_json(text_, limits_, error);
    return true;
  }
  return false;
}

json read_json_file(const std::string& path, const std::string& what, JsonLimits limits) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open " + what + " " + path);
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  f.seekg(0, std::ios::beg);
  if (size < 0 || static_cast<std::size_t>(size) > limits.max_bytes) {
    throw std::runtime_error(path + ": larger than " + std::to_string(limits.max_bytes) + " bytes");
  }
  std::string text(static_cast<std::size_t>(size), '\0');
  if (!f.read(text.data(), size)) throw std::runtime_error("cannot read " + what + " " + path);
  if (json_depth(text, limits.max_depth + 1) > limits.max_depth) {
    throw std::runtime_error(path + ": nested deeper than " + std::to_string(limits.max_depth) + " levels");
  }
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // the byte nlohmann stopped at, as a line and column
    const std::size_t at = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    long line = 1, column = 1;
    for (std::size_t i = 0; i < at; ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    throw std::runtime_error(path + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + what +
                             " is not valid JSON: " + exception_text(e));
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": " + what + " is not valid JSON: " + exception_text(e));
  }
}

const json& member(const json& j, const char* key) noexcept {
  static const json kNull;
  if (!j.is_object()) return kNull;
  const auto it = j.find(key);
  return it == j.end() ? kNull : *it;
}

std::string get_finite(const json& j, const char* key, double& out, bool required) {
  if (!j.is_object()) return "expected an object";
  const auto it = j.find(key);
  if (it == j.end()) return required ? std::string("missing \"") + key + "\"" : std::string();
  if (!it->is_number()) return std::string("\"") + key + "\" must be a number";
  const double v = it->get<double>();
  if (!std::isfinite(v)) return std::string("\"") + key + "\" is not finite";
  out = v;
  return {};
}

std::string get_string(const json& j, const char* key, std::string& out, bool required) {
  if (!j.is_object()) return "expected an object";
  const auto it = j.find(key);
  if (it == j.end()) return required ? std::string("missing \"") + key + "\"" : std::string();
  if (!it->is_string()) return std::string("\"") + key + "\" must be a string";
  out = it->get<std::string>();
  return {};
}

}  // namespace ulna::io
