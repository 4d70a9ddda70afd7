#include "taps/session_recorder.hpp"

#include "io/session_json.hpp"

namespace ulna::teleop {
namespace {

void write_line(std::ostream& out, const SessionRecorderTap::Line& l) {
  if (!l.feedback) {
    out << io::event_line(l.event) << '\n';
    return;
  }
  for (int s = 0; s < 2; ++s) {
    const auto& fb = l.fb[static_cast<std::size_t>(s)];
    out << nlohmann::json{{"t", l.t}, {"side", s == 0 ? "right" : "left"}, {"feedback", fb.force}, {"vibration", fb.vibration}}
               .dump()
        << '\n';
  }
}

}  // namespace

SessionRecorderTap::SessionRecorderTap(const std::string& path, bool block_when_full)
    : writer_(std::make_unique<Writer>(path, &write_line, block_when_full)) {}

void SessionRecorderTap::on_sample(const SampleView& s) noexcept {
  if (s.kind == SampleView::kHead || s.kind == SampleView::kHandPose)
    return;  // a headset's head and hand poses: not session lines
  Line* l = writer_->claim();
  if (!l) return;
  l->feedback = false;
  if (s.event) {
    l->event = *s.event;
  } else {
    // value-initialised: GCC 12 at -O1 warned its default Pose maybe uninitialized (the ASan build)
    l->event = OperatorEvent{};
    l->event.side = s.side;
    if (s.kind == SampleView::kTracker) {
      l->event.type = OperatorEvent::Type::kTracker;
      l->event.t = s.tracker->t;
      l->event.tracker = *s.tracker;
    } else {
      l->event.type = OperatorEvent::Type::kGlove;
      l->event.t = s.glove->t;
      l->event.glove = *s.glove;
    }
  }
  writer_->publish();
}

void SessionRecorderTap::on_cycle(const CycleView& v) {
  if (v.k % 10 != 0) return;  // force feedback at 100 Hz
  Line* l = writer_->claim();
  if (!l) return;
  l->feedback = true;
  l->t = v.robot.time();
  for (int s = 0; s < 2; ++s) l->fb[static_cast<std::size_t>(s)] = v.controller.feedback(s);
  writer_->publish();
}

void SessionRecorderTap::on_end(RunEnd& end) {
  if (!writer_->close()) end.fail("could not write " + writer_->path());
}

void SessionRecorderTap::report(RunReport& report) const {
  if (writer_->dropped() > 0) report.add_section("record") = {{"path", writer_->path()}, {"dropped", writer_->dropped()}};
}

}  // namespace ulna::teleop
