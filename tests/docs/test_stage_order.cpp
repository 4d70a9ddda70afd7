// The control cycle's stages as docs/architecture.md lists them ("One tracker sample, from the
// operator to a torque", step 2) are control::Stage's, in its order, and each names a header of
// include/ulna/control/: the docs cannot drift from the enum (Controller::step's order is the
// enum's by reading, stages.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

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
  const std::regex item(R"(\n {3}(\d+)\. `([a-z_]+)`)");
  for (auto it = std::sregex_iterator(block.begin(), block.end(), item); it != std::sregex_iterator(); ++it) {
    names.push_back((*it)[2].str());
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
