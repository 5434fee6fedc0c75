// The object dictionary of one ftsmc joint drive (ftsmc-drive-sim), as one
// constexpr table of canopen::od entries (firmware/include/ftsmc/canopen/od.hpp):
// each entry carries its metadata and where its live value lives, a member
// of DriveNode (the state of one node) or an accessor of DriveObjects
// (computed objects and writes with side effects, defined in
// drive_core.cpp). It is the single source of truth for:
//   - the SDO server in drive_core.cpp (canopen::od::upload/download over
//     this table: existence, size, access, range, value),
//   - the power-on defaults of DriveConfig (drive_core.hpp reads them from
//     here),
//   - the EDS file host_sim/drive_sim/ftsmc-drive.eds and the object table
//     of docs/object-dictionary.md, written by ftsmc-eds-gen (eds_gen.cpp);
//     the unit tests DriveEds.* fail when a checked-in file differs,
//   - the PDO mapping objects 0x1600/0x1A00/0x1A01, whose values are the
//     layout coded in firmware/include/ftsmc/canopen/pdo_map.hpp (checked by
//     static_asserts below).
// Host code (C++17, double allowed); nothing here allocates.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/canopen/od.hpp"
#include "ftsmc/canopen/pdo_map.hpp"

namespace ftsmc::drive {

class DriveSim;

// The state of one simulated drive node; the OD's members point here.
struct DriveNode {
  uint8_t node = 1;
  canopen::NmtState nmt = canopen::NmtState::kBootUp;
  canopen::Cia402Slave cia402;
  int8_t mode = 0;                 // 0x6060 / 0x6061
  bool rpdo_pending = false;
  canopen::CommandPdo latched;
  int16_t target_raw = 0;          // 0x6071
  uint16_t last_cw = 0;            // 0x6040 as last written (SDO or RPDO1)
  double applied_Nm = 0.0;
  uint32_t syncs_without_rpdo = 0;
  uint64_t last_rpdo_us = 0;
  // Power-on values: DriveSim::reset_application / reset_communication.
  uint16_t max_torque_permille = 0;  // 0x6072
  uint16_t heartbeat_ms = 0;         // 0x1017
  uint64_t next_heartbeat_us = 0;
  uint8_t sync_overflow = 0;         // 0x1019
  uint32_t sync_period_us = 0;       // 0x1006
  // Error register 0x1001 is computed from these (bit 0 generic whenever
  // any is set, bit 4 communication); clearing the last one sends EMCY 0x0000.
  bool comm_error = false;         // watchdog / heartbeat / NMT quick stop
  bool sync_length_error = false;  // SYNC length does not match 0x1019
  bool fault_reported = false;     // device fault (position / velocity limit)
  // NMT reset in progress: silent until boot_at_us, then boot-up.
  bool resetting = false;
  uint64_t boot_at_us = 0;
  // SYNC watchdog armed: a SYNC has come while this drive was enabled
  // (enabling by SDO between runs must not trip on an old SYNC time).
  bool sync_armed = false;
};

// What an accessor gets besides the node: the drive pair (plant,
// configuration), which node, and the time of the request.
struct NodeContext {
  DriveSim& sim;
  int i;
  uint64_t now_us;
};

// Accessors of the computed objects and of the writes that act (defined in
// drive_core.cpp). Writes get the raw bits, already checked against the
// entry's type and range, and return 0 or an SDO abort code.
struct DriveObjects {
  static uint32_t error_register(const NodeContext& c, const DriveNode& d);
  static uint32_t consumer_heartbeat(const NodeContext& c, const DriveNode& d);
  static uint32_t write_consumer_heartbeat(NodeContext& c, DriveNode& d, uint32_t raw);
  static uint32_t write_heartbeat(NodeContext& c, DriveNode& d, uint32_t raw);
  static uint32_t write_sync_overflow(NodeContext& c, DriveNode& d, uint32_t raw);
  static uint32_t write_controlword(NodeContext& c, DriveNode& d, uint32_t raw);
  static uint32_t statusword(const NodeContext& c, const DriveNode& d);
  static uint32_t write_mode(NodeContext& c, DriveNode& d, uint32_t raw);
  static uint32_t position_actual(const NodeContext& c, const DriveNode& d);
  static uint32_t velocity_actual(const NodeContext& c, const DriveNode& d);
  static uint32_t torque_actual(const NodeContext& c, const DriveNode& d);
};

namespace od {

using canopen::od::Access;
using canopen::od::DataType;
using canopen::od::ObjectCode;
using canopen::od::map;
using canopen::od::readable;
using canopen::od::size_of;
using canopen::od::writable;
namespace cod = canopen::od;

using Entry = cod::Entry<DriveNode, NodeContext>;
using S = cod::Storage<DriveNode, NodeContext>;
using R = S;

constexpr const char* to_eds(Access a) {
  switch (a) {
    case Access::kRo: return "ro";
    case Access::kConst: return "const";
    case Access::kRw: return "rw";
    case Access::kWo: return "wo";
  }
  return "ro";
}

// Identity (0x1018 and the EDS [DeviceInfo]).
constexpr uint32_t kVendorId = 0x00000000;  // no CiA vendor id registered
constexpr uint32_t kProductCode = 0x00000001;
constexpr uint32_t kRevision = 0x00000001;
constexpr uint32_t kSerial = 0x00000000;
constexpr uint32_t kDeviceType = 0x00020192;   // CiA 402 (0x192), servo drive (0x0002)
constexpr uint32_t kRatedTorque_mNm = 10000;   // 0x6076: 10 N m
constexpr uint32_t kSupportedModesCst = 1u << 9;  // 0x6502 bit 9: cyclic synchronous torque

using DT = DataType;
using AC = Access;
using OC = ObjectCode;

// Rows: index, sub, object, type, access, PDO-mappable, default, default
// relative to the node id, object name, name[, unit, storage, range].
// A row without storage is a constant (its default); add an object with one
// row here (and an accessor in DriveObjects when it computes or acts).
// clang-format off
constexpr Entry kTable[] = {
  // ---- communication profile (CiA 301)
  {0x1000, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, kDeviceType, false, "Device type", "Device type"},
  {0x1001, 0, OC::kVar, DT::kUnsigned8, AC::kRo, false, 0, false, "Error register", "Error register", "", R{&DriveObjects::error_register}},
  // SYNC consumer only (bit 30 = 0): the one accepted value is 0x80.
  {0x1005, 0, OC::kVar, DT::kUnsigned32, AC::kRw, false, canopen::kCobSync, false, "COB-ID SYNC", "COB-ID SYNC", "", {}, cod::only(canopen::kCobSync)},
  // CiA 301 7.5.2.6: the SYNC period in us; 0 = not used (no SYNC
  // watchdog). Power-on value: --sync-period-us (default 1e6 / --rate-hz,
  // 1000 at 1 kHz); the drive's SYNC watchdog trips after
  // --sync-timeout-periods [5] of it without a SYNC.
  {0x1006, 0, OC::kVar, DT::kUnsigned32, AC::kRw, false, 1000, false, "Communication cycle period", "Communication cycle period", "us", &DriveNode::sync_period_us},
  {0x1014, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, canopen::kCobEmcy, true, "COB-ID EMCY", "COB-ID EMCY"},
  {0x1016, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 1, false, "Consumer heartbeat time", "Highest sub-index supported"},
  // node 127 (the controller), 1000 ms; set by --controller-node / --hb-timeout-ms.
  // rw as CiA 301 7.5.2.19 requires; a write of any other value than the
  // present one aborts 0x06090030 (value range): DriveObjects::write_consumer_heartbeat.
  {0x1016, 1, OC::kArray, DT::kUnsigned32, AC::kRw, false, 0x007F03E8, false, "Consumer heartbeat time", "Consumer heartbeat time 1", "node << 16 | ms", R{&DriveObjects::consumer_heartbeat, &DriveObjects::write_consumer_heartbeat}},
  {0x1017, 0, OC::kVar, DT::kUnsigned16, AC::kRw, false, 100, false, "Producer heartbeat time", "Producer heartbeat time", "ms", S{&DriveNode::heartbeat_ms, &DriveObjects::write_heartbeat}},
  {0x1018, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 4, false, "Identity object", "Highest sub-index supported"},
  {0x1018, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kVendorId, false, "Identity object", "Vendor-ID"},
  {0x1018, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kProductCode, false, "Identity object", "Product code"},
  {0x1018, 3, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kRevision, false, "Identity object", "Revision number"},
  {0x1018, 4, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kSerial, false, "Identity object", "Serial number"},
  // 0 = SYNC without counter; 2..240 = SYNC carries a counter byte (1 and 241..255 reserved).
  {0x1019, 0, OC::kVar, DT::kUnsigned8, AC::kRw, false, 0, false, "Synchronous counter overflow value", "Synchronous counter overflow value", "", S{&DriveNode::sync_overflow, &DriveObjects::write_sync_overflow}, cod::range(0, 240)},
  {0x1200, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "SDO server parameter", "Highest sub-index supported"},
  {0x1200, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, canopen::kCobSdoRx, true, "SDO server parameter", "COB-ID client to server"},
  {0x1200, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, canopen::kCobSdoTx, true, "SDO server parameter", "COB-ID server to client"},
  {0x1400, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO1 communication parameter", "Highest sub-index supported"},
  {0x1400, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, canopen::kCobRpdo1, true, "RPDO1 communication parameter", "COB-ID used by RPDO"},
  {0x1400, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "RPDO1 communication parameter", "Transmission type"},
  {0x1600, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO1 mapping parameter", "Number of mapped objects"},
  {0x1600, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(canopen::kObjTargetTorque, 0, 16), false, "RPDO1 mapping parameter", "Mapped object 1"},
  {0x1600, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(canopen::kObjControlword, 0, 16), false, "RPDO1 mapping parameter", "Mapped object 2"},
  {0x1800, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO1 communication parameter", "Highest sub-index supported"},
  {0x1800, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, canopen::kCobTpdo1, true, "TPDO1 communication parameter", "COB-ID used by TPDO"},
  {0x1800, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "TPDO1 communication parameter", "Transmission type"},
  {0x1801, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO2 communication parameter", "Highest sub-index supported"},
  {0x1801, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, canopen::kCobTpdo2, true, "TPDO2 communication parameter", "COB-ID used by TPDO"},
  {0x1801, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "TPDO2 communication parameter", "Transmission type"},
  {0x1A00, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO1 mapping parameter", "Number of mapped objects"},
  {0x1A00, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(canopen::kObjPositionActual, 0, 32), false, "TPDO1 mapping parameter", "Mapped object 1"},
  {0x1A00, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(canopen::kObjVelocityActual, 0, 32), false, "TPDO1 mapping parameter", "Mapped object 2"},
  {0x1A01, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "TPDO2 mapping parameter", "Number of mapped objects"},
  {0x1A01, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(canopen::kObjStatusword, 0, 16), false, "TPDO2 mapping parameter", "Mapped object 1"},
  // ---- device profile (CiA 402), cyclic synchronous torque only
  // Over SDO a controlword acts at once; over RPDO1 at the next SYNC.
  {0x6040, 0, OC::kVar, DT::kUnsigned16, AC::kRw, true, 0, false, "Controlword", "Controlword", "", S{&DriveNode::last_cw, &DriveObjects::write_controlword}},
  {0x6041, 0, OC::kVar, DT::kUnsigned16, AC::kRo, true, 0, false, "Statusword", "Statusword", "", R{&DriveObjects::statusword}},
  // 10 (CST) or 0 (no mode: no torque); other values abort 0x06090030
  // (the range, then DriveObjects::write_mode for 1..9).
  {0x6060, 0, OC::kVar, DT::kInteger8, AC::kRw, false, 0, false, "Modes of operation", "Modes of operation", "", S{&DriveNode::mode, &DriveObjects::write_mode}, cod::range(0, canopen::kModeCyclicSyncTorque)},
  {0x6061, 0, OC::kVar, DT::kInteger8, AC::kRo, false, 0, false, "Modes of operation display", "Modes of operation display", "", &DriveNode::mode},
  {0x6064, 0, OC::kVar, DT::kInteger32, AC::kRo, true, 0, false, "Position actual value", "Position actual value", "counts (65536/rev)", R{&DriveObjects::position_actual}},
  {0x606C, 0, OC::kVar, DT::kInteger32, AC::kRo, true, 0, false, "Velocity actual value", "Velocity actual value", "1e-4 rad/s", R{&DriveObjects::velocity_actual}},
  // Written by RPDO1 each cycle; an SDO write sets it until the next RPDO1.
  {0x6071, 0, OC::kVar, DT::kInteger16, AC::kRw, true, 0, false, "Target torque", "Target torque", "per mille of 0x6076", &DriveNode::target_raw},
  {0x6072, 0, OC::kVar, DT::kUnsigned16, AC::kRw, false, 30000, false, "Max torque", "Max torque", "per mille of 0x6076", &DriveNode::max_torque_permille},
  // rw as CiA 402-2 requires; the simulated motor's rating is fixed, so a
  // write of any other value aborts 0x06090030 (value range).
  {0x6076, 0, OC::kVar, DT::kUnsigned32, AC::kRw, false, kRatedTorque_mNm, false, "Motor rated torque", "Motor rated torque", "mN m", {}, cod::only(kRatedTorque_mNm)},
  {0x6077, 0, OC::kVar, DT::kInteger16, AC::kRo, true, 0, false, "Torque actual value", "Torque actual value", "per mille of 0x6076", R{&DriveObjects::torque_actual}},
  {0x6502, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, kSupportedModesCst, false, "Supported drive modes", "Supported drive modes"},
};
// clang-format on

constexpr cod::Table<Entry> kDictionary = cod::table(kTable);
constexpr size_t kEntries = kDictionary.size;

// nullptr when (index, sub) is not in the dictionary.
constexpr const Entry* find(uint16_t index, uint8_t sub) { return kDictionary.find(index, sub); }
constexpr bool has_index(uint16_t index) { return kDictionary.has_index(index); }
using cod::default_for;

// The power-on values DriveConfig takes (drive_core.hpp), evaluated here at
// compile time: a lookup of an entry that is not in the table does not
// compile.
constexpr uint32_t kDefaultSyncPeriod_us = kDictionary.default_of(0x1006, 0);
constexpr uint32_t kDefaultConsumerHeartbeat = kDictionary.default_of(0x1016, 1);  // node << 16 | ms
constexpr uint32_t kDefaultHeartbeat_ms = kDictionary.default_of(0x1017, 0);
constexpr uint32_t kDefaultMaxTorque_permille = kDictionary.default_of(canopen::kObjMaxTorque, 0);

static_assert(kDictionary.well_formed(),
              "object dictionary table: order, VAR sub 0, ARRAY/RECORD sub 0, ranges, writable entries store");
// The mapping objects describe the layout pdo_map.hpp encodes.
static_assert(find(0x1A00, 1)->default_value == 0x60640020 && find(0x1A00, 2)->default_value == 0x606C0020,
              "TPDO1 = position int32, velocity int32 (encode_tpdo1)");
static_assert(find(0x1600, 1)->default_value == 0x60710010 && find(0x1600, 2)->default_value == 0x60400010,
              "RPDO1 = target torque int16, controlword uint16 (encode_rpdo1)");
static_assert(find(0x1A01, 1)->default_value == 0x60410010, "TPDO2 = statusword uint16 (encode_tpdo2)");

}  // namespace od
}  // namespace ftsmc::drive
