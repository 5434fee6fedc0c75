#include "ftsmc/canopen/pdo_map.hpp"

#include "ftsmc/quantize.hpp"

namespace ftsmc::canopen {

namespace {
DecodeStatus check(const CanFrame& f, uint32_t id, uint8_t dlc) {
  if (f.flags != 0) return DecodeStatus::kBadFlags;
  if (f.id != id) return DecodeStatus::kWrongId;
  if (f.dlc != dlc) return DecodeStatus::kWrongDlc;
  return DecodeStatus::kOk;
}
}  // namespace

CanFrame encode_tpdo1(uint8_t node, const FeedbackPdo& p) {
  CanFrame f;
  f.id = cob_id(kCobTpdo1, node);
  f.dlc = 8;
  put_u32(&f.data[0], static_cast<uint32_t>(p.position_counts));
  put_u32(&f.data[4], static_cast<uint32_t>(p.velocity_raw));
  return f;
}

DecodeStatus decode_tpdo1(const CanFrame& f, uint8_t node, FeedbackPdo& p) {
  const DecodeStatus s = check(f, cob_id(kCobTpdo1, node), 8);
  if (s != DecodeStatus::kOk) return s;
  // uint32 -> int32 is modular (well defined since C++20, implementation-
  // defined but two's complement on every target of ours before).
  p.position_counts = static_cast<int32_t>(get_u32(&f.data[0]));
  p.velocity_raw = static_cast<int32_t>(get_u32(&f.data[4]));
  return DecodeStatus::kOk;
}

CanFrame encode_tpdo2(uint8_t node, uint16_t statusword) {
  CanFrame f;
  f.id = cob_id(kCobTpdo2, node);
  f.dlc = 2;
  put_u16(&f.data[0], statusword);
  return f;
}

CanFrame encode_rpdo1(uint8_t node, const CommandPdo& p) {
  CanFrame f;
  f.id = cob_id(kCobRpdo1, node);
  f.dlc = 4;
  put_u16(&f.data[0], static_cast<uint16_t>(p.torque_raw));
  put_u16(&f.data[2], p.controlword);
  return f;
}

DecodeStatus decode_rpdo1(const CanFrame& f, uint8_t node, CommandPdo& p) {
  const DecodeStatus s = check(f, cob_id(kCobRpdo1, node), 4);
  if (s != DecodeStatus::kOk) return s;
  p.torque_raw = static_cast<int16_t>(get_u16(&f.data[0]));
  p.controlword = get_u16(&f.data[2]);
  return DecodeStatus::kOk;
}

bool torque_to_raw(float torque_Nm, const WireUnits& w, int16_t& raw) {
  int32_t wide = 0;
  if (!to_fixed(torque_Nm, w.torque_lsb_Nm, wide)) {
    raw = 0;
    return false;
  }
  if (wide > INT16_MAX) wide = INT16_MAX;
  if (wide < INT16_MIN) wide = INT16_MIN;
  raw = static_cast<int16_t>(wide);
  return true;
}

}  // namespace ftsmc::canopen
