// The bounded JSON input every reader goes through (src/io/json_input.hpp): size and depth
// limits, line numbers, no crash on deep or long input.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "io/json_input.hpp"

namespace ulna::io {
namespace {

using nlohmann::json;

std::string nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

TEST(JsonInput, DepthCountsArraysAndObjectsButNotStrings) {
  EXPECT_EQ(json_depth("1", 100), 0);
  EXPECT_EQ(json_depth("[[1], {\"a\": [2]}]", 100), 3);
  EXPECT_EQ(json_depth("\"[[[[\"", 100), 0) << "brackets inside a string";
  EXPECT_EQ(json_depth("[\"\\\"[[\"]", 100), 1) << "an escaped quote does not end the string";
  EXPECT_EQ(json_depth(nested(100000), 17), 17) << "stops counting at the limit";
}

TEST(JsonInput, ParseRefusesTooDeepAndTooLongTextWithAReason) {
  std::string why;
  EXPECT_FALSE(parse_json(nested(16), {}, why).is_discarded()) << why;
  EXPECT_TRUE(parse_json(nested(17), {}, why).is_discarded());
  EXPECT_EQ(why, "nested deeper than 16 levels");
  EXPECT_TRUE(parse_json(nested(100000), {}, why).is_discarded()) << "100 000 levels: refused, not a stack overflow";
  EXPECT_TRUE(parse_json(std::string(2000, ' ') + "1", {1000, 16}, why).is_discarded());
  EXPECT_EQ(why, "longer than 1000 bytes");
  EXPECT_TRUE(parse_json("{\"a\": tru}", {}, why).is_discarded());
  EXPECT_EQ(why.rfind("malformed JSON at column ", 0), 0u) << why;
  EXPECT_TRUE(parse_json("{\"t\": 1e400}", {}, why).is_discarded());
  EXPECT_EQ(why, "malformed JSON: number overflow parsing '1e400'");
}

TEST(JsonInput, LinesAreNumberedLongLinesConsumedAndBlankLinesSkipped) {
  std::stringstream in("{\"a\": 1}\n\n# comment\n" + std::string(3000, 'x') + "\n[1, 2]\nnot json\n{\"last\": true}");
  JsonLinesReader r(in, {1024, 16});
  json j;
  std::string why;
  ASSERT_TRUE(r.next(j, why));
  EXPECT_EQ(r.line(), 1);
  EXPECT_EQ(j["a"], 1);
  ASSERT_TRUE(r.next(j, why));
  EXPECT_EQ(r.line(), 4);
  EXPECT_TRUE(j.is_discarded());
  EXPECT_EQ(why, "longer than 1024 bytes");
  ASSERT_TRUE(r.next(j, why));
  EXPECT_EQ(r.line(), 5) << "the rest of the long line was consumed, not taken as the next line";
  EXPECT_EQ(j, json::array({1, 2}));
  ASSERT_TRUE(r.next(j, why));
  EXPECT_TRUE(j.is_discarded());
  ASSERT_TRUE(r.next(j, why));
  EXPECT_EQ(r.line(), 7);
  EXPECT_TRUE(j["last"].get<bool>()) << "the last line needs no newline";
  EXPECT_FALSE(r.next(j, why));
}

TEST(JsonInput, AFileWithASyntaxErrorNamesItsLineAndColumn) {
  const std::string path = testing::TempDir() + "ulna_json_input_bad.json";
  std::ofstream(path) << "{\n  \"a\": 1,\n  \"b\": ]\n}\n";
  try {
    read_json_file(path, "report");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":3:8: report is not valid JSON", 0), 0u) << e.what();
  }
  std::ofstream(path) << nested(65);
  EXPECT_THROW(read_json_file(path, "report"), std::runtime_error);
  std::ofstream(path) << std::string(2048, ' ') << "1";
  EXPECT_THROW(read_json_file(path, "report", {1024, 64}), std::runtime_error);
  EXPECT_THROW(read_json_file(path + ".missing", "report"), std::runtime_error);
}

TEST(JsonInput, CheckedAccessNamesTheKey) {
  json j = json::parse(R"({"t": 1.5, "s": "x", "n": null})");
  j["big"] = std::numeric_limits<double>::infinity();
  double v = 0;
  std::string s;
  EXPECT_EQ(get_finite(j, "t", v), "");
  EXPECT_EQ(v, 1.5);
  EXPECT_EQ(get_finite(j, "s", v), "\"s\" must be a number");
  EXPECT_EQ(get_finite(j, "n", v), "\"n\" must be a number");
  EXPECT_EQ(get_finite(j, "big", v), "\"big\" is not finite");
  EXPECT_EQ(get_finite(j, "missing", v), "missing \"missing\"");
  EXPECT_EQ(get_finite(j, "missing", v, false), "");
  EXPECT_EQ(get_string(j, "t", s), "\"t\" must be a string");
  EXPECT_EQ(get_finite(json::array(), "t", v), "expected an object");
}

}  // namespace
}  // namespace ulna::io
