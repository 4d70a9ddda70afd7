#include "ulna/robot.hpp"

namespace ulna {

int RobotInfo::joint_index(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int RobotInfo::touch_index(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < touch_sensors.size(); ++i) {
    if (touch_sensors[i] == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace ulna
