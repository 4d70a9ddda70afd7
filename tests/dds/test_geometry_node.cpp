// The geometric simulator as a separate process (`ulna node geometry`): for robot states it
// receives it publishes the same mass properties and interference distance as the
// in-process geometric simulator computes for those configurations.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "dds/endpoint.hpp"
#include "dds/wait_for.hpp"
#include "dds/topics.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna/robot_poses.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/sim_robot.hpp"
#include "nodes/geometry_answer.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ud = ulna::dds;
namespace geo = ulna::geometry;
using namespace std::chrono_literals;
using ulna::test::wait_for;

TEST(GeometryNode, AnswersRobotStatesLikeTheInProcessSimulator) {
  const int domain = 190 + static_cast<int>(::getpid() % 40);
  const std::string cmdline =
      std::string(ULNA_CLI) + " node geometry --duration 6 --domain " + std::to_string(domain) + " 2>/dev/null";
  FILE* node = ::popen(cmdline.c_str(), "r");
  ASSERT_NE(node, nullptr);

  // the in-process reference
  const ulna::sim::SimRobot robot;
  const geo::GeometryModel model = ulna::sim::geometry_model_from_mujoco(robot.model());
  const std::vector<int> robot_to_config = model.config_indices(robot.info().joints);
  geo::GeometryData data = geo::make_data(model);
  const std::size_t n = robot.info().joints.size();

  {
    ud::Participant p(domain, "robot");
    ud::Writer<ulna::msg::RobotStatePubSubType> w(p, ud::kTopicState, ud::stream_writer_qos(0.1, 1.0));
    ud::Reader<ulna::msg::GeometryResultPubSubType> r(p, ud::kTopicGeometry, ud::stream_reader_qos(0.1, 1.0));
    ASSERT_TRUE(wait_for([&] { return w.matched() == 1 && r.matched_writers() == 1; }, 20000ms))
        << "the geometry node did not come up";
    std::this_thread::sleep_for(100ms);

    std::mt19937_64 rng(99);
    const std::vector<double> ready = ulna::named_pose(robot.info(), "ready");
    int compared = 0, with_interference = 0;
    std::vector<double> rtt_us;  // state sent -> result received, for information (not asserted)
    for (std::uint64_t seq = 1; seq <= 40; ++seq) {
      // ready pose plus a random excursion within the limits; every fourth one arms crossed hard
      std::vector<double> q = ready;
      for (std::size_t i = 0; i < n; ++i) {
        const auto& j = robot.info().joints[i];
        std::uniform_real_distribution<double> u(j.lower, j.upper);
        const double a = (seq % 4 == 0) ? 1.0 : 0.3;
        q[i] = (1 - a) * ready[i] + a * u(rng);
      }
      ulna::msg::RobotState s;
      s.seq(seq);
      s.t_s(0.01 * seq);
      s.q().assign(q.begin(), q.end());
      s.qd().assign(n, 0.0);
      const auto sent = std::chrono::steady_clock::now();
      w.write(s);
      ulna::msg::GeometryResult g;
      const auto until = std::chrono::steady_clock::now() + 2s;
      bool got = false;
      while (!got && std::chrono::steady_clock::now() < until) {
        r.wait(0.05);
        got = r.take_latest(g) && g.seq() == seq;
      }
      ASSERT_TRUE(got) << "no answer to state " << seq;
      rtt_us.push_back(1e-3 * std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - sent).count());

      // the answer of the geometric simulator in this process: what the node must have sent
      std::vector<double> config = ulna::sim::default_configuration(robot.model());
      const ulna::nodes::GeometryAnswer a = ulna::nodes::answer_state(model, data, robot_to_config, config, q, 0.0);
      EXPECT_DOUBLE_EQ(g.mass_kg(), a.mass_kg);
      EXPECT_DOUBLE_EQ(g.min_distance_m(), a.min_distance_m) << "state " << seq;
      EXPECT_EQ(g.interference(), a.interference);  // the node's default --stop-distance: touching
      ASSERT_EQ(g.arm_inertia().size(), a.arm_inertia.size());
      for (std::size_t k = 0; k < a.arm_inertia.size(); ++k) EXPECT_DOUBLE_EQ(g.arm_inertia()[k], a.arm_inertia[k]);
      ++compared;
      with_interference += g.interference() ? 1 : 0;
    }
    EXPECT_EQ(compared, 40);
    std::sort(rtt_us.begin(), rtt_us.end());
    std::printf("geometry node round trip (state -> result, incl. the query): median %.0f us, max %.0f us\n",
                rtt_us[rtt_us.size() / 2], rtt_us.back());
    EXPECT_GT(with_interference, 0) << "the test should include configurations closer than the margin";
    EXPECT_LT(with_interference, 40) << "and configurations clear of it";
  }
  std::string text(4096, '\0');
  text.resize(std::fread(text.data(), 1, text.size(), node));
  ::pclose(node);
  const auto report = nlohmann::json::parse(text, nullptr, false);
  ASSERT_FALSE(report.is_discarded()) << text;
  EXPECT_GE(report["answered"].get<int>(), 40);
  EXPECT_EQ(report["malformed"], 0);
}
