#include "unitree/crc.hpp"

#include <array>
#include <cstring>

namespace ulna::unitree {
namespace {

// The messages as Unitree's SDK lays them out in memory for the CRC (their motor_crc.h):
// ordinary C structs, natural alignment; value-initialised, so the padding is zero.
struct HgMotorCmd {
  std::uint8_t mode;
  float q, dq, tau, kp, kd;
  std::uint32_t reserve;
};
struct HgLowCmd {
  std::uint8_t mode_pr, mode_machine;
  std::array<HgMotorCmd, 35> motor_cmd;
  std::array<std::uint32_t, 4> reserve;
  std::uint32_t crc;
};
struct HgImu {
  std::array<float, 4> quaternion;
  std::array<float, 3> gyroscope, accelerometer, rpy;
  std::int16_t temperature;
};
struct HgMotorState {
  std::uint8_t mode;
  float q, dq, ddq, tau_est;
  std::array<std::int16_t, 2> temperature;
  float vol;
  std::array<std::uint32_t, 2> sensor;
  std::uint32_t motorstate;
  std::array<std::uint32_t, 4> reserve;
};
struct HgLowState {
  std::array<std::uint32_t, 2> version;
  std::uint8_t mode_pr, mode_machine;
  std::uint32_t tick;
  HgImu imu_state;
  std::array<HgMotorState, 35> motor_state;
  std::array<std::uint8_t, 40> wireless_remote;
  std::array<std::uint32_t, 4> reserve;
  std::uint32_t crc;
};
struct GoMotorCmd {
  std::uint8_t mode;
  float q, dq, tau, kp, kd;
  std::array<std::uint32_t, 3> reserve;
};
struct GoBmsCmd {
  std::uint8_t off;
  std::array<std::uint8_t, 3> reserve;
};
struct GoLowCmd {
  std::array<std::uint8_t, 2> head;
  std::uint8_t level_flag, frame_reserve;
  std::array<std::uint32_t, 2> sn, version;
  std::uint16_t bandwidth;
  std::array<GoMotorCmd, 20> motor_cmd;
  GoBmsCmd bms_cmd;
  std::array<std::uint8_t, 40> wireless_remote;
  std::array<std::uint8_t, 12> led;
  std::array<std::uint8_t, 2> fan;
  std::uint8_t gpio;
  std::uint32_t reserve;
  std::uint32_t crc;
};
struct GoImu {
  std::array<float, 4> quaternion;
  std::array<float, 3> gyroscope, accelerometer, rpy;
  std::int8_t temperature;
};
struct GoMotorState {
  std::uint8_t mode;
  float q, dq, ddq, tau_est, q_raw, dq_raw, ddq_raw;
  std::int8_t temperature;
  std::uint32_t lost;
  std::array<std::uint32_t, 2> reserve;
};
struct GoBmsState {
  std::uint8_t version_high, version_low, status, soc;
  std::int32_t current;
  std::uint16_t cycle;
  std::array<std::int8_t, 2> bq_ntc, mcu_ntc;
  std::array<std::uint16_t, 15> cell_vol;
};
struct GoLowState {
  std::array<std::uint8_t, 2> head;
  std::uint8_t level_flag, frame_reserve;
  std::array<std::uint32_t, 2> sn, version;
  std::uint16_t bandwidth;
  GoImu imu_state;
  std::array<GoMotorState, 20> motor_state;
  GoBmsState bms_state;
  std::array<std::int16_t, 4> foot_force, foot_force_est;
  std::uint32_t tick;
  std::array<std::uint8_t, 40> wireless_remote;
  std::uint8_t bit_flag;
  float adc_reel;
  std::int8_t temperature_ntc1, temperature_ntc2;
  float power_v, power_a;
  std::array<std::uint16_t, 4> fan_frequency;
  std::uint32_t reserve;
  std::uint32_t crc;
};
static_assert(sizeof(HgLowCmd) == kHgLowCmdBytes && sizeof(HgLowState) == kHgLowStateBytes &&
                  sizeof(GoLowCmd) == kGoLowCmdBytes && sizeof(GoLowState) == kGoLowStateBytes,
              "the SDK's layout (docs/unitree.md)");

/// Every byte zero, the padding too, as the SDK's struct is before its fields are set: a
/// value-initialised aggregate (`Raw raw{}`) or an assigned temporary need not zero the padding,
/// and under ASan's -O1 it was not (a tenth of H1's commands and states had a wrong CRC).
template <class Raw>
void zero(Raw& raw) noexcept {
  std::memset(static_cast<void*>(&raw), 0, sizeof(Raw));
}

/// A motor command's fields (hg and go name them alike) into the SDK's struct, one by one.
template <class Msg, class Raw>
void copy_motor_cmd(const Msg& c, Raw& r) noexcept {
  r.mode = c.mode();
  r.q = c.q();
  r.dq = c.dq();
  r.tau = c.tau();
  r.kp = c.kp();
  r.kd = c.kd();
  r.reserve = c.reserve();
}

/// The IMU's fields (hg and go alike) into the SDK's struct.
template <class Msg, class Raw>
void copy_imu(const Msg& imu, Raw& r) noexcept {
  r.quaternion = imu.quaternion();
  r.gyroscope = imu.gyroscope();
  r.accelerometer = imu.accelerometer();
  r.rpy = imu.rpy();
  r.temperature = imu.temperature();
}

/// CRC over the struct's words but the last (the crc field).
template <class Raw>
std::uint32_t crc_of(const Raw& raw) noexcept {
  std::array<std::uint32_t, sizeof(Raw) / 4> words{};
  std::memcpy(words.data(), &raw, sizeof(Raw));
  return crc32_core(words.data(), words.size() - 1);
}

}  // namespace

namespace {

/// One step of Unitree's loop per data bit, MSB first: shift (the polynomial if the top bit
/// falls out), then the polynomial again if the data bit is set. Linear in (crc, data), so eight
/// steps are crc' = (crc << 8) ^ kShift[crc >> 24] ^ kData[byte]: two tables of 256.
constexpr std::uint32_t kPoly = 0x04C11DB7u;

constexpr std::uint32_t steps(std::uint32_t crc, std::uint32_t byte, int bits) noexcept {
  for (int b = bits - 1; b >= 0; --b) {
    const bool top = (crc & 0x80000000u) != 0;
    crc <<= 1;
    if (top) crc ^= kPoly;
    if ((byte >> b) & 1u) crc ^= kPoly;
  }
  return crc;
}

struct Tables {
  std::uint32_t shift[256];  // eight steps of (i << 24), no data
  std::uint32_t data[256];   // eight steps from 0 with data byte i
  constexpr Tables() : shift{}, data{} {
    for (std::uint32_t i = 0; i < 256; ++i) {
      shift[i] = steps(i << 24, 0, 8);
      data[i] = steps(0, i, 8);
    }
  }
};
constexpr Tables kTables{};

}  // namespace

std::uint32_t crc32_core(const std::uint32_t* words, std::size_t n) noexcept {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t data = words[i];
    for (int shift = 24; shift >= 0; shift -= 8) {  // the word's bytes, most significant first
      crc = (crc << 8) ^ kTables.shift[crc >> 24] ^ kTables.data[(data >> shift) & 0xFFu];
    }
  }
  return crc;
}

std::uint32_t crc32_core_bitwise(const std::uint32_t* words, std::size_t n) noexcept {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) crc = steps(crc, words[i], 32);
  return crc;
}

std::uint32_t crc(const unitree_hg::msg::dds_::LowCmd_& m) noexcept {
  HgLowCmd raw;
  zero(raw);
  raw.mode_pr = m.mode_pr();
  raw.mode_machine = m.mode_machine();
  for (std::size_t i = 0; i < raw.motor_cmd.size(); ++i) {
    copy_motor_cmd(m.motor_cmd()[i], raw.motor_cmd[i]);
  }
  raw.reserve = m.reserve();
  return crc_of(raw);
}

std::uint32_t crc(const unitree_hg::msg::dds_::LowState_& m) noexcept {
  HgLowState raw;
  zero(raw);
  raw.version = m.version();
  raw.mode_pr = m.mode_pr();
  raw.mode_machine = m.mode_machine();
  raw.tick = m.tick();
  copy_imu(m.imu_state(), raw.imu_state);
  for (std::size_t i = 0; i < raw.motor_state.size(); ++i) {
    const auto& s = m.motor_state()[i];
    HgMotorState& r = raw.motor_state[i];
    r.mode = s.mode();
    r.q = s.q();
    r.dq = s.dq();
    r.ddq = s.ddq();
    r.tau_est = s.tau_est();
    r.temperature = s.temperature();
    r.vol = s.vol();
    r.sensor = s.sensor();
    r.motorstate = s.motorstate();
    r.reserve = s.reserve();
  }
  raw.wireless_remote = m.wireless_remote();
  raw.reserve = m.reserve();
  return crc_of(raw);
}

std::uint32_t crc(const unitree_go::msg::dds_::LowCmd_& m) noexcept {
  GoLowCmd raw;
  zero(raw);
  raw.head = m.head();
  raw.level_flag = m.level_flag();
  raw.frame_reserve = m.frame_reserve();
  raw.sn = m.sn();
  raw.version = m.version();
  raw.bandwidth = m.bandwidth();
  for (std::size_t i = 0; i < raw.motor_cmd.size(); ++i) {
    copy_motor_cmd(m.motor_cmd()[i], raw.motor_cmd[i]);
  }
  raw.bms_cmd.off = m.bms_cmd().off();
  raw.bms_cmd.reserve = m.bms_cmd().reserve();
  raw.wireless_remote = m.wireless_remote();
  raw.led = m.led();
  raw.fan = m.fan();
  raw.gpio = m.gpio();
  raw.reserve = m.reserve();
  return crc_of(raw);
}

std::uint32_t crc(const unitree_go::msg::dds_::LowState_& m) noexcept {
  GoLowState raw;
  zero(raw);
  raw.head = m.head();
  raw.level_flag = m.level_flag();
  raw.frame_reserve = m.frame_reserve();
  raw.sn = m.sn();
  raw.version = m.version();
  raw.bandwidth = m.bandwidth();
  copy_imu(m.imu_state(), raw.imu_state);
  for (std::size_t i = 0; i < raw.motor_state.size(); ++i) {
    const auto& s = m.motor_state()[i];
    GoMotorState& r = raw.motor_state[i];
    r.mode = s.mode();
    r.q = s.q();
    r.dq = s.dq();
    r.ddq = s.ddq();
    r.tau_est = s.tau_est();
    r.q_raw = s.q_raw();
    r.dq_raw = s.dq_raw();
    r.ddq_raw = s.ddq_raw();
    r.temperature = s.temperature();
    r.lost = s.lost();
    r.reserve = s.reserve();
  }
  const auto& b = m.bms_state();
  raw.bms_state.version_high = b.version_high();
  raw.bms_state.version_low = b.version_low();
  raw.bms_state.status = b.status();
  raw.bms_state.soc = b.soc();
  raw.bms_state.current = b.current();
  raw.bms_state.cycle = b.cycle();
  raw.bms_state.bq_ntc = b.bq_ntc();
  raw.bms_state.mcu_ntc = b.mcu_ntc();
  raw.bms_state.cell_vol = b.cell_vol();
  raw.foot_force = m.foot_force();
  raw.foot_force_est = m.foot_force_est();
  raw.tick = m.tick();
  raw.wireless_remote = m.wireless_remote();
  raw.bit_flag = m.bit_flag();
  raw.adc_reel = m.adc_reel();
  raw.temperature_ntc1 = m.temperature_ntc1();
  raw.temperature_ntc2 = m.temperature_ntc2();
  raw.power_v = m.power_v();
  raw.power_a = m.power_a();
  raw.fan_frequency = m.fan_frequency();
  raw.reserve = m.reserve();
  return crc_of(raw);
}

}  // namespace ulna::unitree
