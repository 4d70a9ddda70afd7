#include "programs/recorder_node.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "dds/convert.hpp"
#include "dds/endpoint.hpp"
#include "dds/topics.hpp"
#include "io/session_json.hpp"
#include "programs/node_common.hpp"
#include "sim/robot_context.hpp"
#include "taps/episode_recorder.hpp"
#include "ulna_msgsPubSubTypes.h"

namespace ulna::programs {
namespace {

using nlohmann::json;
using Clock = NodeClock;

/// The recorder's readers and files: operator samples to the session file, the rest to the
/// log; counts per stream, sequence gaps per topic.
class Recorder {
 public:
  Recorder(const RecorderNodeOptions& o)
      : session_(o.session_out),
        domain_(node_domain(o.domain)),
        p_(domain_, "recorder"),
        // depth 256: a recorder keeps everything that arrives between two wake-ups
        trackers_(p_, dds::kTopicTracker, dds::stream_reader_qos(1.0, 5.0, 256)),
        gloves_(p_, dds::kTopicGlove, dds::stream_reader_qos(1.0, 5.0, 256)),
        commands_(p_, dds::kTopicCommand, dds::stream_reader_qos(1.0, 5.0, 256)),
        states_(p_, dds::kTopicState, dds::stream_reader_qos(1.0, 5.0, 256)),
        results_(p_, dds::kTopicGeometry, dds::stream_reader_qos(1.0, 5.0, 256)),
        feedback_(p_, dds::kTopicFeedback, dds::stream_reader_qos(1.0, 5.0, 256)),
        events_(p_, dds::kTopicEvents, dds::reliable_reader_qos()),
        events_out_(p_, dds::kTopicEvents, dds::reliable_writer_qos()) {
    if (!session_) throw std::runtime_error("cannot write " + o.session_out);
    if (!o.episode.path.empty()) {
      ctx_ = std::make_unique<sim::RobotContext>(sim::load_robot(o.model));
      teleop::EpisodeMeta meta;
      meta.source = "ulna node recorder, DDS domain " + std::to_string(domain_);
      meta.is_session = true;
      meta.control_json = json{{"recorded_by", "ulna node recorder"}}.dump();
      episode_ = std::make_unique<teleop::EpisodeRecorder>(o.episode, ctx_->model.get(), *ctx_, ctx_->info.control_period, meta);
      const std::size_t n = ctx_->info.joints.size();
      unknown_.assign(n, std::numeric_limits<double>::quiet_NaN());
      effort_.assign(n, 0.0);
    }
    if (!o.log_out.empty()) {
      log_.open(o.log_out);
      if (!log_) throw std::runtime_error("cannot write " + o.log_out);
    }
  }
  int domain() const { return domain_; }

  /// Everything that arrived within 10 ms; true when the operator's end event came.
  bool take() {
    states_.wait(0.01);
    take_operator();
    states_.take_each([&](const msg::RobotState& m) {
      seen("state", "state", m.seq());
      if (episode_) {
        recent_.push_back(m);
        if (recent_.size() > 512) recent_.pop_front();
      }
      line(json{{"topic", "state"}, {"seq", m.seq()}, {"t", m.t_s()}, {"q", m.q()}, {"qd", m.qd()}, {"touch", m.touch()}});
    });
    commands_.take_each([&](const msg::JointCommand& m) {
      seen("command", "command", m.seq());
      if (episode_) episode_cycle(m);
      line(json{{"topic", "command"},
                {"seq", m.seq()},
                {"t", m.t_s()},
                {"mode", m.mode()},
                {"state_seq", m.state_seq()},
                {"q", m.q()},
                {"tau", m.tau()}});
    });
    results_.take_each([&](const msg::GeometryResult& m) {
      ++counts_["geometry"];
      line(json{{"topic", "geometry"},
                {"seq", m.seq()},
                {"t", m.t_s()},
                {"mass_kg", m.mass_kg()},
                {"min_distance_m", m.min_distance_m()},
                {"interference", m.interference()}});
    });
    feedback_.take_each([&](const msg::ForceFeedback& m) {
      ++counts_["feedback"];
      if (m.side() <= 1) {
        for (int f = 0; f < hand::kFingers; ++f) feedback_last_[m.side()][f] = m.finger_force_n()[f];
      }
      line(
          json{{"topic", "feedback"}, {"t", m.t_s()}, {"side", m.side() == 0 ? "right" : "left"}, {"force", m.finger_force_n()}});
    });
    bool end = false;
    events_.take_each([&](const msg::Event& m) {
      ++counts_["events"];
      line(json{{"topic", "event"}, {"t", m.t_s()}, {"node", m.node()}, {"kind", m.kind()}, {"text", m.text()}});
      end = end || (m.node() == "operator" && m.kind() == "end");
      if (m.node() == "operator" && m.kind() == "hello") hello_ = m.text();
    });
    // an operator's hello is answered once its sample writers are matched here (its first
    // samples would be lost to the recorder otherwise)
    if (!hello_.empty() && trackers_.matched_writers() > 0 && gloves_.matched_writers() > 0) {
      auto e = make_event(++event_seq_, 0.0, "recorder", "operator_ready", hello_);
      events_out_.write(e);
      hello_.clear();
    }
    return end;
  }

  /// `interrupted`: a stop signal ended the recording (the episode's `ended` says so).
  json report(bool interrupted) {
    session_.flush();
    log_.flush();
    json r{{"node", "recorder"}, {"received", counts_}, {"sequence_gaps", gaps_}};
    mark_node_end(r, false, interrupted);
    if (episode_) {
      r["episode"] = episode_->close(nullptr, interrupted ? "interrupted" : "input_done");
      r["episode"]["commands_without_state"] = unmatched_;
      episode_.reset();
    }
    return r;
  }

 private:
  void take_operator() {
    trackers_.take_each([&](const msg::TrackerSample& m) {
      seen(m.side() == 0 ? "tracker_right" : "tracker_left", "tracker", m.seq());
      OperatorEvent e;
      e.type = OperatorEvent::Type::kTracker;
      e.side = m.side();
      e.tracker = dds::from_msg(m);
      e.t = e.tracker.t = rel(m.t_s());
      session_ << io::event_line(e) << '\n';
      if (e.side <= 1) {
        tracker_last_[e.side] = e.tracker;
        have_tracker_[e.side] = true;
      }
    });
    gloves_.take_each([&](const msg::GloveSample& m) {
      seen(m.side() == 0 ? "glove_right" : "glove_left", "glove", m.seq());
      OperatorEvent e;
      e.type = OperatorEvent::Type::kGlove;
      e.side = m.side();
      e.glove = dds::from_msg(m);
      e.t = e.glove.t = rel(m.t_s());
      session_ << io::event_line(e) << '\n';
      if (e.side <= 1) {
        glove_last_[e.side] = e.glove;
        have_glove_[e.side] = true;
      }
    });
  }
  /// One command and the state it was computed from: a cycle of the episode (its action the
  /// command's positions, its effort the previous command's torques, the scene from the state).
  void episode_cycle(const msg::JointCommand& c) {
    const auto it =
        std::find_if(recent_.rbegin(), recent_.rend(), [&](const msg::RobotState& s) { return s.seq() == c.state_seq(); });
    const std::size_t n = ctx_->info.joints.size();
    if (it == recent_.rend() || it->q().size() != n || c.q().size() != n || it->qd().size() != n) {
      ++unmatched_;
      return;
    }
    const msg::RobotState& st = *it;
    const mjModel* m = ctx_->model.get();
    const bool scene =
        st.scene_qpos().size() == static_cast<std::size_t>(m->nq) && st.scene_qvel().size() == static_cast<std::size_t>(m->nv);
    teleop::CycleRecord r;
    r.t = st.t_s();
    r.q = st.q();
    r.qd = st.qd();
    r.effort = effort_;
    r.tau = c.tau().size() == n ? std::span<const double>(c.tau()) : std::span<const double>(unknown_);
    r.touch = st.touch();
    r.q_cmd = c.q();
    r.v_cmd = r.a_cmd = r.target = unknown_;
    r.feedback = feedback_last_;
    for (int s = 0; s < 2; ++s) {
      r.tracker[s] = have_tracker_[s] ? &tracker_last_[s] : nullptr;
      r.glove[s] = have_glove_[s] ? &glove_last_[s] : nullptr;
    }
    r.mj_qpos = scene ? st.scene_qpos().data() : nullptr;
    r.mj_qvel = scene ? st.scene_qvel().data() : nullptr;
    episode_->on_cycle(r);
    if (c.tau().size() == n) effort_.assign(c.tau().begin(), c.tau().end());
  }
  // counts per stream (both arms' samples apart), gaps per topic (one sequence for both arms)
  void seen(const std::string& stream, const std::string& topic, std::uint64_t seq) {
    ++counts_[stream];
    auto& last = last_seq_[topic];
    if (last != 0 && seq > last + 1) gaps_[topic] += seq - last - 1;
    last = std::max(last, seq);
  }
  void line(const json& j) {
    if (log_.is_open()) log_ << j.dump() << '\n';
  }
  /// Session times from the first operator sample (the operator stamps its host's clock).
  double rel(double t) {
    if (!t_first_) t_first_ = t;
    return t - *t_first_;
  }

  std::ofstream session_, log_;
  int domain_;
  dds::Participant p_;
  dds::Reader<msg::TrackerSamplePubSubType> trackers_;
  dds::Reader<msg::GloveSamplePubSubType> gloves_;
  dds::Reader<msg::JointCommandPubSubType> commands_;
  dds::Reader<msg::RobotStatePubSubType> states_;
  dds::Reader<msg::GeometryResultPubSubType> results_;
  dds::Reader<msg::ForceFeedbackPubSubType> feedback_;
  dds::Reader<msg::EventPubSubType> events_;
  dds::Writer<msg::EventPubSubType> events_out_;
  std::string hello_;
  std::uint64_t event_seq_ = 0;
  std::map<std::string, std::uint64_t> counts_, gaps_, last_seq_;
  std::optional<double> t_first_;
  // the episode (--record-episode)
  std::unique_ptr<sim::RobotContext> ctx_;
  std::unique_ptr<teleop::EpisodeRecorder> episode_;
  std::deque<msg::RobotState> recent_;  ///< the last 512 states, for the commands computed from them
  std::vector<double> unknown_, effort_;
  std::array<std::array<double, hand::kFingers>, 2> feedback_last_{};
  std::array<TrackerSample, 2> tracker_last_{};
  std::array<GloveSample, 2> glove_last_{};
  std::array<bool, 2> have_tracker_{false, false}, have_glove_{false, false};
  long unmatched_ = 0;
};

}  // namespace

int run_recorder_node(const RecorderNodeOptions& o) {
  Recorder rec(o);
  install_stop_handlers();
  std::fprintf(stderr, "ulna node recorder: domain %d, operator samples -> %s%s%s\n", rec.domain(), o.session_out.c_str(),
               o.log_out.empty() ? "" : ", the rest -> ", o.log_out.c_str());
  const auto t0 = Clock::now();
  auto end_at = Clock::time_point::max();
  while (!g_node_stop && Clock::now() < end_at && (o.duration <= 0 || seconds_since(t0) < o.duration)) {
    if (rec.take() && end_at == Clock::time_point::max())
      end_at = Clock::now() + std::chrono::milliseconds(500);  // the last messages in flight
  }
  std::cout << rec.report(g_node_stop != 0).dump() << std::endl;
  return 0;
}

}  // namespace ulna::programs
