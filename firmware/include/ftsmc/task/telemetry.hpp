// Controller telemetry on the bus: two TPDOs of the controller's own node
// (127 by default), what an engineer watches while tuning on real hardware.
// Described in host_sim/controller/ftsmc-controller.eds; decoded by
// host_sim/scripts/telemetry-plot and by Wireshark as PDO1/PDO2 (tx) of node 127.
//
//   TPDO1 0x180 + own node, 8 bytes, every `divider` completed cycles from the
//   first (k % divider == 0 while no cycle is skipped):
//     u8  phase (law::Phase: 1 TVSMC with alpha, 2 TVSMC, 3 NTSMC)
//     i16 S of joint 1, i16 S of joint 2: the active sliding variable,
//         kTelemetrySLsb (1e-3) per LSB, saturated to int16
//     u16 time to tf [ms], saturated (0 after tf; in service mode the active
//         move's, 0 unless moving)
//     u8  bus state | motion state << 4: bits 0..3 hal::BusState (0 error
//         active .. 3 bus off), bits 4..7 motion::MotionState (the
//         statusword of 0x2001:1; 0 idle outside service mode)
//   TPDO2 0x280 + own node, 8 bytes, every `divider` completed cycles, half a
//   divider later (k % divider == divider / 2), and at once when a fault latches:
//     u8  fault code (TaskFault), u8 fault node (0 = none / not node specific)
//     u16 feedback age [us]: SYNC sent -> both drives' feedback complete, saturated
//     u16 late cycles, u16 incomplete cycles (saturating counters since the start)
// Two frames per `divider` cycles: 2 x 135 bit / divider on top of the
// cyclic set (bus_load.hpp), 270 / divider bit per cycle
// (ControlConfig::telemetry_divider holds the default).
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/math.hpp"

namespace ftsmc::task {

constexpr float kTelemetrySLsb = 1e-3f;
constexpr uint32_t kTelemetryDefaultDivider = 20;

struct TelemetryCycle {
  law::Phase phase = law::Phase::kDisarmed;
  Vec2 s;
  float time_to_tf_s = 0.0f;
  hal::BusState bus = hal::BusState::kErrorActive;
  uint8_t motion_state = 0;  // motion::MotionState; 0..7
};

// Byte 7 of the cycle frame: both fit a nibble (BusState 0..3, MotionState 0..7).
constexpr uint8_t kTelemetryMotionStateShift = 4;
inline uint8_t telemetry_bus_and_state(hal::BusState bus, uint8_t motion_state) {
  return static_cast<uint8_t>((static_cast<uint8_t>(bus) & 0x0Fu) |
                              ((motion_state & 0x0Fu) << kTelemetryMotionStateShift));
}

struct TelemetryStatus {
  uint8_t fault_code = 0;
  uint8_t fault_node = 0;
  uint64_t feedback_age_us = 0;
  uint32_t late_cycles = 0;
  uint32_t incomplete_cycles = 0;  // cycles that ended without both drives' feedback
};

inline int16_t telemetry_s_raw(float s) {
  if (!is_finite(s)) return 0;  // a non-finite S never reaches the law's output either
  const float x = s / kTelemetrySLsb;
  if (x >= 32767.0f) return 32767;
  if (x <= -32768.0f) return -32768;
  return static_cast<int16_t>(x < 0.0f ? x - 0.5f : x + 0.5f);
}

inline uint16_t sat_u16(uint64_t v) { return v > 0xFFFFu ? uint16_t{0xFFFF} : static_cast<uint16_t>(v); }

inline hal::CanFrame encode_telemetry_cycle(uint8_t own_node, const TelemetryCycle& t) {
  hal::CanFrame f;
  f.id = canopen::cob_id(canopen::kCobTpdo1, own_node);
  f.dlc = 8;
  f.data[0] = static_cast<uint8_t>(t.phase);
  canopen::put_u16(&f.data[1], static_cast<uint16_t>(telemetry_s_raw(t.s[0])));
  canopen::put_u16(&f.data[3], static_cast<uint16_t>(telemetry_s_raw(t.s[1])));
  float ms = t.time_to_tf_s * 1000.0f;
  if (!is_finite(ms) || ms < 0.0f) ms = 0.0f;
  f.data[5] = 0;
  canopen::put_u16(&f.data[5], ms >= 65535.0f ? uint16_t{0xFFFF} : static_cast<uint16_t>(ms + 0.5f));
  f.data[7] = telemetry_bus_and_state(t.bus, t.motion_state);
  return f;
}

inline hal::CanFrame encode_telemetry_status(uint8_t own_node, const TelemetryStatus& t) {
  hal::CanFrame f;
  f.id = canopen::cob_id(canopen::kCobTpdo2, own_node);
  f.dlc = 8;
  f.data[0] = t.fault_code;
  f.data[1] = t.fault_node;
  canopen::put_u16(&f.data[2], sat_u16(t.feedback_age_us));
  canopen::put_u16(&f.data[4], sat_u16(t.late_cycles));
  canopen::put_u16(&f.data[6], sat_u16(t.incomplete_cycles));
  return f;
}

}  // namespace ftsmc::task
