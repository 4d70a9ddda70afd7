// The Dex3-1 hand's state as Unitree publishes it now (idl/unitree_hg.idl, docs/unitree.md "The
// Dex3's state and touch"): its CDR layout, field by field, from the IDL alone; and its pressure
// arrays as the G1 model's touch sensors (src/unitree/dex3_touch.hpp).
#include <gtest/gtest.h>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "unitree/dex3_touch.hpp"
#include "unitree_hgPubSubTypes.h"

namespace ulna {
namespace {

using HandState = unitree_hg::msg::dds_::HandState_;

/// The message serialised by Fast CDR (little endian, plain CDR, no encapsulation header).
template <class M>
std::vector<std::uint8_t> serialise(const M& m) {
  std::vector<char> buf(8192, 0);
  eprosima::fastcdr::FastBuffer fb(buf.data(), buf.size());
  eprosima::fastcdr::Cdr cdr(fb, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
  m.serialize(cdr);
  return std::vector<std::uint8_t>(buf.begin(), buf.begin() + static_cast<long>(cdr.getSerializedDataLength()));
}

/// A Dex3's state as it comes: 7 motors, 9 pressure arrays (the sequence length Unitree's
/// unitree_sdk2 example/g1/dex3/dex3_subscribe.cpp reserves), all zero.
HandState dex3_state() {
  HandState h;
  h.motor_state().resize(7);
  h.press_sensor_state().resize(9);
  return h;
}

/// The first byte at which `changed` serialises differently from `base` (-1: none).
long offset_of_change(const HandState& base, const HandState& changed) {
  const auto a = serialise(base), b = serialise(changed);
  if (a.size() != b.size()) return -2;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (a[i] != b[i]) return static_cast<long>(i);
  }
  return -1;
}

// Plain CDR: each field aligned to its own size from the message's start. The motor states'
// sequence (length 4, then 7 MotorState_ of 56 bytes: 4 + 392 = 396), then the pressure arrays'
// (length at 396, then 9 PressSensorState_: 12 + 12 floats, lost, reserve = 104 bytes each, to
// 1336), the IMU (13 floats and a short: 54, to 1390), 2 bytes' pad, power_v 1392, power_a 1396,
// system_v 1400, device_v 1404, error[2] 1408, reserve[2] 1416: 1424 bytes.
TEST(UnitreeTypes, HandStateLayoutFollowsUnitreesCurrentDefinition) {
  const HandState zero = dex3_state();
  EXPECT_EQ(serialise(zero).size(), 1424u);
  HandState c = zero;
  c.press_sensor_state()[0].pressure()[0] = 1.0f;  // 00 00 80 3f: the first non-zero byte is the third
  EXPECT_EQ(offset_of_change(zero, c), 400 + 2) << "the pressure arrays right after the motor states";
  c = zero;
  c.press_sensor_state()[1].pressure()[0] = 1.0f;
  EXPECT_EQ(offset_of_change(zero, c), 400 + 104 + 2) << "104 bytes per array";
  c = zero;
  c.press_sensor_state()[8].temperature()[11] = 1.0f;
  EXPECT_EQ(offset_of_change(zero, c), 400 + 8 * 104 + 48 + 44 + 2);
  c = zero;
  c.imu_state().quaternion()[0] = 1.0f;
  EXPECT_EQ(offset_of_change(zero, c), 1336 + 2) << "the IMU after the pressure arrays";
  c = zero;
  c.power_v(1.0f);
  EXPECT_EQ(offset_of_change(zero, c), 1392 + 2);
  c = zero;
  c.system_v(1.0f);
  EXPECT_EQ(offset_of_change(zero, c), 1400 + 2);
  c = zero;
  c.device_v(1.0f);
  EXPECT_EQ(offset_of_change(zero, c), 1404 + 2);
  c = zero;
  c.error({1, 0});
  EXPECT_EQ(offset_of_change(zero, c), 1408);
  c = zero;
  c.error({0, 1});
  EXPECT_EQ(offset_of_change(zero, c), 1412);
  c = zero;
  c.reserve({0, 1});
  EXPECT_EQ(offset_of_change(zero, c), 1420);
  c = zero;
  c.press_sensor_state()[0].lost(1);
  EXPECT_EQ(offset_of_change(zero, c), 400 + 96);
  c = zero;
  c.press_sensor_state()[0].reserve(1);
  EXPECT_EQ(offset_of_change(zero, c), 400 + 100);
}

/// The G1 model's touch sensors, in models/unitree_g1/g1.xml's order.
RobotInfo g1_touch() {
  RobotInfo info;
  info.touch_sensors = {"right_thumb_touch", "right_index_touch", "right_middle_touch", "right_palm_touch",
                        "left_thumb_touch",  "left_index_touch",  "left_middle_touch",  "left_palm_touch"};
  return info;
}

TEST(UnitreeDex3Touch, EachHandsPadsAreTheModelsTouchSensorsOfThatSide) {
  const RobotInfo info = g1_touch();
  const auto right = unitree::dex3_touch_slots(info, 1), left = unitree::dex3_touch_slots(info, 0);
  using unitree::Dex3Pad;
  EXPECT_EQ(right.slot[static_cast<int>(Dex3Pad::kThumb)], 0);
  EXPECT_EQ(right.slot[static_cast<int>(Dex3Pad::kIndex)], 1);
  EXPECT_EQ(right.slot[static_cast<int>(Dex3Pad::kMiddle)], 2);
  EXPECT_EQ(right.slot[static_cast<int>(Dex3Pad::kPalm)], 3);
  EXPECT_EQ(left.slot[static_cast<int>(Dex3Pad::kThumb)], 4);
  EXPECT_EQ(left.slot[static_cast<int>(Dex3Pad::kPalm)], 7);
  EXPECT_EQ(left.slot[static_cast<int>(Dex3Pad::kNone)], -1);
  RobotInfo none;  // a model without touch sensors: nothing to fill
  EXPECT_EQ(unitree::dex3_touch_slots(none, 1).slot[static_cast<int>(Dex3Pad::kIndex)], -1);
}

TEST(UnitreeDex3Touch, AKnownTaxelBecomesThatFingersForce) {
  const RobotInfo info = g1_touch();
  const unitree::Dex3TouchConfig c;  // 1e-5 N per unit; array 4 on the index finger
  std::vector<float> p(9 * 12, 0.0f);
  p[4 * 12 + 5] = 500000.0f;
  p[4 * 12 + 6] = 100000.0f;  // the same array: its taxels add up
  p[5 * 12 + 0] = 200000.0f;  // the index finger's other array
  std::vector<double> touch(8, -1.0);
  EXPECT_EQ(unitree::dex3_touch(p, 9, c, unitree::dex3_touch_slots(info, 1), touch), 0);
  EXPECT_DOUBLE_EQ(touch[1], 1e-5 * 800000.0) << "right index";
  EXPECT_EQ(touch[0], 0.0) << "right thumb: no contact is zero, not the last value";
  EXPECT_EQ(touch[2], 0.0);
  EXPECT_EQ(touch[3], 0.0);
  for (int i = 4; i < 8; ++i) EXPECT_EQ(touch[i], -1.0) << "the left hand's sensors are not this state's";
  unitree::Dex3TouchConfig scaled = c;
  scaled.pressure_scale = 2e-5;
  unitree::dex3_touch(p, 9, scaled, unitree::dex3_touch_slots(info, 1), touch);
  EXPECT_DOUBLE_EQ(touch[1], 2e-5 * 800000.0) << "the scale is the configured one";
}

TEST(UnitreeDex3Touch, NonFiniteOrOutOfRangePressureIsRejectedAndCounted) {
  const RobotInfo info = g1_touch();
  const unitree::Dex3TouchConfig c;
  std::vector<float> p(9 * 12, 0.0f);
  p[2 * 12 + 0] = std::numeric_limits<float>::quiet_NaN();  // the middle finger's
  p[2 * 12 + 1] = std::numeric_limits<float>::infinity();
  p[2 * 12 + 2] = -1.0f;
  p[2 * 12 + 3] = 2e7f;       // above pressure_max
  p[2 * 12 + 4] = 300000.0f;  // a valid one beside them still counts
  std::vector<double> touch(8, 0.0);
  EXPECT_EQ(unitree::dex3_touch(p, 9, c, unitree::dex3_touch_slots(info, 0), touch), 4);
  EXPECT_DOUBLE_EQ(touch[6], 3.0) << "left middle: only the valid taxel";
  EXPECT_TRUE(std::isfinite(touch[6]));
}

TEST(UnitreeDex3Touch, FewerArraysThanPadsLeaveTheRestAtZero) {
  const RobotInfo info = g1_touch();
  const unitree::Dex3TouchConfig c;
  std::vector<float> p(9 * 12, 100000.0f);  // beyond the 2 arrays the state has: not read
  std::vector<double> touch(8, 5.0);
  EXPECT_EQ(unitree::dex3_touch(p, 2, c, unitree::dex3_touch_slots(info, 1), touch), 0);
  EXPECT_DOUBLE_EQ(touch[0], 1e-5 * 24 * 100000.0) << "the thumb's two arrays";
  EXPECT_EQ(touch[1], 0.0);
  EXPECT_EQ(touch[3], 0.0);
}

}  // namespace
}  // namespace ulna
