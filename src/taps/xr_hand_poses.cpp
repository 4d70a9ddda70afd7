#include "taps/xr_hand_poses.hpp"

#include <cstdio>

namespace ulna::teleop {

using nlohmann::json;

namespace {

void write_hand_pose(std::ostream& out, const XrHandPosesTap::Line& l) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "{\"t\": %.4f, \"side\": \"%s\", \"pose\": \"", l.t, l.side == 0 ? "right" : "left");
  out << buf << l.pose << "\", \"glove_raw\": [";
  for (std::size_t i = 0; i < l.raw.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.6f", i ? ", " : "", l.raw[i]);
    out << buf;
  }
  out << "]}\n";
}

}  // namespace

XrHandPosesTap::XrHandPosesTap(const XrSource& xr, const std::string& path, bool block_when_full) : xr_(xr) {
  if (!path.empty()) writer_ = std::make_unique<Writer>(path, &write_hand_pose, block_when_full, 1024);
}

void XrHandPosesTap::on_sample(const SampleView& s) noexcept {
  if (s.kind != SampleView::kHandPose || !writer_) return;
  Line* l = writer_->claim();
  if (!l) return;
  l->t = s.t;
  l->side = s.side;
  l->pose = s.pose;
  l->raw = *s.raw;
  writer_->publish();
  ++written_;
}

void XrHandPosesTap::on_end(RunEnd& end) {
  if (writer_ && !writer_->close()) end.fail("could not write " + writer_->path());
}

void XrHandPosesTap::report(RunReport& report) const {
  report.add_section("xr")["hand_poses"] =
      !writer_ ? json(nullptr)
               : json{{"path", writer_->path()}, {"samples", written_}, {"unknown_poses", xr_.hand_pose_unknown()}};
}

}  // namespace ulna::teleop
