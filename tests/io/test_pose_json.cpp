// JSON forms of tracker poses: shapes, quaternions, and clear errors for bad lines.
#include <gtest/gtest.h>

#include "io/pose_json.hpp"

namespace ulna::io {
namespace {

using nlohmann::json;

std::string parse(const std::string& text, PoseSample* out = nullptr) {
  PoseSample s;
  auto e = parse_pose_sample(json::parse(text), s);
  if (out) *out = s;
  return e;
}

TEST(PoseJson, ReadsRotationMatrixRowMajor) {
  PoseSample s;
  ASSERT_EQ(parse(R"({"t": 1.5, "p": [0.1, 0.2, -0.3], "R": [[0,-1,0],[1,0,0],[0,0,1]]})", &s), "");
  EXPECT_DOUBLE_EQ(*s.t, 1.5);
  EXPECT_DOUBLE_EQ(s.X.p.z(), -0.3);
  EXPECT_DOUBLE_EQ(s.X.R(0, 1), -1.0);  // row 0, column 1
  EXPECT_DOUBLE_EQ(s.X.R(1, 0), 1.0);
}

TEST(PoseJson, ReadsQuaternionWxyz) {
  PoseSample s;
  const double h = std::sqrt(0.5);
  ASSERT_EQ(parse(R"({"p": [0, 0, 0], "quat": [)" + std::to_string(h) + ", 0, 0, " + std::to_string(h) + "]}", &s), "");
  EXPECT_FALSE(s.t.has_value());
  EXPECT_NEAR(s.X.R(1, 0), 1.0, 1e-6);  // 90 degrees about z
  EXPECT_NEAR(s.X.R(0, 1), -1.0, 1e-6);
}

TEST(PoseJson, RejectsBadInputWithAReason) {
  EXPECT_EQ(parse(R"({"R": [[1,0,0],[0,1,0],[0,0,1]]})"), "missing \"p\" (tracker position [x, y, z] in metres)");
  EXPECT_EQ(parse(R"({"p": [0, 0, 0]})"), "missing \"R\" (3x3 rotation, row-major) or \"quat\" ([w, x, y, z])");
  EXPECT_EQ(parse(R"({"p": [0, 0], "quat": [1,0,0,0]})"), "\"p\" must have 3 entries, got 2");
  EXPECT_EQ(parse(R"({"p": [0, "a", 0], "quat": [1,0,0,0]})"), "\"p\"[1] is not a number");
  EXPECT_EQ(parse(R"({"p": [0, 0, 0], "quat": [0,0,0,0]})"), "\"quat\" is the zero quaternion");
  EXPECT_NE(parse(R"({"p": [0, 0, 0], "quat": [2,0,0,0]})").find("not a unit quaternion"), std::string::npos);
  EXPECT_EQ(parse(R"({"p": [0, 0, 0], "R": [[1,0,0],[0,1,0],[0,0,1.2]]})"), "rotation is not orthonormal");
  EXPECT_EQ(parse(R"({"p": [0, 0, 0], "R": [[1,0,0],[0,1,0],[0,0,-1]]})"), "rotation is a reflection (det < 0)");
  EXPECT_EQ(parse(R"({"p": [0, 0, 0], "R": [[1,0,0],[0,1,0]]})"), "\"R\" must be 3 rows of 3 numbers");
  EXPECT_EQ(parse(R"({"p": [0, 0, 0], "R": [[1,0,0],[0,1,0],[0,0,1]], "quat": [1,0,0,0]})"),
            "give either \"R\" or \"quat\", not both");
  EXPECT_EQ(parse(R"({"t": "now", "p": [0, 0, 0], "quat": [1,0,0,0]})"), "\"t\" must be a number");
  EXPECT_EQ(parse("[1, 2, 3]"), "expected a JSON object");
}

TEST(PoseJson, AnglesAcceptFiveOrSix) {
  ArmAngles q;
  EXPECT_EQ(parse_arm_angles(json::parse(R"({"q": [1, 2, 3, 4, 5]})"), q), "");
  EXPECT_EQ(q[5], 0.0);
  EXPECT_EQ(parse_arm_angles(json::parse("[1, 2, 3, 4, 5, 6]"), q), "");
  EXPECT_EQ(q[5], 6.0);
  EXPECT_EQ(parse_arm_angles(json::parse(R"({"q": [1, 2]})"), q), "\"q\" must have 5 or 6 numbers");
  EXPECT_EQ(parse_arm_angles(json::parse(R"({"angles": [1, 2]})"), q),
            "missing \"q\" (joint angles q1..q5 or q1..q6 in radians)");
}

}  // namespace
}  // namespace ulna::io
