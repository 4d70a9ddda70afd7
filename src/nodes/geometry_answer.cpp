// The geometry node's answer (src/nodes/geometry_answer.hpp).
#include "nodes/geometry_answer.hpp"

#include <algorithm>
#include <limits>

namespace ulna::nodes {

GeometryAnswer answer_state(const geometry::GeometryModel& model, geometry::GeometryData& data,
                            std::span<const int> robot_to_config, std::span<double> config, std::span<const double> q,
                            double stop) {
  geometry::write_robot_joints(robot_to_config, q, config);
  geometry::forward_kinematics(model, data, config);
  geometry::check_interference(model, data, geometry::InterferenceOptions{});
  GeometryAnswer a;
  for (Side side : {Side::kRight, Side::kLeft}) {
    const geometry::ArmMassProperties mp = geometry::arm_mass_properties(model, data, side);
    a.mass_kg += mp.mass;
    a.com_m += mp.mass * mp.com;
    for (int k = 0; k < mp.M.rows(); ++k) a.arm_inertia.push_back(mp.M(k, k));
  }
  if (a.mass_kg > 0) a.com_m /= a.mass_kg;
  a.min_distance_m = std::numeric_limits<double>::infinity();
  for (double d : data.min_distance) a.min_distance_m = std::min(a.min_distance_m, d);
  a.interference = a.min_distance_m <= stop;
  return a;
}

}  // namespace ulna::nodes
