// Every reader against the hostile inputs that once crashed it, hung it or passed silently
// (the hardening issue's reproducers): a clear error naming the line, or a counted
// rejection; never a crash, an unbounded allocation or a silent default.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "io/bvh.hpp"
#include "io/glove_json.hpp"
#include "io/operator_json.hpp"
#include "io/session_json.hpp"
#include "teleop/report_compare.hpp"
#include "teleop/report_html.hpp"
#include "teleop/run_report.hpp"

namespace ulna::io {
namespace {

using nlohmann::json;

const char* kTracker = R"("side": "right", "tracker": {"p": [0.2, 0, -0.3], "quat": [1, 0, 0, 0]})";

std::string line(double t, const std::string& body = kTracker) {
  std::ostringstream s;
  s.precision(17);
  s << "{\"t\": " << t << ", " << body << "}\n";
  return s.str();
}

Session read(const std::string& text, std::vector<std::string>& errors) {
  std::stringstream ss(text);
  errors.clear();
  return read_session(ss, &errors);
}

TEST(SessionReader, TimeStampsOutsideADayOrNotFiniteAreRejectedWithTheirLine) {
  std::vector<std::string> errors;
  Session s = read(line(0.0) + line(0.01) + line(1e9), errors);
  EXPECT_EQ(s.events.size(), 2u);
  EXPECT_DOUBLE_EQ(s.duration, 0.01) << "a run of 1e9 s (years) is not started";
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "line 3: \"t\" = 1e+09 s is outside [0, 86400] s");
  s = read(line(1e300), errors);
  EXPECT_TRUE(s.events.empty());
  EXPECT_EQ(errors.size(), 1u);
  s = read(line(-1.0) + line(-2.0), errors);
  EXPECT_TRUE(s.events.empty()) << "all-negative time stamps: no samples (the run says so)";
  EXPECT_EQ(errors.size(), 2u);
  s = read("{\"t\": null, " + std::string(kTracker) + "}\n", errors);
  EXPECT_EQ(errors.at(0), "line 1: \"t\" must be a number (the sample's time [s])");
}

TEST(SessionReader, AGapOfMoreThanTenMinutesIsABrokenClock) {
  std::vector<std::string> errors;
  try {
    read(line(0.0) + line(1.0) + line(5000.0), errors);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "line 3: t = 5000 s is 4999 s after the sample before it (more than 600 s: a broken time stamp?)");
  }
}

TEST(SessionReader, TheFirstSampleMayNotStartHoursIntoTheSession) {
  std::vector<std::string> errors;
  try {
    read(line(86000.0) + line(86000.01), errors);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "line 1: t = 86000 s is 86000 s after the session's start (more than 600 s: a broken time stamp?)");
  }
}

TEST(SessionReader, OnlyTheFirstHundredErrorsAreKeptEachCut) {
  std::string text;
  for (int i = 0; i < 5000; ++i) text += "{\"t\": " + std::string(2000, '1') + "x}\n";  // long bad lines
  std::vector<std::string> errors;
  read(text, errors);
  ASSERT_EQ(errors.size(), kMaxSessionErrors + 1);
  for (const auto& e : errors) EXPECT_LE(e.size(), 320u);
  EXPECT_EQ(errors.back(), "... and 4900 more bad lines");
}

TEST(SessionReader, ATorsoWithoutRotationIsAnErrorNotUndefinedBehaviour) {
  std::vector<std::string> errors;
  const Session s = read("{\"t\": 0, \"torso\": {\"p\": [0, 0, 0]}}\n{\"t\": 0, \"torso\": 3}\n", errors);
  EXPECT_TRUE(s.events.empty());
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0], "line 1: \"torso.R\" must be 3 rows of 3 numbers");
  EXPECT_EQ(errors[1], "line 2: \"torso\" must be an object {\"p\": [...], \"R\": [[...], ...]}");
}

TEST(SessionReader, AZeroOrNonUnitQuaternionIsABrokenSampleNeverTheIdentity) {
  std::vector<std::string> errors;
  for (const char* q : {"[0, 0, 0, 0]", "[0.5, 0, 0, 0]", "[null, 0, 0, 1]", "[1e300, 1e300, 0, 0]"}) {
    const Session s =
        read(line(0.0, std::string(R"("side": "right", "tracker": {"p": [0.2, 0, -0.3], "quat": )") + q + "}"), errors);
    ASSERT_EQ(s.events.size(), 1u) << q << ": kept, for the controller to reject and count";
    EXPECT_FALSE(s.events[0].tracker.X_ST.R.allFinite()) << q;
    EXPECT_TRUE(errors.empty()) << q;
  }
  // the same rule as the pose reader's: a unit quaternion within 1e-3 is normalised
  const Session s = read(line(0.0, R"("side": "right", "tracker": {"p": [0.2, 0, -0.3], "quat": [1.0005, 0, 0, 0]})"), errors);
  EXPECT_TRUE(s.events.at(0).tracker.X_ST.R.isIdentity(1e-12));
}

TEST(SessionReader, AWrongTypeFailsItsLineOnlyWithAMessage) {
  std::vector<std::string> errors;
  const Session s = read(line(0.0, R"("side": 5, "tracker": {"p": [0, 0, 0], "quat": [1, 0, 0, 0]})") +
                             line(0.1, R"("side": "right", "frame": 7, "tracker": {"p": [0, 0, 0], "quat": [1, 0, 0, 0]})") +
                             line(0.2, R"("side": "right", "tracker": [1, 2])") +
                             line(0.3, R"("side": "right", "glove": {"wrist_pitch": "x", "hand": []})") +
                             line(0.4, R"("side": "right", "glove": 1)") + line(0.5) +
                             "{\"t\": 0.6, \"side\": \"right\", \"tracker\": " + std::string(100, '[') + "}\n",
                         errors);
  EXPECT_EQ(s.events.size(), 1u) << "the one good line";
  ASSERT_EQ(errors.size(), 6u);
  EXPECT_EQ(errors[0], "line 1: \"side\" must be \"right\" or \"left\"");
  EXPECT_EQ(errors[1], "line 2: \"frame\" must be \"shoulder\" or \"world\"");
  EXPECT_EQ(errors[2], "line 3: \"tracker\" must be an object {\"p\": [...], \"R\" or \"quat\": ...}");
  EXPECT_EQ(errors[3], "line 4: \"glove.wrist_pitch\" must be a number");
  EXPECT_EQ(errors[4], "line 5: \"glove\" must be an object {\"wrist_pitch\": ..., \"hand\": [...]}");
  EXPECT_EQ(errors[5], "line 7: nested deeper than 16 levels");
}

// --- BVH ---------------------------------------------------------------------------------

Bvh bvh(const std::string& text) {
  std::stringstream ss(text);
  return read_bvh(ss, "x.bvh", text.size());
}

std::string bvh_error(const std::string& text) {
  try {
    bvh(text);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

const std::string kHead = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\n";

TEST(BvhReader, StructureErrorsNameTheirLineInsteadOfCrashing) {
  EXPECT_EQ(bvh_error("HIERARCHY\nOFFSET 0 0 0\nROOT Hips\n{\n}\nMOTION\n"), "x.bvh:2: OFFSET outside a joint");
  EXPECT_EQ(bvh_error("HIERARCHY\nCHANNELS 3 Xrotation Yrotation Zrotation\n"), "x.bvh:2: CHANNELS outside a joint");
  EXPECT_EQ(bvh_error("HIERARCHY\nROOT Hips\n{\nCHANNELS -3\n}\n"), "x.bvh:4: CHANNELS -3: a joint has 0 to 6 channels");
  EXPECT_EQ(bvh_error("HIERARCHY\nROOT Hips\n{\nCHANNELS 3 Xrotation Yrotation Zrotation\nCHANNELS 1 Xrotation\n}\n"),
            "x.bvh:5: a second CHANNELS line for joint \"Hips\"");
  EXPECT_EQ(bvh_error("HIERARCHY\nROOT Hips\n{\nCHANNELS 1 Wrotation\n}\n"), "x.bvh:4: unknown channel \"Wrotation\"");
  EXPECT_EQ(bvh_error("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 zero\n}\n"), "x.bvh:4: expected a number (OFFSET), got \"zero\"");
  EXPECT_EQ(bvh_error("HIERARCHY\nROOT Hips\n{\n}\n}\nMOTION\n"), "x.bvh:5: unbalanced }");
  EXPECT_EQ(bvh_error("HIERARCHY\nROOT Hips\n{\nJOINT A\n{\n}\nMOTION\n"),
            "x.bvh:7: MOTION before the hierarchy's braces are closed");
  EXPECT_EQ(bvh_error("HIERARCHY\nJOINT A\n{\n}\n"), "x.bvh:2: JOINT outside the ROOT");
  EXPECT_EQ(bvh_error("HIERARCHY\nROOT A\n{\n"), "x.bvh:4: unexpected end of file (no MOTION)");
  EXPECT_EQ(bvh_error("HIERARCHY\nROOT A\n{\n}\nMOTION\nFrames: 1\n"), "x.bvh:5: no joint has CHANNELS: the file has no motion");
}

TEST(BvhReader, FrameCountsAreBoundedByTheFileBeforeAnythingIsAllocated) {
  // a 90-byte file once grew to 1.6 GB: a billion frames cannot be in it
  const std::string tiny = kHead + "Frames: 1000000000\nFrame Time: 0.1\n1 2 3\n";
  EXPECT_EQ(bvh_error(tiny), "x.bvh:8: Frames: 1000000000 x 3 channels cannot be in a file of " + std::to_string(tiny.size()) +
                                 " bytes (or exceeds the limit of 10000000 frames)");
  EXPECT_EQ(bvh_error(kHead + "Frames: 0\nFrame Time: 0.1\n"), "x.bvh:8: Frames: 0: a clip needs at least one frame");
  EXPECT_EQ(bvh_error(kHead + "Frames: -5\nFrame Time: 0.1\n"), "x.bvh:8: Frames: -5: a clip needs at least one frame");
  EXPECT_EQ(bvh_error(kHead + "Frames: 2\nFrame Time: 0.1\n1 2 3\n"),
            "x.bvh:11: the file ends after 1 of the 2 frames that Frames: says");
  EXPECT_EQ(bvh_error(kHead + "Frames: 1\nFrame Time: 0.1\n1 2 3\n4 5 6\n"), "x.bvh:11: more frame lines than Frames: 1 says");
}

TEST(BvhReader, EveryFrameLineCarriesExactlyTheHierarchysChannelsAllFinite) {
  // a joint without CHANNELS, or one too many, would shift every value after it
  EXPECT_EQ(bvh_error(kHead + "Frames: 2\nFrame Time: 0.1\n1 2 3\n1 2\n"),
            "x.bvh:11: frame 1 has 2 values; the hierarchy has 3 channels");
  EXPECT_EQ(bvh_error(kHead + "Frames: 1\nFrame Time: 0.1\n1 2 3 4\n"),
            "x.bvh:10: frame 0 has more than the hierarchy's 3 channel values");
  EXPECT_EQ(bvh_error(kHead + "Frames: 1\nFrame Time: 0.1\n1 nan 3\n"),
            "x.bvh:10: not a finite number (a channel value): \"nan\"");
  EXPECT_EQ(bvh_error(kHead + "Frames: 1\nFrame Time: 0.1\n1 inf 3\n"),
            "x.bvh:10: not a finite number (a channel value): \"inf\"");
  EXPECT_EQ(bvh_error(kHead + "Frames: 1\nFrame Time: 0.1\n1 2 3x\n"),
            "x.bvh:10: expected a number (a channel value), got \"3x\"");
  EXPECT_EQ(bvh_error(kHead + "Frames: 1\nFrame Time: nan\n1 2 3\n"), "x.bvh:9: not a finite number (Frame Time): \"nan\"");
  EXPECT_EQ(bvh_error(kHead + "Frames: 1\nFrame Time: 0\n1 2 3\n"), "x.bvh:9: Frame Time must be in (0, 10] s");
  const Bvh b = bvh(kHead + "Frames: 2\r\nFrame Time: 0.5\r\n\r\n1 2 3\r\n4 5 6\r\n\r\n");
  ASSERT_EQ(b.frames.size(), 2u) << "CR LF line ends and blank lines are fine";
  EXPECT_EQ(b.frames[1][2], 6.0);
}

TEST(BvhReader, ZeroLengthArmBonesAreRefusedByTheImport) {
  // a chest with two arms whose joints all sit at the shoulder: the bones have no length
  std::string t =
      "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\nJOINT Spine1\n{\nOFFSET 0 10 0\nCHANNELS "
      "0\n";
  for (const char* side : {"Right", "Left"}) {
    t += std::string("JOINT ") + side + "Arm\n{\nOFFSET " + (side[0] == 'R' ? "-3" : "3") + " 0 0\nCHANNELS 0\n";
    t += std::string("JOINT ") + side + "ForeArm\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
    t += std::string("JOINT ") + side + "Hand\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\n}\n}\n";
  }
  t += "}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";
  const Bvh b = bvh(t);
  try {
    import_bvh(b, {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "the BVH bone from \"RightArm\" (upper arm) to \"RightForeArm\" (forearm) has no length at "
              "frame 0: not an arm (check the bone names)");
  }
  // a flat hierarchy: the hand has no forearm above it
  std::string flat = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n";
  for (const char* j : {"RightHand", "LeftHand"}) flat += std::string("JOINT ") + j + "\n{\nOFFSET 0 1 0\nCHANNELS 0\n}\n";
  flat += "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n";
  EXPECT_THROW(import_bvh(bvh(flat), {}), std::runtime_error);
}

TEST(SessionReader, TorsoSamplesCarryMeasuredShouldersThroughAWriteAndARead) {
  OperatorEvent e;
  e.type = OperatorEvent::Type::kTorso;
  e.t = 0.5;
  e.torso.p = Eigen::Vector3d(0.1, 0.2, 1.3);
  e.has_shoulders = true;
  e.shoulders_C = {Eigen::Vector3d(0.01, -0.18, 0.02), Eigen::Vector3d(-0.01, 0.19, 0.03)};
  std::istringstream in(event_line(e) + "\n");
  std::vector<std::string> errors;
  const Session s = read_session(in, &errors);
  ASSERT_TRUE(errors.empty()) << errors.front();
  ASSERT_EQ(s.events.size(), 1u);
  ASSERT_TRUE(s.events[0].has_shoulders);
  for (int k = 0; k < 2; ++k) EXPECT_LE((s.events[0].shoulders_C[k] - e.shoulders_C[k]).norm(), 1e-12);
  OperatorEvent plain = e;  // without them, none
  plain.has_shoulders = false;
  std::istringstream in2(event_line(plain) + "\n");
  EXPECT_FALSE(read_session(in2, &errors).events.at(0).has_shoulders);
  // a shoulder 5 m from the chest, or a NaN, is refused with its line
  std::istringstream bad(
      "{\"t\": 0, \"torso\": {\"p\": [0, 0, 1], \"R\": [[1,0,0],[0,1,0],[0,0,1]], "
      "\"shoulders_C\": {\"right\": [0, -5, 0], \"left\": [0, 0.2, 0]}}}\n"
      "{\"t\": 0.1, \"torso\": {\"p\": [0, 0, 1], \"R\": [[1,0,0],[0,1,0],[0,0,1]], "
      "\"shoulders_C\": {\"right\": [0, -0.2, 0]}}}\n");
  errors.clear();
  EXPECT_TRUE(read_session(bad, &errors).events.empty());
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_NE(errors[0].find("over 1 m"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("left"), std::string::npos) << errors[1];
  // a torso reference that is no rotation is refused, not kept to spoil every later sample
  std::istringstream skew(
      "{\"t\": 0, \"torso\": {\"p\": [0, 0, 1], \"R\": [[2,0,0],[0,1,0],[0,0,1]]}}\n"
      "{\"t\": 0.1, \"torso\": {\"p\": [0, 0, 1], \"quat\": [2, 0, 0, 0]}}\n");
  errors.clear();
  EXPECT_TRUE(read_session(skew, &errors).events.empty());
  EXPECT_EQ(errors.size(), 2u);
}

// --- operator calibrations and glove configurations ---------------------------------------

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

json operator_json() {
  op::OperatorModel m;
  m.arms[1].p_CS.y() = 0.2;
  return to_json(m);
}

std::string operator_error(const json& j) {
  const std::string path = write_temp("ulna_operator.json", j.dump());
  try {
    read_operator(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(OperatorReader, ImplausibleCalibrationsAreRefusedNamingTheValue) {
  EXPECT_EQ(operator_error(operator_json()), "no error");
  const std::string p = testing::TempDir() + "ulna_operator.json: operator calibration: ";
  json j = operator_json();
  j["right"]["upper_arm"] = 0;
  EXPECT_EQ(operator_error(j), p + "right.upper_arm = 0 m is not a human upper arm (0.05 to 1 m)");
  j = operator_json();
  j["left"]["upper_arm"] = "long";
  EXPECT_EQ(operator_error(j), p + "\"left.upper_arm\" must be a finite number [m]");
  j = operator_json();
  j["left"]["elbow_in_tracker"] = {0, 0, 30};
  EXPECT_EQ(operator_error(j), p + "left.elbow_in_tracker (length) = 30 m is not a human forearm (0.05 to 1 m)");
  j = operator_json();
  j["right"]["forearm_axis"] = {0, 0, 0};
  EXPECT_EQ(operator_error(j), p + "\"right.forearm_axis\" is the zero vector");
  j = operator_json();
  j["right"]["shoulder"] = {0, "a", 0};
  EXPECT_EQ(operator_error(j), p + "\"right.shoulder\" must be 3 finite numbers");
  j = operator_json();
  j.erase("left");
  EXPECT_EQ(operator_error(j), p + "\"left\" is missing (the arm's calibration)");
  EXPECT_EQ(operator_error(json::array()), p + "expected a JSON object");
}

TEST(GloveConfigReader, WrongTypesAndSizesGiveMessagesNamingTheFile) {
  auto error = [](const std::string& text) {
    const std::string path = write_temp("ulna_glove.json", text);
    try {
      read_glove_config(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string p = testing::TempDir() + "ulna_glove.json: ";
  EXPECT_EQ(error(R"({"layout": "cyberglove-22"})"), "no error");
  EXPECT_EQ(error(R"({"layout": "cyberglove-22", "gain": [1, 2]})"),
            p + "glove configuration: \"gain\" must have one value per sensor (22)");
  EXPECT_EQ(error(R"({"layout": 5})").rfind(p + "glove configuration: unexpected value: ", 0), 0u);
  EXPECT_EQ(error(R"({"sensors": []})"), p + "glove configuration: \"sensors\" must name 1 to 256 sensors");
  EXPECT_EQ(error(R"({"sensors": ["a"], "gain": [null]})"), p + "glove configuration: \"gain\"[0] is not a number");
}

// --- run reports ---------------------------------------------------------------------------

json small_report() {
  return json::parse(R"({
    "scenario": "s", "mode": "headless", "gains": "scheduled", "avoidance_enabled": true,
    "self_contacts": 0, "safe_stops": 0, "nan_commands": 0,
    "input": {"samples": 100, "invalid": 0, "outside_workspace": 0, "jumps": 0, "frozen": 0, "glove_rejected": 0,
              "glove_dropouts": 0},
    "tracking": {"joint_rms_rad": 0.01, "joint_rms_free_rad": 0.01, "wrist_pos_rms_m": 0.01},
    "avoidance": {"stops": 2},
    "series": {"t": [0, 1, 2, 3], "scale_right": [1, 0.5, 1, 1], "scale_left": [1, 1, 1, 1]}})");
}

/// The report as `ulna report` reads it (run_report.hpp).
teleop::RunReport typed(const json& j) { return teleop::run_report_from_json(j); }

TEST(ReportReader, AComparisonWithSomethingThatIsNotARunReportFails) {
  const auto compare_reports = [](const json& a, const json& b) { return teleop::compare_reports(typed(a), typed(b)); };
  const json r = small_report();
  auto failed = [](const std::vector<teleop::ReportCheck>& checks) {
    long n = 0;
    for (const auto& c : checks) n += c.ok ? 0 : 1;
    return n;
  };
  EXPECT_EQ(failed(compare_reports(r, r)), 0);
  const auto vs_empty = compare_reports(r, json::object());
  EXPECT_EQ(failed(vs_empty), static_cast<long>(vs_empty.size()));
  EXPECT_GE(vs_empty.size(), 14u) << "every required key is a failed check";
  EXPECT_EQ(vs_empty[0].note, "missing in the run");
  const auto empty_ref = compare_reports(json::object(), r);
  EXPECT_GE(failed(empty_ref), 14) << "an empty reference checks nothing: it fails too";
  EXPECT_EQ(empty_ref[0].note, "missing in the reference");
}

TEST(ReportReader, SeriesOfDifferentLengthsAreNeverReadPastTheirEnd) {
  json r = small_report();
  r["series"]["scale_right"] = {1, 0.5};  // shorter than t
  const auto episodes = teleop::avoidance_episodes(typed(r));
  ASSERT_EQ(episodes.size(), 1u);
  EXPECT_EQ(episodes[0], std::make_pair(0.0, 1.0)) << "the episode ends where the shorter series does";
  EXPECT_NO_THROW(teleop::report_html(typed(r)));
  r["series"].erase("t");
  EXPECT_TRUE(teleop::avoidance_episodes(typed(r)).empty());
  EXPECT_NO_THROW(teleop::report_html(typed(r)));
  r["series"]["t"] = "not an array";
  EXPECT_THROW(typed(r), std::invalid_argument) << "a field of the wrong type is refused as it is read";
  // not run reports: an error, never a page of nothing
  EXPECT_THROW(teleop::report_html(typed(json::object())), std::invalid_argument);
  EXPECT_THROW(typed(json::array({1, 2})), std::invalid_argument);
}

TEST(ReportReader, EveryStringIsEscapedInTheHtml) {
  json r = small_report();
  r["mode"] = "<script>alert(1)</script>";
  r["gains"] = "<img src=x onerror=alert(2)>";
  r["scenario"] = "a'b\"c";
  r["xr"]["<b>key</b>"] = "</td><script>";  // a section: shown as it is
  const std::string html = teleop::report_html(typed(r));
  // the only scripts are the report's own (the plots' numbers, uPlot, the plots), none of the report's strings
  std::size_t scripts = 0;
  for (auto at = html.find("<script"); at != std::string::npos; at = html.find("<script", at + 1)) ++scripts;
#ifdef ULNA_HAVE_UPLOT
  EXPECT_EQ(scripts, 3u);
#else
  EXPECT_EQ(scripts, 0u);
#endif
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  EXPECT_EQ(html.find("</td><script>"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(html.find("a&#39;b&quot;c"), std::string::npos);
}

}  // namespace
}  // namespace ulna::io
