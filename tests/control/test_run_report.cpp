// The run report's one serialiser (src/teleop/run_report.hpp): what a run writes reads back to
// the same file, field by field; what a report lacks stays empty; a field of the wrong type is
// an error naming it; what the struct does not name is kept as a section.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <limits>
#include <utility>

#include "teleop/report_compare.hpp"
#include "teleop/run_report.hpp"
#include "teleop/teleop.hpp"
#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;

RunReport run_short(const std::string& scenario, double duration, double interlock_at = -1.0) {
  RunOptions o;
  o.model = std::string(ULNA_MODEL_DIR) + "/scene.xml";
  o.scenario = scenario;
  o.duration = duration;
  o.interlock_at = interlock_at;
  return run(o);
}

TEST(RunReport, WhatARunWritesReadsBackToTheSameFile) {
  // a grasp (objects), an interlock (its stops), a glitch (rejected input): every part written
  for (const auto& [scenario, interlock] : {std::pair{"grasp", -1.0}, std::pair{"wave", 1.0}, std::pair{"glitch", -1.0}}) {
    const RunReport r = run_short(scenario, 2.0, interlock);
    const std::string file = to_json(r).dump(2);
    const RunReport back = run_report_from_json(json::parse(file), scenario);
    EXPECT_EQ(to_json(back).dump(2), file) << scenario;
    EXPECT_EQ(report_numbers(back), report_numbers(r)) << scenario;
    EXPECT_TRUE(back.sections.empty()) << scenario << ": every part of a simulated run is a field";
  }
}

TEST(RunReport, EveryFieldOfARunIsWritten) {
  const RunReport r = run_short("grasp", 1.0);
  const json j = to_json(r);
  std::size_t fields = 0;
  RunReport::fields(r, [&](const char* name, const auto& f) {
    const bool written = f.has_value();
    const bool optional = std::string(name) == "deadline_misses" || std::string(name) == "loop_priority" ||
                          std::string(name) == "signal" || std::string(name) == "error" || std::string(name) == "neck" ||
                          std::string(name) == "interlock_stops";
    if (!optional) {
      EXPECT_TRUE(written) << name << ": a headless run of ulna's robot has it";
    }
    EXPECT_EQ(j.contains(name), written) << name;
    fields += written ? 1 : 0;
  });
  EXPECT_EQ(fields, j.size()) << "the file holds the fields and nothing else";
  EXPECT_EQ(*r.ended, "input_done");
  EXPECT_EQ(r.objects->size(), 2u) << "the cube and the cylinder";
}

TEST(RunReport, WhatAReportLacksStaysEmpty) {
  const RunReport r = run_report_from_json(json{{"duration_s", 1.5}, {"input", {{"samples", 10}}}});
  EXPECT_EQ(r.duration_s, 1.5);
  ASSERT_TRUE(r.input.has_value());
  EXPECT_EQ(r.input->samples, 10);
  EXPECT_FALSE(r.input->rejected.has_value()) << "absent, not a zero that looks measured";
  EXPECT_FALSE(r.cycles.has_value());
  EXPECT_FALSE(r.tracking.has_value());
  EXPECT_EQ(to_json(r), (json{{"duration_s", 1.5}, {"input", {{"samples", 10}}}})) << "and is not written back";
}

TEST(RunReport, NullIsPresentAndEmpty) {
  // a robot that does not measure its contacts, a category with no pair in range, an interrupt
  // with no signal's name: null in the file, an empty Nullable in the struct, null again
  const json j{{"self_contacts", nullptr},
               {"min_distance", {{"arm_arm", nullptr}, {"body", 0.25}}},
               {"signal", nullptr},
               {"ended", "interrupted"}};
  const RunReport r = run_report_from_json(j);
  ASSERT_TRUE(r.self_contacts.has_value());
  EXPECT_FALSE(r.self_contacts->has_value());
  ASSERT_TRUE(r.min_distance->arm_arm.has_value());
  EXPECT_FALSE(r.min_distance->arm_arm->has_value());
  EXPECT_FALSE(r.min_distance->arm_hand.has_value()) << "absent";
  EXPECT_EQ(**r.min_distance->body, 0.25);
  EXPECT_EQ(to_json(r), j);
  EXPECT_EQ(report_numbers(r), (std::map<std::string, double>{{"min_distance.body", 0.25}})) << "a null is not a number";
}

TEST(RunReport, AFieldOfTheWrongTypeIsAnErrorNamingIt) {
  const auto message = [](const json& j) {
    try {
      (void)run_report_from_json(j, "r.json");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message(json{{"input", {{"samples", "ten"}}}}), "r.json: the field input.samples: an integer expected, got string");
  EXPECT_EQ(message(json{{"input", {{"samples", 2.5}}}}), "r.json: the field input.samples: an integer expected, got number");
  EXPECT_EQ(message(json{{"tracking", 3}}), "r.json: the field tracking: an object expected, got number");
  EXPECT_EQ(message(json{{"avoidance_enabled", 1}}), "r.json: the field avoidance_enabled: true or false expected, got number");
  EXPECT_EQ(message(json{{"series", {{"t", {0.0, "x"}}}}}), "r.json: the field series.t[1]: a number expected, got string");
  EXPECT_EQ(message(json{{"neck", {{"t_target_actual", {{0.1, {1.0}}}}}}}),
            "r.json: the field neck.t_target_actual[0]: an array of its parts expected, got array");
  EXPECT_EQ(message(json::array({1, 2})), "r.json: not a run report: a JSON array, expected an object");
  EXPECT_EQ(message(json{{"cycles", 18446744073709551615u}}), "r.json: the field cycles: an integer expected, got number");
  EXPECT_EQ(message(json{{"cycles", 7.0}}), "accepted") << "a count an older writer wrote as 7.0";
}

TEST(RunReport, WhatTheStructDoesNotNameIsKeptAsASection) {
  const json j{{"duration_s", 1.0}, {"xr", {{"frames", 12}, {"hands", nullptr}}}, {"release", "done"}};
  RunReport r = run_report_from_json(j);
  EXPECT_EQ(r.sections.size(), 2u);
  EXPECT_EQ(r.section("xr")["frames"], 12);
  EXPECT_EQ(r.section("release"), "done");
  EXPECT_TRUE(r.section("episode").is_null()) << "a section it does not have";
  EXPECT_EQ(r.sections.size(), 2u) << "reading one makes none";
  r.add_section("episode")["path"] = "e.hdf5";
  EXPECT_EQ(r.sections.size(), 3u) << "writing one makes it";
  r.sections.erase("episode");
  EXPECT_EQ(to_json(r), j);
}

TEST(RunReport, ANonFiniteNumberIsNullAndReadsBackAsNaN) {
  // a law with no stiffness has no damping ratio (0/0): null in the file, NaN when read, null again
  RunReport r;
  r.law = LawReport{0.0, std::nan("")};
  r.thresholds = ThresholdsReport{std::numeric_limits<double>::infinity(), 0.05};
  const json j = to_json(r);
  EXPECT_TRUE(j["law"]["damping_ratio"].is_null());
  EXPECT_TRUE(j["thresholds"]["d_stop"].is_null());
  const RunReport back = run_report_from_json(json::parse(j.dump()));
  EXPECT_TRUE(std::isnan(*back.law->damping_ratio));
  EXPECT_EQ(to_json(back), j);
  EXPECT_EQ(report_numbers(back), (std::map<std::string, double>{{"law.bandwidth_hz", 0.0}, {"thresholds.d_slow", 0.05}}))
      << "a null is no number to compare";
}

TEST(RunReport, TheDistancesAreTheGeometrysCategoriesInItsOrder) {
  std::vector<std::string> names;
  DistanceReport d;
  DistanceReport::fields(d, [&](const char* name, auto&) { names.emplace_back(name); });
  ASSERT_EQ(names.size(), static_cast<std::size_t>(geometry::kCategories));
  for (int c = 0; c < geometry::kCategories; ++c) {
    EXPECT_EQ(names[static_cast<std::size_t>(c)], geometry::to_string(static_cast<geometry::Category>(c))) << c;
  }
}

TEST(RunReport, ComparedFieldByField) {
  const RunReport a = run_short("reach", 1.0);
  EXPECT_TRUE([&] {
    for (const ReportCheck& c : compare_reports(a, a)) {
      if (!c.ok) return false;
    }
    return true;
  }()) << "a report reproduces itself";
  RunReport b = a;
  b.input->jumps = *a.input->jumps + 1;
  b.tracking->joint_rms_rad.reset();
  bool jumps = false, rms = false;
  for (const ReportCheck& c : compare_reports(a, b)) {
    if (c.key == "input.jumps") jumps = !c.ok && c.value == c.reference + 1;
    if (c.key == "tracking.joint_rms_rad") rms = !c.ok && c.note == "missing in the run" && std::isnan(c.value);
  }
  EXPECT_TRUE(jumps) << "one jump more is a failed check";
  EXPECT_TRUE(rms) << "a required field missing is a failed check";
}

}  // namespace
}  // namespace ulna::teleop
