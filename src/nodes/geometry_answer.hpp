// ulna — the geometry node's answer to one robot state, as a plain function: the geometric
// model posed at the measured joints, interference between every arm and hand pair, both
// arms' mass properties (docs/distributed.md). The node and its test use this one function.
#pragma once

#include <Eigen/Core>

#include <array>
#include <span>
#include <vector>

#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::nodes {

struct GeometryAnswer {
  double mass_kg = 0.0;                             ///< both arms
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();  ///< their centre of mass, in the base frame [m]
  std::vector<double> arm_inertia;                  ///< the diagonal of each arm's joint-space inertia, right then left [kg m^2]
  double min_distance_m = 0.0;                      ///< over every category [m]
  bool interference = false;                        ///< min_distance_m <= the node's stop distance
};

/// Poses `data` at robot joints q (robot order; robot_to_config from
/// GeometryModel::config_indices; `config` holds everything else, e.g. qpos0), checks
/// interference and computes both arms' mass properties. `stop` [m]: at or below it, interference.
GeometryAnswer answer_state(const geometry::GeometryModel& model, geometry::GeometryData& data,
                            std::span<const int> robot_to_config, std::span<double> config, std::span<const double> q,
                            double stop);

}  // namespace ulna::nodes
