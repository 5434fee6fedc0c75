// ftsmc's fixed PDO mapping (host_sim/drive_sim/ftsmc-drive.eds) and the
// conversions between wire integers and SI floats on the controller side.
//
//   TPDO1 0x180 + node, 8 bytes, synchronous (transmission type 1):
//     [0x6064 position actual value int32 counts, 0x606C velocity actual int32 1e-4 rad/s]
//   RPDO1 0x200 + node, 4 bytes, synchronous (transmission type 1):
//     [0x6071 target torque int16 per mille of 0x6076, 0x6040 controlword uint16]
//   TPDO2 0x280 + node, 2 bytes, synchronous (transmission type 1):
//     [0x6041 statusword uint16], sampled at the same SYNC as TPDO1
//   SYNC  0x080, 0 bytes.
//   Waypoint RPDO 0x200 + controller node (service mode), 8 bytes, taken on
//   the controller's next cycle (transmission type 0xFE):
//     [t UNSIGNED32 us since the waypoints start, q1 INTEGER16, q2 INTEGER16
//      in 2^-13 rad (+-4 rad)]
//
// Synchronous semantics: at SYNC k the drive samples its feedback (sent in
// TPDO1) and applies the target torque received since SYNC k-1.
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/math.hpp"
#include "ftsmc/quantize.hpp"
#include "ftsmc/wire_units.hpp"

namespace ftsmc::canopen {

struct FeedbackPdo {
  int32_t position_counts = 0;
  int32_t velocity_raw = 0;  // WireUnits::velocity_lsb_radps per LSB
};

struct CommandPdo {
  int16_t torque_raw = 0;    // WireUnits::torque_lsb_Nm per LSB
  uint16_t controlword = 0;
};

CanFrame encode_tpdo1(uint8_t node, const FeedbackPdo& p);
DecodeStatus decode_tpdo1(const CanFrame& f, uint8_t node, FeedbackPdo& p);
CanFrame encode_tpdo2(uint8_t node, uint16_t statusword);
// Inline: decoded twice per control cycle.
inline DecodeStatus decode_tpdo2(const CanFrame& f, uint8_t node, uint16_t& statusword) {
  if (f.flags != 0) return DecodeStatus::kBadFlags;
  if (f.id != cob_id(kCobTpdo2, node)) return DecodeStatus::kWrongId;
  if (f.dlc != 2) return DecodeStatus::kWrongDlc;
  statusword = get_u16(&f.data[0]);
  return DecodeStatus::kOk;
}
CanFrame encode_rpdo1(uint8_t node, const CommandPdo& p);
DecodeStatus decode_rpdo1(const CanFrame& f, uint8_t node, CommandPdo& p);

struct WaypointPdo {
  uint32_t t_us = 0;        // since the waypoints start
  int16_t q_raw[2] = {0, 0};  // kWaypointQLsb_rad per LSB
};

constexpr float kWaypointQLsb_rad = 1.0f / 8192.0f;  // 2^-13: int16 spans +-4 rad
// The latest time a waypoint may carry: motion's kMaxTf_s (1000 s), beyond
// which float time no longer resolves a 1 kHz cycle well.
constexpr uint32_t kWaypointMaxT_us = 1000000000u;

// Inline: only a task built with service mode uses them, so the library
// (and an image without service mode) carries no code for them.
inline CanFrame encode_waypoint_rpdo(uint8_t node, const WaypointPdo& p) {
  CanFrame f;
  f.id = cob_id(kCobRpdo1, node);
  f.dlc = 8;
  put_u32(&f.data[0], p.t_us);
  put_u16(&f.data[4], static_cast<uint16_t>(p.q_raw[0]));
  put_u16(&f.data[6], static_cast<uint16_t>(p.q_raw[1]));
  return f;
}
// kBadFlags (RTR, extended, error), kWrongId, kWrongDlc (not 8 bytes),
// kBadValue (t above kWaypointMaxT_us); p is written only on kOk.
inline DecodeStatus decode_waypoint_rpdo(const CanFrame& f, uint8_t node, WaypointPdo& p) {
  if (f.flags != 0) return DecodeStatus::kBadFlags;
  if (f.id != cob_id(kCobRpdo1, node)) return DecodeStatus::kWrongId;
  if (f.dlc != 8) return DecodeStatus::kWrongDlc;
  const uint32_t t_us = get_u32(&f.data[0]);
  if (t_us > kWaypointMaxT_us) return DecodeStatus::kBadValue;
  p.t_us = t_us;
  p.q_raw[0] = static_cast<int16_t>(get_u16(&f.data[4]));
  p.q_raw[1] = static_cast<int16_t>(get_u16(&f.data[6]));
  return DecodeStatus::kOk;
}

// Wire -> SI (controller side). Always finite: an int32 times a finite lsb.
// ftsmc-sim decodes with these same two functions (bit-identical inputs).
inline float position_rad(int32_t counts, const WireUnits& w) {
  return from_fixed(counts, counts_lsb_rad(w.encoder_cpr));
}
inline float velocity_radps(int32_t raw, const WireUnits& w) {
  return from_fixed(raw, w.velocity_lsb_radps);
}

// SI -> wire: to_fixed() rounding, saturated to int16. A non-finite torque
// becomes 0 (the safe output) and the function returns false.
bool torque_to_raw(float torque_Nm, const WireUnits& w, int16_t& raw);

}  // namespace ftsmc::canopen

