#include "taps/xr_elbows.hpp"

#include "sim/robot_context.hpp"
#include "sim/sim_robot.hpp"

namespace ulna::teleop {

using nlohmann::json;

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

void XrElbowsTap::report(RunReport& report) const {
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
  report.add_section("xr")["elbows"] = e;
}

}  // namespace ulna::teleop
