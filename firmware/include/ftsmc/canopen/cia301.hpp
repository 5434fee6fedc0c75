// The subset of CANopen CiA 301 that ftsmc uses, as pure frame codecs (no
// state, no I/O): NMT node control, SYNC, heartbeat/boot-up, EMCY and the
// expedited SDO transfer (client and server side). Segmented and block SDO,
// TIME, LSS and dynamic PDO mapping are not implemented: a segmented or
// block request is answered with an abort (see docs/hil.md).
//
// Every decoder validates id, flags and DLC and returns a numbered
// DecodeStatus; it never reads past `dlc` and leaves its outputs untouched
// on failure.
#pragma once

#include <cstdint>

#include "ftsmc/hal/can.hpp"

namespace ftsmc::canopen {

using hal::CanFrame;

// Function codes (bits 10..7 of the 11-bit COB-ID, predefined connection set).
constexpr uint32_t kCobNmt = 0x000;
constexpr uint32_t kCobSync = 0x080;
constexpr uint32_t kCobEmcy = 0x080;   // + node id (1..127); 0x080 alone is SYNC
constexpr uint32_t kCobTpdo1 = 0x180;  // drive -> controller
constexpr uint32_t kCobRpdo1 = 0x200;  // controller -> drive
constexpr uint32_t kCobTpdo2 = 0x280;  // drive -> controller (statusword)
constexpr uint32_t kCobSdoTx = 0x580;  // server (drive) -> client
constexpr uint32_t kCobSdoRx = 0x600;  // client -> server (drive)
constexpr uint32_t kCobHeartbeat = 0x700;

constexpr uint8_t kMinNodeId = 1;
constexpr uint8_t kMaxNodeId = 127;
constexpr bool node_id_valid(uint32_t node) { return node >= kMinNodeId && node <= kMaxNodeId; }
constexpr uint32_t cob_id(uint32_t function_code, uint8_t node) { return function_code + node; }
// The two halves of an 11-bit COB-ID: bits 10..7 and bits 6..0.
constexpr uint32_t kFunctionCodeMask = 0x780;
constexpr uint32_t kNodeIdMask = 0x7F;
constexpr uint32_t function_code(uint32_t cob) { return cob & kFunctionCodeMask; }
constexpr uint8_t node_of(uint32_t cob) { return static_cast<uint8_t>(cob & kNodeIdMask); }
static_assert(function_code(cob_id(kCobTpdo2, kMaxNodeId)) == kCobTpdo2 &&
                  node_of(cob_id(kCobTpdo2, kMaxNodeId)) == kMaxNodeId,
              "cob_id, function_code and node_of agree");

// Why a frame was not accepted. Numbered, never renumbered.
enum class DecodeStatus : uint8_t {
  kOk = 0,
  kWrongId = 1,        // COB-ID is not the one this decoder handles (or wrong node)
  kWrongDlc = 2,       // data length differs from the protocol's
  kBadFlags = 3,       // extended id, RTR or error frame where a data frame is required
  kBadValue = 4,       // a field holds a value the protocol does not define
  kUnsupported = 5,    // valid CANopen but outside the implemented subset (segmented SDO...)
};

const char* to_string(DecodeStatus s);

// ---- NMT (CiA 301 7.2.8.3.1): COB-ID 0x000, 2 bytes [command, node or 0 = all]
enum class NmtCommand : uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};
CanFrame encode_nmt(NmtCommand cmd, uint8_t node /* 0 = all nodes */);
DecodeStatus decode_nmt(const CanFrame& f, NmtCommand& cmd, uint8_t& node);
// True when an NMT frame addressed to `node_target` (0 = broadcast) concerns `node`.
constexpr bool nmt_addresses(uint8_t node_target, uint8_t node) {
  return node_target == 0 || node_target == node;
}

// ---- SYNC: COB-ID 0x080, 0 bytes (no counter: 0x1019 = 0), or 1 byte
// counter 1..overflow when the consumer's 0x1019 is 2..240 (CiA 301 7.2.5).
CanFrame encode_sync();
DecodeStatus decode_sync(const CanFrame& f);
// `counter` is 0 for a SYNC without counter byte. kWrongDlc for any other
// length; kBadValue for a counter of 0.
DecodeStatus decode_sync_any(const CanFrame& f, uint8_t& counter);

// ---- Heartbeat / boot-up (CiA 301 7.2.8.3.2): COB-ID 0x700 + node, 1 byte state.
enum class NmtState : uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};
const char* to_string(NmtState s);
CanFrame encode_heartbeat(uint8_t node, NmtState state);
// Accepts any node 1..127; `node` receives the sender.
DecodeStatus decode_heartbeat(const CanFrame& f, uint8_t& node, NmtState& state);

// ---- EMCY (CiA 301 7.2.7): COB-ID 0x080 + node, 8 bytes
// [error code u16 LE, error register u8, manufacturer-specific 5 bytes].
struct Emcy {
  uint16_t error_code = 0;      // 0x0000 = error reset / no error
  uint8_t error_register = 0;   // 0x1001
  uint8_t manufacturer[5] = {0, 0, 0, 0, 0};
};
// Error codes the ftsmc drive sends (CiA 301 table 21 / CiA 402 annex).
constexpr uint16_t kEmcyNoError = 0x0000;
constexpr uint16_t kEmcyGeneric = 0x1000;
constexpr uint16_t kEmcyCommunication = 0x8100;       // generic communication error
constexpr uint16_t kEmcyHeartbeatLost = 0x8130;       // life guard / heartbeat error
constexpr uint16_t kEmcyRpdoTimeout = 0x8250;         // RPDO timeout (command watchdog)
constexpr uint16_t kEmcySyncLength = 0x8240;          // unexpected SYNC data length
constexpr uint16_t kEmcyVelocityLimit = 0x8400;       // velocity speed controller
constexpr uint16_t kEmcyPositionLimit = 0x8611;       // following error / position limit
constexpr uint16_t kEmcyTorqueLimit = 0x8300;         // torque control
CanFrame encode_emcy(uint8_t node, const Emcy& e);
DecodeStatus decode_emcy(const CanFrame& f, uint8_t& node, Emcy& e);

// ---- Expedited SDO (CiA 301 7.2.4.3): client -> 0x600 + node, server -> 0x580 + node,
// always 8 bytes [command, index LE u16, subindex, data 4 bytes LE].
constexpr uint32_t kSdoAbortToggle = 0x05030000;
constexpr uint32_t kSdoAbortTimeout = 0x05040000;
constexpr uint32_t kSdoAbortCommand = 0x05040001;     // command specifier not valid/unknown
constexpr uint32_t kSdoAbortWriteOnly = 0x06010001;   // attempt to read a write-only object
constexpr uint32_t kSdoAbortReadOnly = 0x06010002;    // attempt to write a read-only object
constexpr uint32_t kSdoAbortNoObject = 0x06020000;    // object does not exist
constexpr uint32_t kSdoAbortLength = 0x06070010;      // data type length does not match
constexpr uint32_t kSdoAbortNoSubindex = 0x06090011;  // subindex does not exist
constexpr uint32_t kSdoAbortRange = 0x06090030;       // value range of parameter exceeded
constexpr uint32_t kSdoAbortState = 0x08000022;       // not possible in the present device state

enum class SdoKind : uint8_t {
  kDownload = 0,   // write (client request) / write confirmed (server response)
  kUpload = 1,     // read request / read response with data
  kAbort = 2,      // abort, from either side
};

struct SdoMessage {
  SdoKind kind = SdoKind::kDownload;
  uint16_t index = 0;
  uint8_t subindex = 0;
  uint8_t size = 0;     // 1..4 data bytes (download request, upload response); 0 otherwise
  uint32_t value = 0;   // data (zero-extended) or abort code
};

// Client side (controller).
CanFrame encode_sdo_download(uint8_t node, uint16_t index, uint8_t subindex, uint32_t value,
                             uint8_t size);
CanFrame encode_sdo_upload_request(uint8_t node, uint16_t index, uint8_t subindex);
// Decodes a server response from `node` (0x580 + node).
DecodeStatus decode_sdo_response(const CanFrame& f, uint8_t node, SdoMessage& m);

// Server side (drive).
DecodeStatus decode_sdo_request(const CanFrame& f, uint8_t node, SdoMessage& m);
CanFrame encode_sdo_download_response(uint8_t node, uint16_t index, uint8_t subindex);
CanFrame encode_sdo_upload_response(uint8_t node, uint16_t index, uint8_t subindex,
                                    uint32_t value, uint8_t size);
CanFrame encode_sdo_abort(uint8_t node, uint32_t cob_base, uint16_t index, uint8_t subindex,
                          uint32_t abort_code);

// Little-endian field access (CANopen is little-endian throughout).
constexpr uint16_t get_u16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
constexpr uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
constexpr void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v & 0xFFu);
  p[1] = static_cast<uint8_t>(v >> 8);
}
constexpr void put_u32(uint8_t* p, uint32_t v) {
  p[0] = static_cast<uint8_t>(v & 0xFFu);
  p[1] = static_cast<uint8_t>((v >> 8) & 0xFFu);
  p[2] = static_cast<uint8_t>((v >> 16) & 0xFFu);
  p[3] = static_cast<uint8_t>(v >> 24);
}

}  // namespace ftsmc::canopen
