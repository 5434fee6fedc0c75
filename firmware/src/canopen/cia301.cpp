#include "ftsmc/canopen/cia301.hpp"

namespace ftsmc::canopen {

const char* to_string(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kWrongId: return "wrong_id";
    case DecodeStatus::kWrongDlc: return "wrong_dlc";
    case DecodeStatus::kBadFlags: return "bad_flags";
    case DecodeStatus::kBadValue: return "bad_value";
    case DecodeStatus::kUnsupported: return "unsupported";
  }
  return "unknown";
}

const char* to_string(NmtState s) {
  switch (s) {
    case NmtState::kBootUp: return "boot_up";
    case NmtState::kStopped: return "stopped";
    case NmtState::kOperational: return "operational";
    case NmtState::kPreOperational: return "pre_operational";
  }
  return "unknown";
}

namespace {

CanFrame make(uint32_t id, uint8_t dlc) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

// Common checks: a standard data frame with exactly this id and dlc.
DecodeStatus check(const CanFrame& f, uint32_t id, uint8_t dlc) {
  if (f.flags != 0) return DecodeStatus::kBadFlags;
  if (f.id != id) return DecodeStatus::kWrongId;
  if (f.dlc != dlc) return DecodeStatus::kWrongDlc;
  return DecodeStatus::kOk;
}

bool nmt_command_valid(uint8_t c) {
  return c == 0x01 || c == 0x02 || c == 0x80 || c == 0x81 || c == 0x82;
}

bool nmt_state_valid(uint8_t s) { return s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F; }

CanFrame sdo_frame(uint32_t id, uint8_t cmd, uint16_t index, uint8_t subindex, uint32_t value) {
  CanFrame f = make(id, 8);
  f.data[0] = cmd;
  put_u16(&f.data[1], index);
  f.data[3] = subindex;
  put_u32(&f.data[4], value);
  return f;
}

uint32_t mask_bytes(uint32_t v, uint8_t size) {
  return size >= 4 ? v : (v & ((1u << (8u * size)) - 1u));
}

}  // namespace

CanFrame encode_nmt(NmtCommand cmd, uint8_t node) {
  CanFrame f = make(kCobNmt, 2);
  f.data[0] = static_cast<uint8_t>(cmd);
  f.data[1] = node;
  return f;
}

DecodeStatus decode_nmt(const CanFrame& f, NmtCommand& cmd, uint8_t& node) {
  const DecodeStatus s = check(f, kCobNmt, 2);
  if (s != DecodeStatus::kOk) return s;
  if (!nmt_command_valid(f.data[0])) return DecodeStatus::kBadValue;
  if (f.data[1] > kMaxNodeId) return DecodeStatus::kBadValue;
  cmd = static_cast<NmtCommand>(f.data[0]);
  node = f.data[1];
  return DecodeStatus::kOk;
}

CanFrame encode_sync() { return make(kCobSync, 0); }
DecodeStatus decode_sync(const CanFrame& f) { return check(f, kCobSync, 0); }
DecodeStatus decode_sync_any(const CanFrame& f, uint8_t& counter) {
  if (f.flags != 0) return DecodeStatus::kBadFlags;
  if (f.id != kCobSync) return DecodeStatus::kWrongId;
  if (f.dlc == 0) {
    counter = 0;
    return DecodeStatus::kOk;
  }
  if (f.dlc != 1) return DecodeStatus::kWrongDlc;
  if (f.data[0] == 0) return DecodeStatus::kBadValue;
  counter = f.data[0];
  return DecodeStatus::kOk;
}

CanFrame encode_heartbeat(uint8_t node, NmtState state) {
  CanFrame f = make(cob_id(kCobHeartbeat, node), 1);
  f.data[0] = static_cast<uint8_t>(state);
  return f;
}

DecodeStatus decode_heartbeat(const CanFrame& f, uint8_t& node, NmtState& state) {
  if (f.flags != 0) return DecodeStatus::kBadFlags;
  if (f.id < kCobHeartbeat + kMinNodeId || f.id > kCobHeartbeat + kMaxNodeId) {
    return DecodeStatus::kWrongId;
  }
  if (f.dlc != 1) return DecodeStatus::kWrongDlc;
  // Bit 7 is the node-guarding toggle bit; heartbeats send it as 0.
  if (!nmt_state_valid(f.data[0])) return DecodeStatus::kBadValue;
  node = static_cast<uint8_t>(f.id - kCobHeartbeat);
  state = static_cast<NmtState>(f.data[0]);
  return DecodeStatus::kOk;
}

CanFrame encode_emcy(uint8_t node, const Emcy& e) {
  CanFrame f = make(cob_id(kCobEmcy, node), 8);
  put_u16(&f.data[0], e.error_code);
  f.data[2] = e.error_register;
  for (int i = 0; i < 5; ++i) f.data[3 + i] = e.manufacturer[i];
  return f;
}

DecodeStatus decode_emcy(const CanFrame& f, uint8_t& node, Emcy& e) {
  if (f.flags != 0) return DecodeStatus::kBadFlags;
  if (f.id < kCobEmcy + kMinNodeId || f.id > kCobEmcy + kMaxNodeId) return DecodeStatus::kWrongId;
  if (f.dlc != 8) return DecodeStatus::kWrongDlc;
  node = static_cast<uint8_t>(f.id - kCobEmcy);
  e.error_code = get_u16(&f.data[0]);
  e.error_register = f.data[2];
  for (int i = 0; i < 5; ++i) e.manufacturer[i] = f.data[3 + i];
  return DecodeStatus::kOk;
}

// Command specifiers (CiA 301 7.2.4.3.3 ff.): bits 7..5 ccs/scs, bits 3..2 n
// (4 - size), bit 1 e (expedited), bit 0 s (size indicated).
CanFrame encode_sdo_download(uint8_t node, uint16_t index, uint8_t subindex, uint32_t value,
                             uint8_t size) {
  const uint8_t sz = (size < 1 || size > 4) ? 4 : size;
  const uint8_t cmd = static_cast<uint8_t>(0x20u | ((4u - sz) << 2) | 0x03u);
  return sdo_frame(cob_id(kCobSdoRx, node), cmd, index, subindex, mask_bytes(value, sz));
}

CanFrame encode_sdo_upload_request(uint8_t node, uint16_t index, uint8_t subindex) {
  return sdo_frame(cob_id(kCobSdoRx, node), 0x40, index, subindex, 0);
}

CanFrame encode_sdo_download_response(uint8_t node, uint16_t index, uint8_t subindex) {
  return sdo_frame(cob_id(kCobSdoTx, node), 0x60, index, subindex, 0);
}

CanFrame encode_sdo_upload_response(uint8_t node, uint16_t index, uint8_t subindex,
                                    uint32_t value, uint8_t size) {
  const uint8_t sz = (size < 1 || size > 4) ? 4 : size;
  const uint8_t cmd = static_cast<uint8_t>(0x40u | ((4u - sz) << 2) | 0x03u);
  return sdo_frame(cob_id(kCobSdoTx, node), cmd, index, subindex, mask_bytes(value, sz));
}

CanFrame encode_sdo_abort(uint8_t node, uint32_t cob_base, uint16_t index, uint8_t subindex,
                          uint32_t abort_code) {
  return sdo_frame(cob_id(cob_base, node), 0x80, index, subindex, abort_code);
}

namespace {

// Shared by request and response decoding: `cs` is the 3-bit command
// specifier after the frame checks.
DecodeStatus decode_sdo_common(const CanFrame& f, uint32_t id, SdoMessage& m, bool request) {
  const DecodeStatus s = check(f, id, 8);
  if (s != DecodeStatus::kOk) return s;
  const uint8_t cmd = f.data[0];
  const uint8_t cs = static_cast<uint8_t>(cmd >> 5);
  SdoMessage out;
  out.index = get_u16(&f.data[1]);
  out.subindex = f.data[3];
  const uint32_t raw = get_u32(&f.data[4]);
  if (cs == 4) {  // abort, both directions
    out.kind = SdoKind::kAbort;
    out.value = raw;
    m = out;
    return DecodeStatus::kOk;
  }
  const bool expedited = (cmd & 0x02u) != 0;
  const bool size_given = (cmd & 0x01u) != 0;
  const uint8_t size = size_given ? static_cast<uint8_t>(4u - ((cmd >> 2) & 0x03u)) : 4;
  if (request) {
    if (cs == 1) {  // initiate download
      if (!expedited) return DecodeStatus::kUnsupported;  // segmented
      out.kind = SdoKind::kDownload;
      out.size = size;
      out.value = mask_bytes(raw, size);
    } else if (cs == 2) {  // initiate upload
      if ((cmd & 0x1Fu) != 0) return DecodeStatus::kBadValue;
      out.kind = SdoKind::kUpload;
    } else if (cs == 5 || cs == 6 || cs == 0 || cs == 3) {
      return DecodeStatus::kUnsupported;  // block transfer, segments
    } else {
      return DecodeStatus::kBadValue;
    }
  } else {
    if (cs == 3) {  // initiate download response
      out.kind = SdoKind::kDownload;
    } else if (cs == 2) {  // initiate upload response
      if (!expedited) return DecodeStatus::kUnsupported;
      out.kind = SdoKind::kUpload;
      out.size = size;
      out.value = mask_bytes(raw, size);
    } else if (cs == 0 || cs == 1 || cs == 5 || cs == 6) {
      return DecodeStatus::kUnsupported;
    } else {
      return DecodeStatus::kBadValue;
    }
  }
  m = out;
  return DecodeStatus::kOk;
}

}  // namespace

DecodeStatus decode_sdo_response(const CanFrame& f, uint8_t node, SdoMessage& m) {
  return decode_sdo_common(f, cob_id(kCobSdoTx, node), m, false);
}

DecodeStatus decode_sdo_request(const CanFrame& f, uint8_t node, SdoMessage& m) {
  return decode_sdo_common(f, cob_id(kCobSdoRx, node), m, true);
}

}  // namespace ftsmc::canopen
