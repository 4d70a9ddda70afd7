#include "programs/geometry_node.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "nodes/geometry_answer.hpp"
#include "programs/node_common.hpp"
#include "sim/robot_context.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ulna::programs {
namespace {

using nlohmann::json;
using Clock = NodeClock;

struct GeometryNodeCounts {
  std::uint64_t answered = 0, malformed = 0, interference = 0, skipped = 0, prev_seq = 0, stalls = 0;
  double max_gap_s = 0.0, max_query_s = 0.0;
};

void fill_result(msg::GeometryResult& r, const msg::RobotState& st, const nodes::GeometryAnswer& a) {
  r.seq(st.seq());
  r.t_s(st.t_s());
  r.mass_kg(a.mass_kg);
  r.com_m({a.com_m.x(), a.com_m.y(), a.com_m.z()});
  r.arm_inertia().assign(a.arm_inertia.begin(), a.arm_inertia.end());
  r.min_distance_m(a.min_distance_m);
  r.interference(a.interference);
}

}  // namespace

// The geometric simulator as a node: for every robot state it poses the geometric model,
// checks interference between the arms and hands and computes both arms' mass properties,
// and publishes one GeometryResult (nodes::answer_state) carrying the state's sequence number.
int run_geometry_node(const GeometryNodeOptions& o) {
  const sim::RobotContext ctx = sim::load_robot(o.model);
  geometry::GeometryData data = geometry::make_data(ctx.geometry);
  std::vector<double> config = ctx.config0;  // robot joints overwritten per state
  const int domain = node_domain(o.domain);
  dds::Participant p(domain, "geometry");
  dds::Reader<msg::RobotStatePubSubType> states(p, dds::kTopicState, dds::stream_reader_qos(0.1, 1.0));
  dds::Writer<msg::GeometryResultPubSubType> out(p, dds::kTopicGeometry, dds::stream_writer_qos(0.1, 1.0));
  install_stop_handlers();
  std::fprintf(stderr, "ulna node geometry: domain %d, %zu geoms, %zu pairs, interference below %.3f m%s\n", domain,
               ctx.geometry.geoms.size(), ctx.geometry.pairs.size(), o.stop, o.duration > 0 ? "" : " (Ctrl-C stops)");
  msg::RobotState st;
  msg::GeometryResult r;
  GeometryNodeCounts c;
  auto t_prev_in = Clock::now();
  const auto t0 = Clock::now();
  while (!g_node_stop && (o.duration <= 0 || Clock::now() - t0 < std::chrono::duration<double>(o.duration))) {
    if (!states.wait(0.05) || !states.take_latest(st)) continue;
    const auto t_in = Clock::now();
    if (c.answered > 0) c.max_gap_s = std::max(c.max_gap_s, std::chrono::duration<double>(t_in - t_prev_in).count());
    if (c.answered > 0 && t_in - t_prev_in > std::chrono::milliseconds(10))
      ++c.stalls;  // stalls: over twice the control node's 5-cycle watchdog
    if (c.answered > 0 && st.seq() > c.prev_seq + 1) c.skipped += st.seq() - c.prev_seq - 1;
    t_prev_in = t_in;
    c.prev_seq = st.seq();
    if (st.q().size() != ctx.robot_to_config.size()) {
      ++c.malformed;
      continue;
    }
    fill_result(r, st, nodes::answer_state(ctx.geometry, data, ctx.robot_to_config, config, st.q(), o.stop));
    if (r.interference()) ++c.interference;
    out.write(r);
    ++c.answered;
    c.max_query_s = std::max(c.max_query_s, std::chrono::duration<double>(Clock::now() - t_in).count());
  }
  json report{{"node", "geometry"},
              {"answered", c.answered},
              {"malformed", c.malformed},
              {"interference", c.interference},
              {"states_skipped", c.skipped},
              {"gaps_over_10ms", c.stalls},
              {"max_gap_ms", 1e3 * c.max_gap_s},
              {"max_answer_us", 1e6 * c.max_query_s}};
  mark_node_end(report, false, g_node_stop != 0);
  std::cout << report.dump() << std::endl;
  std::fprintf(stderr, "ulna node geometry: answered %llu states (%llu with interference), %llu malformed\n",
               static_cast<unsigned long long>(c.answered), static_cast<unsigned long long>(c.interference),
               static_cast<unsigned long long>(c.malformed));
  return 0;
}

}  // namespace ulna::programs
