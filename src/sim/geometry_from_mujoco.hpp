// ulna — the geometric simulator's model, read from the same MJCF as the simulated robot.
#pragma once

#include <mujoco/mujoco.h>

#include "ulna/geometry/geometry_sim.hpp"

namespace ulna::sim {

/// Builds the geometric model of the robot (the torso's subtree) from a MuJoCo model:
/// joint tree, collision geoms (spheres, capsules, boxes), masses and inertias, and the
/// geom pairs to check — those MuJoCo itself would collide (contype/conaffinity, no
/// parent-child pairs except against world-fixed bodies, no <exclude> pairs), by category,
/// minus pairs that overlap in every one of `always_touching_samples` random
/// configurations. Throws std::runtime_error for what it cannot represent.
geometry::GeometryModel geometry_model_from_mujoco(const mjModel* m, int always_touching_samples = 64);

/// A configuration vector (m->nq) at the model's qpos0 with the named robot joints set.
std::vector<double> default_configuration(const mjModel* m);

}  // namespace ulna::sim
