// Parts of the control cycle: the latest-value slot, the One Euro filter, scenarios, session files.
#include <gtest/gtest.h>

#include <random>
#include <sstream>
#include <thread>

#include "io/session_json.hpp"
#include "ulna/control/one_euro.hpp"
#include "ulna/operator_input.hpp"
#include "ulna/scenarios.hpp"

namespace ulna {
namespace {

TEST(LatestValue, ReadsNothingBeforeTheFirstWriteThenTheLatest) {
  LatestValue<TrackerSample> slot;
  TrackerSample s;
  std::uint64_t v1 = 0, v2 = 0;
  EXPECT_FALSE(slot.read(s, v1));
  TrackerSample a;
  a.t = 1.0;
  slot.write(a);
  a.t = 2.0;
  slot.write(a);
  ASSERT_TRUE(slot.read(s, v1));
  EXPECT_EQ(s.t, 2.0);
  ASSERT_TRUE(slot.read(s, v2));
  EXPECT_EQ(v1, v2);  // no new write: same version
  slot.write(a);
  ASSERT_TRUE(slot.read(s, v2));
  EXPECT_NE(v1, v2);
}

TEST(LatestValue, AReaderNeverSeesATornValue) {
  // The writer keeps every field of the sample equal to its time stamp; a torn read would
  // mix two samples. 200 000 reads against a writer on another thread.
  LatestValue<TrackerSample> slot;
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (long k = 1; !stop.load(std::memory_order_relaxed); ++k) {
      TrackerSample s;
      s.t = static_cast<double>(k);
      s.X_ST.p = Eigen::Vector3d::Constant(s.t);
      s.X_ST.R = Eigen::Matrix3d::Constant(s.t);
      slot.write(s);
    }
  });
  long reads = 0, torn = 0;
  double last = 0;
  bool monotonic = true;
  while (reads < 200000) {
    TrackerSample s;
    std::uint64_t v;
    if (!slot.read(s, v)) continue;
    ++reads;
    if (s.X_ST.p.x() != s.t || s.X_ST.R(2, 2) != s.t || s.X_ST.p.z() != s.t) ++torn;
    if (s.t < last) monotonic = false;
    last = s.t;
  }
  stop = true;
  writer.join();
  EXPECT_GT(reads, 0);
  EXPECT_EQ(torn, 0);
  EXPECT_TRUE(monotonic);
}

TEST(OneEuro, SmoothsNoiseAtRestAndFollowsMotion) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 0.001);  // 1 mm
  control::OneEuro f;
  const control::OneEuroParams p{1.2, 4.0, 1.0};
  double raw2 = 0, filt2 = 0;
  for (int k = 0; k < 2000; ++k) {  // 20 s at 100 Hz, at rest
    const double z = noise(rng);
    const double y = f.filter(z, 0.01, p);
    if (k > 100) raw2 += z * z, filt2 += y * y;
  }
  EXPECT_LT(std::sqrt(filt2 / raw2), 0.5) << "the filter should at least halve the noise at rest";
  // a fast motion (1 m/s) is followed with a small lag
  f.reset();
  double worst = 0;
  for (int k = 0; k < 100; ++k) {
    const double x = 0.01 * k;  // 1 m/s
    const double y = f.filter(x, 0.01, p);
    if (k > 20) worst = std::max(worst, std::abs(y - x));
  }
  EXPECT_LT(worst, 0.02) << "lag at 1 m/s below 2 cm";
}

TEST(Scenarios, EveryScenarioIsDeterministicAndPhysical) {
  std::array<ArmParams, 2> arms;
  arms[1].side = Side::kLeft;
  for (const auto& name : scenario_names()) {
    const Session a = make_scenario(name, arms), b = make_scenario(name, arms);
    ASSERT_EQ(a.events.size(), b.events.size()) << name;
    ASSERT_GT(a.events.size(), 100u) << name;
    EXPECT_FALSE(scenario_description(name).empty());
    double last = -1;
    int trackers = 0;
    for (std::size_t i = 0; i < a.events.size(); ++i) {
      ASSERT_GE(a.events[i].t, last) << name;
      last = a.events[i].t;
      ASSERT_EQ(a.events[i].tracker.X_ST.p.x() == b.events[i].tracker.X_ST.p.x() || std::isnan(a.events[i].tracker.X_ST.p.x()),
                true);
      if (a.events[i].type == OperatorEvent::Type::kTracker) ++trackers;
    }
    EXPECT_GT(trackers, 2 * 100 * 4) << name << ": two trackers at 100 Hz for at least 4 s";
  }
  EXPECT_THROW(make_scenario("moonwalk", arms), std::invalid_argument);
}

TEST(Scenarios, NoiseHasTheRequestedSize) {
  std::array<ArmParams, 2> arms;
  arms[1].side = Side::kLeft;
  ScenarioOptions noisy;
  noisy.position_noise = 0.001;
  const Session clean = make_scenario("reach", arms), n = make_scenario("reach", arms, noisy);
  double sum2 = 0;
  long count = 0;
  for (std::size_t i = 0; i < clean.events.size(); ++i) {
    if (clean.events[i].type != OperatorEvent::Type::kTracker) continue;
    sum2 += (n.events[i].tracker.X_ST.p - clean.events[i].tracker.X_ST.p).squaredNorm();
    count += 3;
  }
  EXPECT_NEAR(std::sqrt(sum2 / count), 0.001, 0.0001);
}

TEST(SessionFiles, RoundTripKeepsEverySampleIncludingBrokenOnes) {
  std::array<ArmParams, 2> arms;
  arms[1].side = Side::kLeft;
  const Session s = make_scenario("glitch", arms);
  std::stringstream ss;
  io::write_session(ss, s);
  std::vector<std::string> errors;
  const Session r = io::read_session(ss, &errors);
  EXPECT_TRUE(errors.empty());
  ASSERT_EQ(r.events.size(), s.events.size());
  int nans = 0;
  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const auto& a = s.events[i];
    const auto& b = r.events[i];
    ASSERT_EQ(a.t, b.t);
    ASSERT_EQ(a.side, b.side);
    ASSERT_EQ(a.type, b.type);
    if (a.type == OperatorEvent::Type::kTracker) {
      for (int k = 0; k < 3; ++k) {
        if (std::isnan(a.tracker.X_ST.p[k])) {
          ++nans;
          ASSERT_TRUE(std::isnan(b.tracker.X_ST.p[k]));
        } else {
          ASSERT_DOUBLE_EQ(a.tracker.X_ST.p[k], b.tracker.X_ST.p[k]);
        }
      }
    } else {
      for (int k = 0; k < kHandJoints; ++k) {
        if (std::isnan(a.glove.hand[k])) {
          ++nans;
        } else {
          ASSERT_DOUBLE_EQ(a.glove.hand[k], b.glove.hand[k]);
        }
      }
    }
  }
  EXPECT_GE(nans, 2);  // the glitch scenario's NaN tracker and glove samples survive as null
}

TEST(SessionFiles, BadLinesAreReportedAndSkipped) {
  std::stringstream ss(
      "{\"t\": 0.0, \"side\": \"right\", \"tracker\": {\"p\": [0.2, 0, -0.3], \"quat\": [1, 0, 0, 0]}}\n"
      "garbage\n"
      "{\"t\": 0.1, \"side\": \"middle\", \"tracker\": {\"p\": [0, 0, 0], \"quat\": [1, 0, 0, 0]}}\n"
      "# a comment\n"
      "{\"t\": 0.2, \"side\": \"left\", \"glove\": {\"wrist_pitch\": 0.1, \"hand\": [0, 0]}}\n");
  std::vector<std::string> errors;
  const Session s = io::read_session(ss, &errors);
  EXPECT_EQ(s.events.size(), 1u);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[0].rfind("line 2: malformed JSON at column 1: ", 0), 0u) << errors[0];
  EXPECT_EQ(errors[1], "line 3: \"side\" must be \"right\" or \"left\"");
  EXPECT_EQ(errors[2], "line 5: \"hand\" must have 20 numbers");
  // raw glove values need a glove configuration, and the right number of sensors
  std::stringstream raw("{\"t\": 0.0, \"side\": \"right\", \"glove_raw\": [1, 2, 3]}\n");
  errors.clear();
  io::read_session(raw, &errors);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "line 1: raw glove values need a glove configuration (ulna run --glove FILE)");
  const hand::GloveMapper mapper(hand::builtin_layout("cyberglove-22"), hand::ulna_hand_map());
  std::stringstream raw2("{\"t\": 0.0, \"side\": \"right\", \"glove_raw\": [1, 2, 3]}\n");
  errors.clear();
  io::read_session(raw2, &errors, &mapper);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "line 1: \"glove_raw\" has 3 values; the cyberglove-22 has 22 sensors");
}

}  // namespace
}  // namespace ulna
