#include "sim/robot_context.hpp"

#include "sim/geometry_from_mujoco.hpp"

namespace ulna::sim {

RobotContext load_robot(const std::string& model_path) {
  RobotContext c;
  c.model_path = model_path.empty() ? default_model_path() : model_path;
  c.model = load_model(c.model_path);
  const mjModel* m = c.model.get();
  try {
    c.info = robot_joints(m).info;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(c.model_path + ": " + e.what());
  }
  c.info.control_period = 0.001;
  c.geometry = geometry_model_from_mujoco(m);
  c.config0 = default_configuration(m);
  c.robot_to_config = c.geometry.config_indices(c.info.joints);
  c.arm_models = {arm_model(m, Side::kRight), arm_model(m, Side::kLeft)};
  c.arms = {c.arm_models[0].params, c.arm_models[1].params};
  return c;
}

control::ControlSetup RobotContext::control_setup() const { return control::make_setup(info, geometry, arms, config0); }

}  // namespace ulna::sim
