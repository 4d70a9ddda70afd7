// The run report's one serialiser (run_report.hpp): every struct's fields() walked to write the
// file and to read it back.
#include "teleop/run_report.hpp"

#include "io/json_input.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace ulna::teleop {
namespace {

using nlohmann::json;

template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};
template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};
template <class T>
struct IsMap : std::false_type {};
template <class T>
struct IsMap<std::map<std::string, T>> : std::true_type {};
template <class T>
struct IsTuple : std::false_type {};
template <class... T>
struct IsTuple<std::tuple<T...>> : std::true_type {};

struct NoField {
  template <class M>
  void operator()(const char*, M&) const {}
};
template <class T>
concept Fielded = requires(T& t) {
  T::fields(t, NoField{});
};

template <class T>
json write(const T& v) {
  if constexpr (Fielded<T>) {
    json j = json::object();
    T::fields(v, [&](const char* key, const auto& m) {
      if (m) j[key] = write(*m);
    });
    return j;
  } else if constexpr (IsOptional<T>::value) {  // a Nullable: null when empty
    return v ? write(*v) : json(nullptr);
  } else if constexpr (IsVector<T>::value) {
    json a = json::array();
    for (const auto& e : v) a.push_back(write(e));
    return a;
  } else if constexpr (IsMap<T>::value) {
    json o = json::object();
    for (const auto& [k, e] : v) o[k] = write(e);
    return o;
  } else if constexpr (IsTuple<T>::value) {
    json a = json::array();
    std::apply([&](const auto&... e) { (a.push_back(write(e)), ...); }, v);
    return a;
  } else if constexpr (std::is_floating_point_v<T>) {
    return std::isfinite(v) ? json(v) : json(nullptr);  // as nlohmann's dump writes it, so the round trip holds in memory
  } else {
    return json(v);
  }
}

[[noreturn]] void wrong(const std::string& what, const std::string& path, const char* expected, const json& j) {
  if (path.empty()) {  // the document itself
    throw std::invalid_argument(what + ": not a run report: a JSON " + j.type_name() + ", expected an object");
  }
  throw std::invalid_argument(what + ": the field " + path + ": " + expected + " expected, got " + j.type_name());
}

std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

template <class T>
void read(const json& j, T& out, const std::string& what, const std::string& path);

/// A count: an integer (or a number with an integer's value, as an older writer may have made it).
template <class T>
void read_integer(const json& j, T& out, const std::string& what, const std::string& path) {
  static_assert(sizeof(T) == sizeof(std::int64_t) && std::is_signed_v<T>, "the report's counts are 64-bit signed");
  if (j.is_number_integer() && !j.is_number_unsigned()) {
    out = static_cast<T>(j.get<std::int64_t>());
    return;
  }
  if (j.is_number_unsigned() && j.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
    out = static_cast<T>(j.get<std::uint64_t>());
    return;
  }
  const double d = j.is_number_float() ? j.get<double>() : std::nan("");
  if (!(std::floor(d) == d && std::abs(d) < 9e15)) wrong(what, path, "an integer", j);
  out = static_cast<T>(d);
}

template <class T>
void read_fields(const json& j, T& out, const std::string& what, const std::string& path) {
  if (!j.is_object()) wrong(what, path, "an object", j);
  T::fields(out, [&](const char* key, auto& m) {
    const auto it = j.find(key);
    if (it == j.end()) return;
    m.emplace();
    read(*it, *m, what, join(path, key));
  });
}

template <class T>
void read(const json& j, T& out, const std::string& what, const std::string& path) {
  if constexpr (Fielded<T>) {
    read_fields(j, out, what, path);
  } else if constexpr (IsOptional<T>::value) {  // a Nullable
    if (j.is_null()) {
      out.reset();
    } else {
      out.emplace();
      read(j, *out, what, path);
    }
  } else if constexpr (IsVector<T>::value) {
    if (!j.is_array()) wrong(what, path, "an array", j);
    out.resize(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) read(j[i], out[i], what, path + "[" + std::to_string(i) + "]");
  } else if constexpr (IsMap<T>::value) {
    if (!j.is_object()) wrong(what, path, "an object", j);
    for (const auto& [k, e] : j.items()) read(e, out[k], what, join(path, k));
  } else if constexpr (IsTuple<T>::value) {
    if (!j.is_array() || j.size() != std::tuple_size_v<T>) wrong(what, path, "an array of its parts", j);
    std::size_t i = 0;
    const auto part = [&](auto& e) {
      read(j[i], e, what, path + "[" + std::to_string(i) + "]");
      ++i;
    };
    std::apply([&](auto&... e) { (part(e), ...); }, out);
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!j.is_boolean()) wrong(what, path, "true or false", j);
    out = j.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    read_integer(j, out, what, path);
  } else if constexpr (std::is_floating_point_v<T>) {
    if (j.is_null()) {  // a measurement that came out NaN or infinite (a law with no stiffness): written as null
      out = std::numeric_limits<T>::quiet_NaN();
      return;
    }
    if (!j.is_number()) wrong(what, path, "a number", j);
    out = j.get<T>();
  } else {
    static_assert(std::is_same_v<T, std::string>, "a report field's type the serialiser knows");
    if (!j.is_string()) wrong(what, path, "a string", j);
    out = j.get<std::string>();
  }
}

/// report_numbers' walk: numbers by dotted name; arrays (the series, the stops) are not walked.
template <class T>
void numbers(const T& v, const std::string& path, std::map<std::string, double>& out) {
  if constexpr (Fielded<T>) {
    T::fields(v, [&](const char* key, const auto& m) {
      if (m) numbers(*m, join(path, key), out);
    });
  } else if constexpr (IsOptional<T>::value) {
    if (v) numbers(*v, path, out);
  } else if constexpr (IsMap<T>::value) {
    for (const auto& [k, e] : v) numbers(e, join(path, k), out);
  } else if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    if (!std::isnan(static_cast<double>(v))) out[path] = static_cast<double>(v);  // a null is no number
  }
}

}  // namespace

std::map<std::string, double> report_numbers(const RunReport& r) {
  std::map<std::string, double> out;
  numbers(r, "", out);
  return out;
}

const json& RunReport::section(const std::string& name) const {
  static const json kNull;
  const auto it = sections.find(name);
  return it == sections.end() ? kNull : it->second;
}

json to_json(const Percentiles& p) { return write(p); }

void read_report_part(const json& j, std::vector<InterlockStopReport>& out, const std::string& what) { read(j, out, what, ""); }

json to_json(const RunReport& r) {
  json j = write(r);
  for (const auto& [name, part] : r.sections) {
    if (!j.contains(name)) j[name] = part;  // a section named as a field (none is: the reader keeps them apart) never hides it
  }
  return j;
}

RunReport run_report_from_json(const json& j, const std::string& what) {
  RunReport r;
  read_fields(j, r, what, "");
  bool known = false;
  for (auto it = j.begin(); it != j.end(); ++it) {  // (not a structured binding: clang 14 cannot capture one)
    const std::string& key = it.key();
    known = false;
    RunReport::fields(r, [&](const char* name, auto&) { known = known || key == name; });
    if (!known) r.sections[key] = *it;
  }
  return r;
}

RunReport read_run_report(const std::string& path) { return run_report_from_json(io::read_json_file(path, "report"), path); }

}  // namespace ulna::teleop
