#include "teleop/taps/xr_meters.hpp"

#include <cmath>
#include <cstdio>

#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::teleop {
namespace {

using nlohmann::json;

json latency(const LogHistogram& h) {
  return h.count() == 0 ? json(nullptr) : json{{"median", h.quantile(0.5)}, {"p99", h.quantile(0.99)}, {"max", h.max()}, {"samples", h.count()}};
}

}  // namespace

void XrLatencyTap::on_sample(const SampleView& s) noexcept {
  if (s.kind != SampleView::kTracker || !s.stamped || s.side < 0 || s.side > 1) return;
  const auto side = static_cast<std::size_t>(s.side);
  if (stamped_[side]) ++superseded_;
  stamps_[side] = {s.received, s.t_sent};
  stamped_[side] = true;
}

void XrLatencyTap::on_cycle(const CycleView& v) {
  for (std::size_t i = 0; i < 2; ++i) {
    if (!stamped_[i]) continue;
    stamped_[i] = false;
    const double ms = 1e3 * (v.commanded_epoch_s - stamps_[i].t_page);
    if (!is_xr_latency_ms(ms)) {  // a page clock that is not this machine's: no latency value
      ++unmeasured_;
      continue;
    }
    last_ms_ = ms;
    input_to_command_.add(last_ms_);
    receipt_to_command_.add(std::chrono::duration<double, std::milli>(v.commanded - stamps_[i].received).count());
  }
}

void XrLatencyTap::report(json& report) const {
  json& x = report["xr"];
  x["input_to_command_ms"] = latency(input_to_command_);
  x["receipt_to_command_ms"] = latency(receipt_to_command_);
  x["latency_unmeasured"] = unmeasured_;
  x["samples_superseded"] = superseded_;
}

XrElbowsTap::XrElbowsTap(const sim::RobotContext& ctx, const sim::SimRobot& sim) : ctx_(ctx), sim_(sim) { rows_.reserve(4000); }

void XrElbowsTap::on_cycle(const CycleView& v) {
  if (v.k % 100 != 0) return;
  const control::Controller& ctl = v.controller;
  for (int s = 0; s < 2; ++s) {
    const auto& arm = ctx_.arm_models[s];
    const int elbow_joint = arm.joint_ids[kElbow];
    if (elbow_joint < 0 || ctl.mode(s) != control::SideMode::kTracking || !ctl.has_tracker(s)) continue;
    const Pose& X = ctl.tracker_pose(s);
    const Eigen::Vector3d target = arm.p_BS_B + X.p + ctx_.arms[s].forearm * X.R.col(2);
    const Eigen::Vector3d actual = Eigen::Map<const Eigen::Vector3d>(sim_.data()->xanchor + 3 * elbow_joint);
    sq_[s] += (target - actual).squaredNorm();
    ++n_[s];
    if (rows_.size() < rows_.capacity()) {
      rows_.push_back({v.t, static_cast<double>(s), target.x(), target.y(), target.z(), actual.x(), actual.y(), actual.z()});
    }
  }
}

void XrElbowsTap::report(json& report) const {
  json e = json::object();
  for (int s = 0; s < 2; ++s) {
    json rows = json::array();
    for (const auto& r : rows_) {
      if (static_cast<int>(r[1]) == s) rows.push_back({r[0], {r[2], r[3], r[4]}, {r[5], r[6], r[7]}});
    }
    e[s == 0 ? "right" : "left"] = {{"rms_m", n_[s] ? json(std::sqrt(sq_[s] / static_cast<double>(n_[s]))) : json(nullptr)},
                                    {"samples", n_[s]},
                                    {"t_target_actual", rows}};
  }
  report["xr"]["elbows"] = e;
}

XrHandsTap::XrHandsTap(const XrSource& xr, const control::ControlSetup& setup, std::string estimate)
    : xr_(xr), estimate_(std::move(estimate)) {
  for (std::size_t s = 0; s < 2; ++s) {
    for (int h = 0; h < kHandJoints; ++h) joints_[s][static_cast<std::size_t>(h)] = setup.joints[s][kArmDof + 1 + h];
  }
  rows_.reserve(4000);
}

void XrHandsTap::on_sample(const SampleView& s) noexcept {
  if (s.kind != SampleView::kGlove || s.side < 0 || s.side > 1) return;
  last_glove_[static_cast<std::size_t>(s.side)] = *s.glove;
  glove_t_[static_cast<std::size_t>(s.side)] = s.t;
}

void XrHandsTap::on_cycle(const CycleView& v) {
  if (v.k % 100 != 0) return;
  const auto q = v.robot.joint_positions();
  for (std::size_t s = 0; s < 2; ++s) {
    if (glove_t_[s] < 0 || v.t_command - glove_t_[s] >= 0.1 || rows_.size() >= rows_.capacity()) continue;
    std::array<double, 2 + 2 * kHandJoints> row;
    row[0] = v.t;
    row[1] = static_cast<double>(s);
    for (int h = 0; h < kHandJoints; ++h) {
      const int j = joints_[s][static_cast<std::size_t>(h)];
      row[static_cast<std::size_t>(2 + h)] = last_glove_[s].hand[static_cast<std::size_t>(h)];
      row[static_cast<std::size_t>(2 + kHandJoints + h)] =
          j >= 0 && j < static_cast<int>(q.size()) ? q[static_cast<std::size_t>(j)] : std::nan("");
    }
    rows_.push_back(row);
  }
}

void XrHandsTap::report(json& report) const {
  json e{{"layout", xr_.glove_layout().name}, {"estimate", estimate_}};
  const auto& human = hand::human_joint_names();  // wrist pitch, wrist yaw, then the 20 hand slots
  e["slots"] = std::vector<std::string>(human.begin() + 2, human.end());
  for (int s = 0; s < 2; ++s) {
    json rows = json::array();
    for (const auto& r : rows_) {
      if (static_cast<int>(r[1]) != s) continue;
      json row = json::array({r[0], json::array(), json::array()});
      for (int h = 0; h < kHandJoints; ++h) {
        row[1].push_back(r[static_cast<std::size_t>(2 + h)]);
        const double a = r[static_cast<std::size_t>(2 + kHandJoints + h)];
        row[2].push_back(std::isfinite(a) ? json(a) : json(nullptr));
      }
      rows.push_back(row);
    }
    e[s == 0 ? "right" : "left"] = {{"frames", xr_.hand_frames(s)}, {"arm_samples", xr_.hand_arm_samples(s)}, {"t_target_actual", rows}};
  }
  report["xr"]["hands"] = e;
}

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

void XrHandPosesTap::report(json& report) const {
  report["xr"]["hand_poses"] = !writer_ ? json(nullptr)
                                        : json{{"path", writer_->path()}, {"samples", written_}, {"unknown_poses", xr_.hand_pose_unknown()}};
}

}  // namespace ulna::teleop
