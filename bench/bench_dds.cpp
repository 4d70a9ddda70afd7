// Latency from a tracker sample to the joint command that answers it, across two processes
// on Fast DDS over loopback/shared memory (the transports a one-machine deployment uses).
// The child process plays the control node's transport edge: it takes the newest
// TrackerSample and publishes a signed JointCommand carrying the sample's stamp. The parent
// (operator side) measures the round trip and reports one-way = RTT/2 — the transport cost
// the distributed run adds to the in-process run. The controller's own compute is left out
// (bench cycle measures it).
//
// Usage: ulna_bench_dds [samples=2000]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "dds/command_auth.hpp"
#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ud = ulna::dds;

static std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

static int echo_node(int domain, const ud::CommandKey& key, int samples) {
  ud::Participant p(domain, "control");
  ud::Reader<ulna::msg::TrackerSamplePubSubType> in(p, ud::kTopicTracker, ud::stream_reader_qos(1.0, 5.0));
  ud::Writer<ulna::msg::JointCommandPubSubType> out(p, ud::kTopicCommand, ud::stream_writer_qos(1.0, 5.0));
  ulna::msg::TrackerSample t;
  ulna::msg::JointCommand c;
  c.q().assign(54, 0.1);
  c.mode(1);
  c.tau().assign(54, 0.5);
  std::uint64_t last = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < end) {
    in.wait(0.1);
    if (in.take_latest(t) && t.seq() != last) {
      last = t.seq();
      c.seq(t.seq());
      c.stamp_ns(t.stamp_ns());
      ud::sign(key, c);
      out.write(c);
      if (static_cast<int>(last) >= samples) break;
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return 0;
}

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 2000;
  const int domain = 140 + static_cast<int>(::getpid() % 20);  // away from the tests' domains
  ud::CommandKey key;
  key.bytes.assign(32, 0x5a);
  const pid_t child = ::fork();
  if (child == 0) return echo_node(domain, key, samples);

  ud::Participant p(domain, "operator");
  ud::Writer<ulna::msg::TrackerSamplePubSubType> out(p, ud::kTopicTracker, ud::stream_writer_qos(1.0, 5.0));
  ud::Reader<ulna::msg::JointCommandPubSubType> in(p, ud::kTopicCommand, ud::stream_reader_qos(1.0, 5.0));
  const auto t0 = std::chrono::steady_clock::now();
  while (!(out.matched() == 1 && in.matched_writers() == 1)) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(10)) {
      std::fprintf(stderr, "bench dds: the echo node was not discovered within 10 s\n");
      ::kill(child, SIGKILL);
      return 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::vector<double> one_way_us;
  int lost = 0;
  ulna::msg::TrackerSample t;
  ulna::msg::JointCommand c;
  for (int i = 1; i <= samples; ++i) {
    t.seq(static_cast<std::uint64_t>(i));
    t.stamp_ns(now_ns());
    out.write(t);
    const std::int64_t deadline = now_ns() + 50'000'000;  // 50 ms: counted as lost after that
    bool got = false;
    while (now_ns() < deadline) {
      in.wait(0.05);
      if (in.take_latest(c) && c.seq() == static_cast<std::uint64_t>(i)) {
        got = true;
        break;
      }
    }
    if (got)
      one_way_us.push_back(1e-3 * static_cast<double>(now_ns() - c.stamp_ns()) / 2.0);
    else
      ++lost;
    if (i % 500 == 0) std::fprintf(stderr, "bench dds: %d/%d\n", i, samples);
  }
  ::waitpid(child, nullptr, 0);
  std::sort(one_way_us.begin(), one_way_us.end());
  if (one_way_us.empty()) {
    std::fprintf(stderr, "bench dds: no replies\n");
    return 1;
  }
  auto q = [&](double f) { return one_way_us[static_cast<std::size_t>(f * (one_way_us.size() - 1))]; };
  std::printf(
      "{\"bench\": \"dds_tracker_to_command\", \"samples\": %d, \"lost\": %d, "
      "\"one_way_us\": {\"median\": %.1f, \"p99\": %.1f, \"max\": %.1f}}\n",
      samples, lost, q(0.5), q(0.99), one_way_us.back());
  return 0;
}
