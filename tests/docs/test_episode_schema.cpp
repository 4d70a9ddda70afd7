// docs/episodes.md's table of datasets is the episode schema's (src/episode/layout.hpp,
// kDatasets): every dataset the writer makes and the reader checks is in the table with its
// shape and type, and the table names no other. The writer and the reader are built from the
// schema; this holds the docs to it.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "episode/layout.hpp"
#include "support/text_scan.hpp"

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
  // a row is "| `/names`... | (shape) type | what it holds |"
  for (const std::string& line : ulna::test::lines_of(doc)) {
    if (line.rfind("| `/", 0) != 0) continue;
    // the cells between the pipes, without their padding: {"`/names`...", "(shape) type", ...}
    const std::vector<std::string> cells = ulna::test::pieces_between(line, "| ", " |");
    const std::size_t second = line.find(" | ");
    const std::size_t third = second == std::string::npos ? second : line.find(" |", second + 3);
    if (cells.empty() || third == std::string::npos) continue;
    std::vector<std::string> names;
    for (const std::string& n : ulna::test::pieces_between(cells[0], "`", "`")) {
      names.push_back(n.front() == '/' ? n : names.front().substr(0, names.front().rfind('/') + 1) + n);
    }
    const std::string form = line.substr(second + 3, third - second - 3);
    const std::string type = form.substr(form.rfind(' '));  // " float64"
    std::vector<std::string> shapes;
    for (const std::string& p : ulna::test::pieces_between(form, "(", ")")) shapes.push_back("(" + p + ")");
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
