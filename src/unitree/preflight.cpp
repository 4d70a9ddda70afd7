// ulna — `ulna unitree check`: preflight.hpp.
#include "unitree/preflight.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

#include "dds/endpoint.hpp"
#include "unitree/qos.hpp"
#include "unitree/crc.hpp"
#include "unitree/motion_switcher.hpp"
#include "unitree_goPubSubTypes.h"
#include "unitree_hgPubSubTypes.h"

namespace ulna::unitree {

namespace fd = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using nlohmann::json;

namespace {

double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

/// Every remote endpoint on an "rt/" topic discovered: its type and who writes and reads it.
class Discovery final : public fd::DomainParticipantListener {
 public:
  void on_subscriber_discovery(fd::DomainParticipant* p, rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status == rtps::ReaderDiscoveryInfo::DISCOVERED_READER) {
      add(p, info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(), false);
    } else if (info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER) {
      remove(info.info.guid(), info.info.topicName().to_string(), false);
    }
  }
  void on_publisher_discovery(fd::DomainParticipant* p, rtps::WriterDiscoveryInfo&& info) override {
    if (info.status == rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) {
      add(p, info.info.guid(), info.info.topicName().to_string(), info.info.typeName().to_string(), true);
    } else if (info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
      remove(info.info.guid(), info.info.topicName().to_string(), true);
    }
  }
  /// {topic: {"type", "writers", "readers", "writers_seen"}} for every rt/ topic: the endpoints
  /// there now, and every writer seen there during the check (one that came and went counts).
  json topics() {
    std::lock_guard<std::mutex> lock(m_);
    json t = json::object();
    for (const auto& [name, e] : topics_) {
      t[name] = {{"type", e.type}, {"writers", e.writers.size()}, {"readers", e.readers.size()}, {"writers_seen", e.seen.size()}};
    }
    return t;
  }

 private:
  struct Endpoints {
    std::string type;
    std::set<rtps::GUID_t> writers, readers, seen;  ///< seen: every writer discovered
  };
  void add(fd::DomainParticipant* p, const rtps::GUID_t& g, const std::string& topic, const std::string& type, bool writer) {
    if (topic.rfind("rt/", 0) != 0 || (p != nullptr && g.guidPrefix == p->guid().guidPrefix)) return;  // not ours
    std::lock_guard<std::mutex> lock(m_);
    Endpoints& e = topics_[topic];
    e.type = type;
    (writer ? e.writers : e.readers).insert(g);
    if (writer) e.seen.insert(g);
  }
  /// A remote endpoint gone (its participant left): no longer counted; the topic stays listed.
  void remove(const rtps::GUID_t& g, const std::string& topic, bool writer) {
    std::lock_guard<std::mutex> lock(m_);
    const auto it = topics_.find(topic);
    if (it != topics_.end()) (writer ? it->second.writers : it->second.readers).erase(g);
  }
  std::mutex m_;
  std::map<std::string, Endpoints> topics_;
};

/// What listening to rt/lowstate found.
struct StateStats {
  long states = 0, crc_bad = 0;
  double t_first = 0, t_last = 0;  ///< reception [s]
};

/// The family's rt/lowstate for `o.listen` seconds: the counts and the newest valid state.
template <class Type>
StateStats listen_states(dds::Participant& p, const PreflightOptions& o, typename Type::type& last) {
  dds::Reader<Type> r(p, "rt/lowstate", state_qos(64));  // as UnitreeRobot's (src/unitree/qos.hpp)
  StateStats s;
  const double t_end = steady_s() + o.listen;
  while (steady_s() < t_end) {
    r.wait(std::min(0.05, std::max(1e-3, t_end - steady_s())));
    r.take_each_timed([&](const typename Type::type& m, std::int64_t ns) {
      if (!crc_ok(m)) {
        ++s.crc_bad;
        return;
      }
      const double t = 1e-9 * static_cast<double>(ns);
      if (s.states++ == 0) s.t_first = t;
      s.t_last = t;
      last = m;
    });
  }
  return s;
}

/// Each of the board's motors in the newest state: joint, index, q, temperature, state bits.
template <class State>
json motors_json(const Board& b, const State& m, const PreflightOptions& o, json& not_ready) {
  json out = json::array();
  for (std::size_t i = 0; i < b.motors.size(); ++i) {
    if (b.motors[i][0] == '\0') continue;
    const auto& s = m.motor_state()[i];
    json e{{"joint", b.motors[i]}, {"motor", i}, {"q", s.q()}};
    if (!std::isfinite(s.q()))
      not_ready.push_back(std::string(b.motors[i]) + " (motor " + std::to_string(i) + "): position not finite");
    if constexpr (std::is_same_v<State, unitree_hg::msg::dds_::LowState_>) {
      e["temperature_c"] = {s.temperature()[0], s.temperature()[1]};
      e["motorstate"] = s.motorstate();
      if ((s.motorstate() & o.motor_fault_mask) != 0) {
        char b2[96];
        std::snprintf(b2, sizeof b2, " (motor %zu): motorstate 0x%X (an error code, docs/unitree.md)", i, s.motorstate());
        not_ready.push_back(b.motors[i] + std::string(b2));
      }
    } else {
      e["temperature_c"] = s.temperature();  // unitree_go's MotorState_ has no error code
    }
    out.push_back(e);
  }
  return out;
}

/// rt/lowstate: the family (from the discovered type), the rate, the CRCs, the motors.
json check_lowstate(dds::Participant& p, const PreflightOptions& o, Discovery& discovery, json& not_ready) {
  const bool go = o.family == Family::kGo;
  const std::string want = go ? "unitree_go::msg::dds_::LowState_" : "unitree_hg::msg::dds_::LowState_";
  json r{{"family", go ? "unitree_go" : "unitree_hg"}};
  unitree_hg::msg::dds_::LowState_ hg;
  unitree_go::msg::dds_::LowState_ gs;
  const StateStats s = go ? listen_states<unitree_go::msg::dds_::LowState_PubSubType>(p, o, gs)
                          : listen_states<unitree_hg::msg::dds_::LowState_PubSubType>(p, o, hg);
  const double rate = s.states > 1 && s.t_last > s.t_first ? static_cast<double>(s.states - 1) / (s.t_last - s.t_first) : 0.0;
  r["states"] = s.states;
  r["crc_bad"] = s.crc_bad;
  r["rate_hz"] = rate;
  const json topics = discovery.topics();  // the listening was also the discovery's time
  const auto t = topics.find("rt/lowstate");
  if (t == topics.end()) {
    not_ready.push_back("no rt/lowstate on DDS domain " + std::to_string(o.domain) +
                        ": no robot answers (check the network, "
                        "ULNA_DDS_INTERFACE and --domain; docs/unitree.md)");
    return r;
  }
  r["type"] = (*t)["type"];
  r["writers"] = (*t)["writers"];
  if ((*t)["type"] != want) {
    not_ready.push_back("rt/lowstate is " + (*t)["type"].get<std::string>() + ", not " + want +
                        ": another robot or family (--robot)");
  }
  if ((*t)["writers"].get<int>() > 1)
    not_ready.push_back("rt/lowstate has " + (*t)["writers"].dump() + " writers: one robot per domain");
  if (s.crc_bad > 0) not_ready.push_back("rt/lowstate: " + std::to_string(s.crc_bad) + " states with a bad CRC");
  if (s.states == 0) {
    not_ready.push_back("rt/lowstate: no valid state in " + std::to_string(o.listen) + " s");
    return r;
  }
  if (rate < o.min_rate) {
    char b[120];
    std::snprintf(b, sizeof b, "rt/lowstate at %.0f Hz, under %.0f Hz (the robot's is 500 Hz)", rate, o.min_rate);
    not_ready.push_back(b);
  }
  const Board& board = board_for(o.family);
  if (!go) r["mode_machine"] = hg.mode_machine();
  r["motors"] = go ? motors_json(board, gs, o, not_ready) : motors_json(board, hg, o, not_ready);
  return r;
}

/// The newest arm_sdk weight someone wrote, if anyone writes rt/arm_sdk (the robot does not
/// publish the weight it applies).
json read_weight(dds::Participant& p, const PreflightOptions& o, const json& topics) {
  const auto t = topics.find("rt/arm_sdk");
  if (t == topics.end() || (*t)["writers"].get<int>() == 0) {
    return {{"readable", false}, {"why", "no writer on rt/arm_sdk: the robot does not publish the weight it applies"}};
  }
  const Board& b = board_for(o.family);
  const auto q = watch_qos();
  double w = NAN;
  const double t_end = steady_s() + 0.5;
  if (o.family == Family::kGo) {
    dds::Reader<unitree_go::msg::dds_::LowCmd_PubSubType> r(p, "rt/arm_sdk", q);
    while (steady_s() < t_end && std::isnan(w)) {
      r.wait(0.05);
      r.take_each([&](const unitree_go::msg::dds_::LowCmd_& m) { w = m.motor_cmd()[b.weight_slot].q(); });
    }
  } else {
    dds::Reader<unitree_hg::msg::dds_::LowCmd_PubSubType> r(p, "rt/arm_sdk", q);
    while (steady_s() < t_end && std::isnan(w)) {
      r.wait(0.05);
      r.take_each([&](const unitree_hg::msg::dds_::LowCmd_& m) { w = m.motor_cmd()[b.weight_slot].q(); });
    }
  }
  if (std::isnan(w)) return {{"readable", false}, {"why", "a writer on rt/arm_sdk, but no command in 0.5 s"}};
  return {{"readable", true}, {"weight", w}, {"writers", (*t)["writers"]}};
}

/// The motion switcher's CheckMode, or why it did not answer.
json check_locomotion(dds::Participant& p, const PreflightOptions& o) {
  try {
    MotionSwitcherClient c(p, o.domain, o.switcher_timeout);
    const LocomotionMode m = c.check_mode();
    return {{"answered", true}, {"mode", m.shown()}, {"released", m.released()}, {"form", m.form}};
  } catch (const std::exception& e) {
    return {{"answered", false}, {"why", e.what()}};
  }
}

/// Readers of the command topics and the Dex3 topics, as notes.
void topic_notes(const PreflightOptions& o, const json& topics, json& notes) {
  auto readers = [&](const char* t) {
    const auto it = topics.find(t);
    return it == topics.end() ? 0 : (*it)["readers"].get<int>();
  };
  if (readers("rt/arm_sdk") == 0)
    notes.push_back("no reader of rt/arm_sdk: the default channel would not be heard (lowcmd only)");
  if (readers("rt/lowcmd") == 0) notes.push_back("no reader of rt/lowcmd");
  for (const char* t : {"rt/arm_sdk", "rt/lowcmd"}) {  // a writer that left during the check counts (it may come back)
    const auto it = topics.find(t);
    if (it != topics.end() && (*it)["writers_seen"].get<int>() > 0) {
      notes.push_back(std::string("another writer on ") + t + " already (" + (*it)["writers_seen"].dump() +
                      "): one controller per robot");
    }
  }
  if (o.family == Family::kHg &&
      (topics.find("rt/dex3/left/state") == topics.end() || topics.find("rt/dex3/right/state") == topics.end())) {
    notes.push_back("no Dex3 hand state on rt/dex3/left/state or rt/dex3/right/state: the hands would not be driven");
  }
}

}  // namespace

json preflight(const PreflightOptions& o) {
  Discovery discovery;
  json not_ready = json::array(), notes = json::array(), r;
  {
    dds::Participant p(o.domain, "unitree_check", &discovery);
    r["lowstate"] = check_lowstate(p, o, discovery, not_ready);
    r["arm_sdk_weight"] = read_weight(p, o, discovery.topics());  // before the switcher's timeout can pass
    r["locomotion"] = check_locomotion(p, o);
    r["topics"] = discovery.topics();
  }
  topic_notes(o, r["topics"], notes);
  if (!r["locomotion"]["answered"].get<bool>())
    notes.push_back("the motion switcher did not answer: --unitree-channel lowcmd would be refused");
  r["domain"] = o.domain;
  r["notes"] = notes;
  r["not_ready"] = not_ready;
  r["ready"] = not_ready.empty();
  return r;
}

std::string preflight_text(const json& r) {
  std::string s = "ulna unitree check: DDS domain " + r["domain"].dump() + "\n  topics:";
  for (const auto& [name, t] : r["topics"].items()) {
    s += "\n    " + name + "  " + t["type"].get<std::string>() + "  writers " + t["writers"].dump() + ", readers " +
         t["readers"].dump();
  }
  if (r["topics"].empty()) s += " none";
  const auto& l = r["lowstate"];
  char b[200];
  std::snprintf(b, sizeof b, "\n  rt/lowstate (%s): %ld states, %.1f Hz, %ld bad CRC", l["family"].get<std::string>().c_str(),
                l["states"].get<long>(), l["rate_hz"].get<double>(), l["crc_bad"].get<long>());
  s += b;
  if (l.contains("mode_machine")) s += ", mode_machine " + l["mode_machine"].dump();
  for (const auto& m : l.value("motors", json::array())) {
    std::snprintf(b, sizeof b, "\n    %2d %-28s q %+.3f rad  temperature %s  state %s", m["motor"].get<int>(),
                  m["joint"].get<std::string>().c_str(), m["q"].get<double>(), m["temperature_c"].dump().c_str(),
                  m.contains("motorstate") ? m["motorstate"].dump().c_str() : "(none in unitree_go)");
    s += b;
  }
  const auto& loc = r["locomotion"];
  s += "\n  locomotion (motion switcher): " +
       (loc["answered"].get<bool>() ? loc["mode"].get<std::string>() : "no answer: " + loc["why"].get<std::string>());
  const auto& w = r["arm_sdk_weight"];
  s += "\n  arm_sdk weight: " +
       (w["readable"].get<bool>() ? w["weight"].dump() : "cannot be read: " + w["why"].get<std::string>());
  for (const auto& n : r["notes"]) s += "\n  note: " + n.get<std::string>();
  if (r["ready"].get<bool>()) return s + "\nready\n";
  s += "\nNOT READY:";
  for (const auto& n : r["not_ready"]) s += "\n  - " + n.get<std::string>();
  return s + "\n";
}

}  // namespace ulna::unitree
