/* Unitree's CRC-32 of the hg low-level messages, in C, for the Cyclone DDS test programs
 * (cyclone_robot.c, cyclone_client.c, cyclone_humanoid.c; go: with ULNA_UNITREE_GO): written here from the algorithm, apart from ulna's
 * (src/unitree/crc.cpp), so that each side checks the other. */
#pragma once

#include <stdint.h>
#include <string.h>

#include "unitree_hg.h"

/* Unitree's crc32_core: polynomial 0x04C11DB7, initial 0xFFFFFFFF, MSB first, no final XOR. */
static inline uint32_t crc32_core(const uint32_t* p, size_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; i++) {
    uint32_t bit = 0x80000000u;
    for (int b = 0; b < 32; b++) {
      if (crc & 0x80000000u) {
        crc = (crc << 1) ^ 0x04C11DB7u;
      } else {
        crc <<= 1;
      }
      if (p[i] & bit) crc ^= 0x04C11DB7u;
      bit >>= 1;
    }
  }
  return crc;
}

/* ... over a struct's bytes as 32-bit words, all but the last (copied: not read through a
 * uint32_t pointer, which the optimiser may assume cannot alias the struct's floats) */
static inline uint32_t crc32_words(const void* bytes, size_t size) {
  uint32_t words[1024];
  const size_t n = size / 4 < 1024 ? size / 4 : 1024;
  memcpy(words, bytes, 4 * n);
  return crc32_core(words, n - 1);
}

static inline uint32_t cmd_crc(const unitree_hg_msg_dds__LowCmd_* m) {
  unitree_hg_msg_dds__LowCmd_ raw;
  memset(&raw, 0, sizeof raw); /* padding zero, as the SDK's value-initialised struct */
  raw.mode_pr = m->mode_pr;
  raw.mode_machine = m->mode_machine;
  for (int i = 0; i < 35; i++) {
    raw.motor_cmd[i].mode = m->motor_cmd[i].mode;
    raw.motor_cmd[i].q = m->motor_cmd[i].q;
    raw.motor_cmd[i].dq = m->motor_cmd[i].dq;
    raw.motor_cmd[i].tau = m->motor_cmd[i].tau;
    raw.motor_cmd[i].kp = m->motor_cmd[i].kp;
    raw.motor_cmd[i].kd = m->motor_cmd[i].kd;
    raw.motor_cmd[i].reserve = m->motor_cmd[i].reserve;
  }
  memcpy(raw.reserve, m->reserve, sizeof raw.reserve);
  return crc32_words(&raw, sizeof raw);
}

static inline uint32_t state_crc(const unitree_hg_msg_dds__LowState_* s) {
  /* the state is built zeroed and filled field by field: its bytes are the SDK's struct */
  return crc32_words(s, sizeof *s);
}

/* ... of a state received (its padding is not ours to trust): copied field by field first */
static inline uint32_t received_state_crc(const unitree_hg_msg_dds__LowState_* s) {
  unitree_hg_msg_dds__LowState_ raw;
  memset(&raw, 0, sizeof raw);
  memcpy(raw.version, s->version, sizeof raw.version);
  raw.mode_pr = s->mode_pr;
  raw.mode_machine = s->mode_machine;
  raw.tick = s->tick;
  memcpy(raw.imu_state.quaternion, s->imu_state.quaternion, sizeof raw.imu_state.quaternion);
  memcpy(raw.imu_state.gyroscope, s->imu_state.gyroscope, sizeof raw.imu_state.gyroscope);
  memcpy(raw.imu_state.accelerometer, s->imu_state.accelerometer, sizeof raw.imu_state.accelerometer);
  memcpy(raw.imu_state.rpy, s->imu_state.rpy, sizeof raw.imu_state.rpy);
  raw.imu_state.temperature = s->imu_state.temperature;
  for (int i = 0; i < 35; i++) {
    raw.motor_state[i].mode = s->motor_state[i].mode;
    raw.motor_state[i].q = s->motor_state[i].q;
    raw.motor_state[i].dq = s->motor_state[i].dq;
    raw.motor_state[i].ddq = s->motor_state[i].ddq;
    raw.motor_state[i].tau_est = s->motor_state[i].tau_est;
    memcpy(raw.motor_state[i].temperature, s->motor_state[i].temperature, sizeof raw.motor_state[i].temperature);
    raw.motor_state[i].vol = s->motor_state[i].vol;
    memcpy(raw.motor_state[i].sensor, s->motor_state[i].sensor, sizeof raw.motor_state[i].sensor);
    raw.motor_state[i].motorstate = s->motor_state[i].motorstate;
    memcpy(raw.motor_state[i].reserve, s->motor_state[i].reserve, sizeof raw.motor_state[i].reserve);
  }
  memcpy(raw.wireless_remote, s->wireless_remote, sizeof raw.wireless_remote);
  memcpy(raw.reserve, s->reserve, sizeof raw.reserve);
  return crc32_words(&raw, sizeof raw);
}

#ifdef ULNA_UNITREE_GO
#include "unitree_go.h"

/* H1's (unitree_go) command, copied field by field into a zeroed struct (padding zero) */
static inline uint32_t go_cmd_crc(const unitree_go_msg_dds__LowCmd_* m) {
  unitree_go_msg_dds__LowCmd_ raw;
  memset(&raw, 0, sizeof raw);
  memcpy(raw.head, m->head, sizeof raw.head);
  raw.level_flag = m->level_flag;
  raw.frame_reserve = m->frame_reserve;
  memcpy(raw.sn, m->sn, sizeof raw.sn);
  memcpy(raw.version, m->version, sizeof raw.version);
  raw.bandwidth = m->bandwidth;
  for (int i = 0; i < 20; i++) {
    raw.motor_cmd[i].mode = m->motor_cmd[i].mode;
    raw.motor_cmd[i].q = m->motor_cmd[i].q;
    raw.motor_cmd[i].dq = m->motor_cmd[i].dq;
    raw.motor_cmd[i].tau = m->motor_cmd[i].tau;
    raw.motor_cmd[i].kp = m->motor_cmd[i].kp;
    raw.motor_cmd[i].kd = m->motor_cmd[i].kd;
    memcpy(raw.motor_cmd[i].reserve, m->motor_cmd[i].reserve, sizeof raw.motor_cmd[i].reserve);
  }
  raw.bms_cmd.off = m->bms_cmd.off;
  memcpy(raw.bms_cmd.reserve, m->bms_cmd.reserve, sizeof raw.bms_cmd.reserve);
  memcpy(raw.wireless_remote, m->wireless_remote, sizeof raw.wireless_remote);
  memcpy(raw.led, m->led, sizeof raw.led);
  memcpy(raw.fan, m->fan, sizeof raw.fan);
  raw.gpio = m->gpio;
  raw.reserve = m->reserve;
  return crc32_words(&raw, sizeof raw);
}
#endif
