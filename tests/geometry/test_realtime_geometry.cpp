// The geometric simulator's queries are real-time safe: no allocation, no exceptions.
#include <gtest/gtest.h>

#include <random>

#include "support/allocation_counter.hpp"
#include "ulna/geometry/geometry_sim.hpp"
#include "sim/geometry_from_mujoco.hpp"
#include "sim/mujoco_model.hpp"

namespace ulna::geometry {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

static_assert(noexcept(forward_kinematics(std::declval<const GeometryModel&>(), std::declval<GeometryData&>(),
                                          std::declval<std::span<const double>>())));
static_assert(noexcept(check_interference(std::declval<const GeometryModel&>(), std::declval<GeometryData&>(),
                                          std::declval<const InterferenceOptions&>())));
static_assert(noexcept(arm_mass_properties(std::declval<const GeometryModel&>(), std::declval<const GeometryData&>(),
                                           Side::kRight)));

TEST(RealTime, GeometryQueriesAllocateNothing) {
  sim::ModelPtr mj = sim::load_model(std::string(ULNA_MODEL_DIR) + "/scene.xml");
  const GeometryModel model = sim::geometry_model_from_mujoco(mj.get());
  GeometryData data = make_data(model);
  std::mt19937_64 rng(9);
  std::vector<std::vector<double>> confs(200, sim::default_configuration(mj.get()));
  for (auto& q : confs) {
    for (const auto& j : model.joints) q[j.qpos] = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
  }
  double sink = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  test::AllocationScope scope;
  for (const auto& q : confs) {
    forward_kinematics(model, data, q);
    check_interference(model, data, InterferenceOptions{0.05});
    for (Side s : {Side::kRight, Side::kLeft}) {
      sink += arm_mass_properties(model, data, s).M(0, 0);
      sink += arm_coriolis(model, data, s, Vec6::Constant(0.5))[0];
    }
    sink += data.min_distance[0];
  }
  const long allocated = scope.count();
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(allocated, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace ulna::geometry
