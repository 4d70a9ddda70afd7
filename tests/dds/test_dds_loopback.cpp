// Fast DDS in one process: two participants (as two nodes would be) on a private domain.
// Samples arrive intact through the generated types, the stream QoS keeps only the newest
// sample, and the reader's liveliness count drops when the writer's node goes away — the
// signal the control node's watchdogs use.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <random>
#include <thread>

#include <Eigen/Geometry>

#include "dds/convert.hpp"
#include "dds/wait_for.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ud = ulna::dds;
using namespace std::chrono_literals;
using ulna::test::wait_for;

namespace {

// ctest runs tests in parallel: each DDS test binary has its own domain range (loopback
// 100-139, bench 140-159, robot node 160-189, geometry node 190-229)
int test_domain() { return 100 + static_cast<int>(::getpid() % 40); }

}  // namespace

TEST(DdsLoopback, TrackerSamplesArriveIntact) {
  ud::Participant op(test_domain(), "operator"), ctl(test_domain(), "control");
  {
    ud::Writer<ulna::msg::TrackerSamplePubSubType> w(op, ud::kTopicTracker, ud::stream_writer_qos(0.1, 1.0));
    ud::Reader<ulna::msg::TrackerSamplePubSubType> r(ctl, ud::kTopicTracker, ud::stream_reader_qos(0.1, 1.0));
    ASSERT_TRUE(wait_for([&] { return w.matched() == 1 && r.matched_writers() == 1; })) << "no discovery on loopback";

    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (std::uint64_t i = 1; i <= 20; ++i) {
      ulna::TrackerSample s;
      s.t = 0.01 * static_cast<double>(i);
      s.X_ST.R = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
      s.X_ST.p = {u(rng), u(rng), u(rng)};
      auto m = ud::to_msg(s, 1, i, 1000 * static_cast<std::int64_t>(i));
      ASSERT_TRUE(w.write(m));
      ulna::msg::TrackerSample got;
      ASSERT_TRUE(wait_for([&] { return r.take_latest(got); })) << "sample " << i << " lost on loopback";
      EXPECT_EQ(got.seq(), i);
      EXPECT_EQ(got.side(), 1);
      EXPECT_EQ(got.stamp_ns(), 1000 * static_cast<std::int64_t>(i));
      const ulna::TrackerSample back = ud::from_msg(got);
      EXPECT_DOUBLE_EQ(back.t, s.t);
      EXPECT_LT((back.X_ST.R - s.X_ST.R).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((back.X_ST.p - s.X_ST.p).cwiseAbs().maxCoeff(), 1e-15);
    }
  }
}

TEST(DdsLoopback, StreamsKeepOnlyTheNewestSample) {
  ud::Participant op(test_domain(), "operator"), ctl(test_domain(), "control");
  ud::Writer<ulna::msg::GloveSamplePubSubType> w(op, ud::kTopicGlove, ud::stream_writer_qos(0.1, 1.0));
  ud::Reader<ulna::msg::GloveSamplePubSubType> r(ctl, ud::kTopicGlove, ud::stream_reader_qos(0.1, 1.0));
  // best effort: a sample is delivered only once both sides have matched each other
  ASSERT_TRUE(wait_for([&] { return w.matched() == 1 && r.matched_writers() == 1; }));
  ulna::GloveSample g;
  for (int i = 0; i < ulna::kHandJoints; ++i) g.hand[i] = 0.05 * i;
  for (std::uint64_t i = 1; i <= 50; ++i) {
    g.t = 0.001 * static_cast<double>(i);
    auto m = ud::to_msg(g, 0, i, 0);
    w.write(m);
  }
  ulna::msg::GloveSample got;
  ASSERT_TRUE(wait_for([&] { return r.take_latest(got); }));
  std::this_thread::sleep_for(50ms);
  r.take_latest(got);
  EXPECT_EQ(got.seq(), 50u);  // the newest; older ones were overwritten (keep-last-1)
  const ulna::GloveSample back = ud::from_msg(got);
  for (int i = 0; i < ulna::kHandJoints; ++i) EXPECT_DOUBLE_EQ(back.hand[i], g.hand[i]);
  EXPECT_LE(r.received(), 50u);
}

TEST(DdsLoopback, ALostWriterIsSeenByLivelinessAndDeadline) {
  ud::Participant ctl(test_domain(), "control");
  ud::Reader<ulna::msg::GeometryResultPubSubType> r(ctl, ud::kTopicGeometry, ud::stream_reader_qos(0.02, 0.2));
  auto geo = std::make_unique<ud::Participant>(test_domain(), "geometry");
  auto w = std::make_unique<ud::Writer<ulna::msg::GeometryResultPubSubType>>(*geo, ud::kTopicGeometry,
                                                                             ud::stream_writer_qos(0.02, 0.2));
  ASSERT_TRUE(wait_for([&] { return w->matched() == 1 && r.matched_writers() == 1; }));
  ulna::msg::GeometryResult m;
  m.mass_kg(42.0);
  for (std::uint64_t i = 1; i <= 10; ++i) {
    m.seq(i);
    w->write(m);
    std::this_thread::sleep_for(5ms);
  }
  ulna::msg::GeometryResult got;
  ASSERT_TRUE(wait_for([&] { return r.take_latest(got); }));
  EXPECT_DOUBLE_EQ(got.mass_kg(), 42.0);
  ASSERT_TRUE(wait_for([&] { return r.alive_writers() == 1; }));
  const std::uint64_t missed_before = r.deadlines_missed();
  // The geometry node stops publishing (hangs) without leaving: the 20 ms deadline fires.
  ASSERT_TRUE(wait_for([&] { return r.deadlines_missed() > missed_before; }, 2000ms));
  // The node goes away: the writer is no longer alive/matched.
  w.reset();
  geo.reset();
  EXPECT_TRUE(wait_for([&] { return r.alive_writers() == 0 && r.matched_writers() == 0; }));
}
