#include "taps/xr_hands.hpp"

#include <cmath>

namespace ulna::teleop {

using nlohmann::json;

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

void XrHandsTap::report(RunReport& report) const {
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
    e[s == 0 ? "right" : "left"] = {
        {"frames", xr_.hand_frames(s)}, {"arm_samples", xr_.hand_arm_samples(s)}, {"t_target_actual", rows}};
  }
  report.add_section("xr")["hands"] = e;
}

}  // namespace ulna::teleop
