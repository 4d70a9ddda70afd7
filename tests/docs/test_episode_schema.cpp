// docs/episodes.md's table of datasets is the episode schema's (src/episode/layout.hpp,
// kDatasets): every dataset the writer makes and the reader checks is in the table with its
// shape and type, and the table names no other. The writer and the reader are built from the
// schema; this holds the docs to it.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "episode/layout.hpp"

namespace {

namespace L = ulna::episode::layout;

/// The shape and type as the docs write them: "(T, 2, 7) float64", "(Tc, n) float64", ...
std::string documented_form(const L::Dataset& d) {
  if (d.type == L::kString) return "scalar string";
  std::string s = d.rate == L::kControl ? "(Tc" : "(T";
  if (d.rank == 0) s += ",";
  for (int k = 0; k < d.rank; ++k) {
    const int dim = d.row[static_cast<std::size_t>(k)];
    const std::map<int, std::string> names = {{L::kJoints, "n"},   {L::kTouchSensors, "n_touch"},
                                              {L::kSimQpos, "nq"}, {L::kSimQvel, "nv"},
                                              {L::kHeight, "H"},   {L::kWidth, "W"}};
    s += ", " + (dim > 0 ? std::to_string(dim) : names.at(dim));
  }
  s += ")";
  return s + (d.type == L::kFloat64 ? " float64" : d.type == L::kInt8 ? " int8" : " uint8");
}

/// Each dataset the table names, with the shape and type its row gives it. A row may name
/// several (`/a/b/x`, `y`: /a/b/y) and give each its shape ("(T, nq), (T, nv) float64").
std::map<std::string, std::string> documented_datasets(const std::string& doc) {
  std::map<std::string, std::string> out;
  const std::regex row(R"(\n\| (`/[^|]+) \| ([^|]+) \| [^\n]*)");
  for (auto it = std::sregex_iterator(doc.begin(), doc.end(), row); it != std::sregex_iterator(); ++it) {
    std::vector<std::string> names;
    const std::string cell = (*it)[1].str();
    const std::regex quoted("`([^`]+)`");
    for (auto q = std::sregex_iterator(cell.begin(), cell.end(), quoted); q != std::sregex_iterator(); ++q) {
      const std::string n = (*q)[1].str();
      names.push_back(n.front() == '/' ? n : names.front().substr(0, names.front().rfind('/') + 1) + n);
    }
    std::string form = (*it)[2].str();
    const std::size_t type_at = form.rfind(' ');
    const std::string type = form.substr(type_at);  // " float64"
    std::vector<std::string> shapes;
    const std::regex paren(R"(\([^)]*\))");
    for (auto p = std::sregex_iterator(form.begin(), form.end(), paren); p != std::sregex_iterator(); ++p) {
      shapes.push_back((*p)[0].str());
    }
    for (std::size_t k = 0; k < names.size(); ++k) {
      out[names[k]] = form == "scalar string" ? form : (shapes.size() == names.size() ? shapes[k] : shapes.at(0)) + type;
    }
  }
  return out;
}

TEST(EpisodeSchema, TheDocsTableIsTheSchema) {
  std::ifstream f(std::string(ULNA_SOURCE_DIR) + "/docs/episodes.md");
  std::stringstream s;
  s << f.rdbuf();
  const std::map<std::string, std::string> docs = documented_datasets(s.str());
  ASSERT_FALSE(docs.empty()) << "no dataset table in docs/episodes.md";
  for (const L::Dataset& d : L::kDatasets) {
    const auto it = docs.find(d.name);
    ASSERT_NE(it, docs.end()) << d.name << " is not in docs/episodes.md's table";
    EXPECT_EQ(it->second, documented_form(d)) << d.name;
  }
  for (const auto& [name, form] : docs) {
    bool known = false;
    for (const L::Dataset& d : L::kDatasets) known = known || name == d.name;
    EXPECT_TRUE(known) << "docs/episodes.md names " << name << " (" << form << "), which the schema has not";
  }
}

TEST(EpisodeSchema, EveryNameIsOnceInTheSchema) {
  for (const L::Dataset& a : L::kDatasets) {
    int n = 0;
    for (const L::Dataset& b : L::kDatasets) n += std::string(a.name) == b.name ? 1 : 0;
    EXPECT_EQ(n, 1) << a.name;
    EXPECT_EQ(&L::dataset(a.name), &a);
  }
  EXPECT_THROW(L::dataset("/observations/nothing"), std::invalid_argument);
}

}  // namespace
