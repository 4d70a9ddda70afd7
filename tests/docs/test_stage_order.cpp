// The control cycle's stages as docs/architecture.md lists them ("One tracker sample, from the
// operator to a torque", step 2) are control::Stage's, in its order, and each names a header of
// include/ulna/control/: the docs cannot drift from the enum (Controller::step's order is the
// enum's by reading, stages.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/text_scan.hpp"
#include "ulna/control/stages.hpp"

namespace {

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// The backticked names that open the numbered sub-list under "**`Controller::step`**".
std::vector<std::string> documented_stages(const std::string& doc) {
  const std::size_t from = doc.find("**`Controller::step`**");
  const std::size_t to = doc.find("\n3. ", from);
  std::vector<std::string> names;
  if (from == std::string::npos || to == std::string::npos) return names;
  const std::string block = doc.substr(from, to - from);
  // an item is "   N. `name` ...": three spaces, a number, ". `", a lower-case name, "`"
  for (const std::string& line : ulna::test::lines_of(block)) {
    const std::size_t dot = line.find(". `");
    if (line.rfind("   ", 0) != 0 || dot == std::string::npos || dot <= 3) continue;
    if (line.find_first_not_of("0123456789", 3) != dot) continue;
    const std::size_t end = line.find('`', dot + 3);
    const std::string name = line.substr(dot + 3, end == std::string::npos ? 0 : end - dot - 3);
    if (!name.empty() && name.find_first_not_of("abcdefghijklmnopqrstuvwxyz_") == std::string::npos) names.push_back(name);
  }
  return names;
}

TEST(StageOrder, TheArchitectureDocListsTheStagesInTheCodesOrder) {
  const std::string doc = read_file(std::string(ULNA_SOURCE_DIR) + "/docs/architecture.md");
  ASSERT_FALSE(doc.empty()) << "docs/architecture.md not found under " << ULNA_SOURCE_DIR;
  const std::vector<std::string> listed = documented_stages(doc);
  ASSERT_EQ(listed.size(), ulna::control::kStageFiles.size()) << "the numbered stage list under Controller::step";
  for (std::size_t k = 0; k < listed.size(); ++k) {
    EXPECT_EQ(listed[k], ulna::control::kStageFiles[k]) << "stage " << k + 1;
  }
}

TEST(StageOrder, EveryStageIsAHeaderOfItsOwn) {
  for (std::string_view name : ulna::control::kStageFiles) {
    const std::string path = std::string(ULNA_SOURCE_DIR) + "/include/ulna/control/" + std::string(name) + ".hpp";
    EXPECT_TRUE(std::filesystem::exists(path)) << path;
  }
}

}  // namespace
