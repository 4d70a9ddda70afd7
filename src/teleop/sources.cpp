#include "teleop/sources.hpp"

namespace ulna::teleop {

SessionSource::SessionSource(const Session& s, bool loop) : s_(s), loop_(loop) {
  period_ = s.duration + (s.events.size() > 1 ? s.duration / static_cast<double>(s.events.size() - 1) : 0.01);
}

void SessionSource::due(double t, OperatorSlots& slots, SampleSink& sink) noexcept {
  if (loop_ && next_ >= s_.events.size() && period_ > 0) {  // from the top, later
    next_ = 0;
    offset_ += period_;
  }
  while (next_ < s_.events.size() && s_.events[next_].t + offset_ <= t + 1e-12) {
    OperatorEvent e = s_.events[next_++];
    e.t += offset_;
    e.tracker.t += offset_;
    e.glove.t += offset_;
    SampleView v;
    v.t = t;
    v.side = e.side;
    v.event = &e;
    if (e.type == OperatorEvent::Type::kTracker) {
      slots.tracker[e.side].write(e.tracker);
      v.kind = SampleView::kTracker;
      v.tracker = &e.tracker;
    } else if (e.type == OperatorEvent::Type::kGlove) {
      slots.glove[e.side].write(e.glove);
      v.kind = SampleView::kGlove;
      v.glove = &e.glove;
    } else {
      v.kind = SampleView::kTorso;
    }
    sink.on_sample(v);
  }
}

void HeadsetSource::due(double t, OperatorSlots& slots, SampleSink& sink) noexcept {
  xr_.due(
      t,
      [&](int side, const TrackerSample& s, std::chrono::steady_clock::time_point received, double t_page) {
        slots.tracker[side].write(s);
        SampleView v;
        v.kind = SampleView::kTracker;
        v.t = t;
        v.side = side;
        v.tracker = &s;
        v.stamped = true;
        v.received = received;
        v.t_sent = t_page;
        sink.on_sample(v);
      },
      [&](int side, const GloveSample& g) {
        slots.glove[side].write(g);
        SampleView v;
        v.kind = SampleView::kGlove;
        v.t = t;
        v.side = side;
        v.glove = &g;
        sink.on_sample(v);
      },
      [&](const HeadSample& h) {
        slots.head.write(h);
        SampleView v;
        v.kind = SampleView::kHead;
        v.t = t;
        v.head = &h;
        sink.on_sample(v);
      },
      [&](int side, std::string_view pose, const std::array<double, hand::kHumanJoints>& raw) {
        SampleView v;
        v.kind = SampleView::kHandPose;
        v.t = t;
        v.side = side;
        v.pose = pose;
        v.raw = &raw;
        sink.on_sample(v);
      });
}

void HeadsetSource::report(RunReport& report) const {
  nlohmann::json cal = nullptr;
  if (xr_.calibrated()) {
    const op::OperatorModel m = xr_.model();
    cal = nlohmann::json::array();
    for (const auto& a : m.arms)
      cal.push_back({{"p_CS", {a.p_CS.x(), a.p_CS.y(), a.p_CS.z()}}, {"upper_arm", a.upper_arm}, {"forearm", a.forearm()}});
  }
  nlohmann::json& x = report.add_section("xr");
  x["frames"] = xr_.frames();
  x["head_frames"] = xr_.head_frames();
  x["rejected"] = xr_.rejected();
  x["t_not_advancing"] = xr_.not_advancing();
  x["dropped"] = xr_.dropped();
  x["read_only_messages"] = xr_.read_only_messages();
  x["other_sessions"] = xr_.other_sessions();
  x["calibrations"] = xr_.calibrations();
  x["calibration_refusals"] = xr_.calibration_refusals();
  x["takeovers"] = xr_.takeovers();
  x["releases"] = xr_.releases();
  x["stops"] = xr_.stops();
  x["clutch_presses"] = xr_.clutch_presses();
  x["calibration"] = cal;
  x["last_error"] = xr_.last_error();
}

}  // namespace ulna::teleop
