// ulna — how high each free object of the robot's scene rose and how long the hand held it
// off the table: the report's "objects" (ulna run, ulna episode replay).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "teleop/run_report.hpp"
#include "ulna/robot.hpp"

namespace ulna::teleop {

/// How high each of the scene's free objects rose, and how long it was held off the table.
class ObjectMeter {
 public:
  explicit ObjectMeter(const Robot& robot) {
    for (const auto& o : robot.objects()) lifts_.push_back({o.name, o.p_WO.z()});
  }
  void add(const Robot& robot, double period) {
    const auto objects = robot.objects();
    for (std::size_t k = 0; k < lifts_.size() && k < objects.size(); ++k) {
      const double lift = objects[k].p_WO.z() - lifts_[k].z0;
      lifts_[k].max_lift = std::max(lifts_[k].max_lift, lift);
      if (lift > 0.02 && objects[k].touched) lifts_[k].held_s += period;  // off the table, in the hand
    }
  }
  /// The replay's report (docs/episodes.md): {"objects": {name: {max_lift_m, held_s}}}.
  void report(nlohmann::json& r) const {
    RunReport typed;  // one writer of the objects' part: the run report's
    report(typed);
    if (typed.objects) r["objects"] = to_json(typed)["objects"];
  }
  /// The run report's objects (none without objects).
  void report(RunReport& r) const {
    if (lifts_.empty()) return;
    r.objects.emplace();
    for (const auto& o : lifts_) (*r.objects)[o.name] = {o.max_lift, o.held_s};
  }

 private:
  struct Lift {
    std::string name;
    double z0, max_lift = 0.0, held_s = 0.0;
  };
  std::vector<Lift> lifts_;
};

}  // namespace ulna::teleop
