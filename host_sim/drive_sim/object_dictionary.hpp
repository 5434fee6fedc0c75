// The object dictionary of one ftsmc joint drive (ftsmc-drive-sim), as one
// constexpr table. It is the single source of truth for:
//   - the SDO server in drive_core.cpp (which objects and sub-indexes exist,
//     their size, their access, and the value of every constant entry),
//   - the EDS file host_sim/drive_sim/ftsmc-drive.eds, written by
//     ftsmc-eds-gen (eds_gen.cpp) from this table; the unit test
//     DriveEds.FileOnDiskIsTheGeneratorOutput fails when the two differ,
//   - the PDO mapping objects 0x1600/0x1A00/0x1A01, whose values are the
//     layout coded in firmware/include/ftsmc/canopen/pdo_map.hpp (checked by
//     static_asserts below).
// Host code (C++17); nothing here allocates.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"

namespace ftsmc::drive::od {

// CiA 301 data type indices (table 44) used here.
enum class DataType : uint16_t {
  kInteger8 = 0x0002,
  kInteger16 = 0x0003,
  kInteger32 = 0x0004,
  kUnsigned8 = 0x0005,
  kUnsigned16 = 0x0006,
  kUnsigned32 = 0x0007,
};

constexpr uint8_t size_of(DataType t) {
  switch (t) {
    case DataType::kInteger8: case DataType::kUnsigned8: return 1;
    case DataType::kInteger16: case DataType::kUnsigned16: return 2;
    case DataType::kInteger32: case DataType::kUnsigned32: return 4;
  }
  return 0;
}

// CiA 301 object codes (table 42).
enum class ObjectCode : uint8_t { kVar = 0x7, kArray = 0x8, kRecord = 0x9 };

// EDS AccessType. kRo: read only, may change (process data); kConst: never
// changes; kRw / kWo as in CiA 306.
enum class Access : uint8_t { kRo, kConst, kRw, kWo };
constexpr bool readable(Access a) { return a != Access::kWo; }
constexpr bool writable(Access a) { return a == Access::kRw || a == Access::kWo; }
constexpr const char* to_eds(Access a) {
  switch (a) {
    case Access::kRo: return "ro";
    case Access::kConst: return "const";
    case Access::kRw: return "rw";
    case Access::kWo: return "wo";
  }
  return "ro";
}

struct Entry {
  uint16_t index;
  uint8_t sub;
  ObjectCode object;      // of the whole index (same on every sub-index row)
  DataType type;
  Access access;
  bool pdo_mappable;
  uint32_t default_value;  // power-on value; + node id when node_relative
  bool node_relative;      // EDS "$NODEID+..."
  const char* object_name; // the index's name (EDS ParameterName of [XXXX])
  const char* name;        // the sub-index's name (same as object_name for a VAR)
};

// Identity (0x1018 and the EDS [DeviceInfo]).
constexpr uint32_t kVendorId = 0x00000000;  // no CiA vendor id registered
constexpr uint32_t kProductCode = 0x00000001;
constexpr uint32_t kRevision = 0x00000001;
constexpr uint32_t kSerial = 0x00000000;
constexpr uint32_t kDeviceType = 0x00020192;   // CiA 402 (0x192), servo drive (0x0002)
constexpr uint32_t kRatedTorque_mNm = 10000;   // 0x6076: 10 N m
constexpr uint32_t kSupportedModesCst = 1u << 9;  // 0x6502 bit 9: cyclic synchronous torque

// PDO mapping entries: index << 16 | sub << 8 | bit length.
constexpr uint32_t map(uint16_t index, uint8_t sub, uint8_t bits) {
  return (uint32_t{index} << 16) | (uint32_t{sub} << 8) | bits;
}

using DT = DataType;
using AC = Access;
using OC = ObjectCode;

// clang-format off
constexpr Entry kTable[] = {
  // ---- communication profile (CiA 301)
  {0x1000, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, kDeviceType, false, "Device type", "Device type"},
  {0x1001, 0, OC::kVar, DT::kUnsigned8, AC::kRo, false, 0, false, "Error register", "Error register"},
  // SYNC consumer only (bit 30 = 0): the one accepted value is 0x80.
  {0x1005, 0, OC::kVar, DT::kUnsigned32, AC::kRw, false, canopen::kCobSync, false, "COB-ID SYNC", "COB-ID SYNC"},
  // CiA 301 7.5.2.6: the SYNC period in us; 0 = not used (no SYNC
  // watchdog). Power-on value: --sync-period-us (default 1e6 / --rate-hz,
  // 1000 at 1 kHz); the drive's SYNC watchdog trips after
  // --sync-timeout-periods [5] of it without a SYNC.
  {0x1006, 0, OC::kVar, DT::kUnsigned32, AC::kRw, false, 1000, false, "Communication cycle period", "Communication cycle period"},
  {0x1014, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, canopen::kCobEmcy, true, "COB-ID EMCY", "COB-ID EMCY"},
  {0x1016, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 1, false, "Consumer heartbeat time", "Highest sub-index supported"},
  // node 127 (the controller), 1000 ms; set by --controller-node / --hb-timeout-ms.
  // rw as CiA 301 7.5.2.19 requires; a write of any other value than the
  // present one aborts 0x06090030 (value range), see DriveSim::od_write.
  {0x1016, 1, OC::kArray, DT::kUnsigned32, AC::kRw, false, 0x007F03E8, false, "Consumer heartbeat time", "Consumer heartbeat time 1"},
  {0x1017, 0, OC::kVar, DT::kUnsigned16, AC::kRw, false, 100, false, "Producer heartbeat time", "Producer heartbeat time"},
  {0x1018, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 4, false, "Identity object", "Highest sub-index supported"},
  {0x1018, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kVendorId, false, "Identity object", "Vendor-ID"},
  {0x1018, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kProductCode, false, "Identity object", "Product code"},
  {0x1018, 3, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kRevision, false, "Identity object", "Revision number"},
  {0x1018, 4, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kSerial, false, "Identity object", "Serial number"},
  // 0 = SYNC without counter; 2..240 = SYNC carries a counter byte (1 and 241..255 reserved).
  {0x1019, 0, OC::kVar, DT::kUnsigned8, AC::kRw, false, 0, false, "Synchronous counter overflow value", "Synchronous counter overflow value"},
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
  {0x6040, 0, OC::kVar, DT::kUnsigned16, AC::kRw, true, 0, false, "Controlword", "Controlword"},
  {0x6041, 0, OC::kVar, DT::kUnsigned16, AC::kRo, true, 0, false, "Statusword", "Statusword"},
  // Only 10 (CST) is accepted; other values abort 0x06090030.
  {0x6060, 0, OC::kVar, DT::kInteger8, AC::kRw, false, 0, false, "Modes of operation", "Modes of operation"},
  {0x6061, 0, OC::kVar, DT::kInteger8, AC::kRo, false, 0, false, "Modes of operation display", "Modes of operation display"},
  {0x6064, 0, OC::kVar, DT::kInteger32, AC::kRo, true, 0, false, "Position actual value", "Position actual value"},
  {0x606C, 0, OC::kVar, DT::kInteger32, AC::kRo, true, 0, false, "Velocity actual value", "Velocity actual value"},
  // Written by RPDO1 each cycle; an SDO write sets it until the next RPDO1.
  {0x6071, 0, OC::kVar, DT::kInteger16, AC::kRw, true, 0, false, "Target torque", "Target torque"},
  {0x6072, 0, OC::kVar, DT::kUnsigned16, AC::kRw, false, 30000, false, "Max torque", "Max torque"},
  // rw as CiA 402-2 requires; the simulated motor's rating is fixed, so a
  // write of any other value aborts 0x06090030 (value range).
  {0x6076, 0, OC::kVar, DT::kUnsigned32, AC::kRw, false, kRatedTorque_mNm, false, "Motor rated torque", "Motor rated torque"},
  {0x6077, 0, OC::kVar, DT::kInteger16, AC::kRo, true, 0, false, "Torque actual value", "Torque actual value"},
  {0x6502, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, kSupportedModesCst, false, "Supported drive modes", "Supported drive modes"},
};
// clang-format on

constexpr size_t kEntries = sizeof(kTable) / sizeof(kTable[0]);

// nullptr when (index, sub) is not in the dictionary.
constexpr const Entry* find(uint16_t index, uint8_t sub) {
  for (const Entry& e : kTable) {
    if (e.index == index && e.sub == sub) return &e;
  }
  return nullptr;
}
constexpr bool has_index(uint16_t index) {
  for (const Entry& e : kTable) {
    if (e.index == index) return true;
  }
  return false;
}
constexpr uint32_t default_for(const Entry& e, uint8_t node) {
  return e.node_relative ? e.default_value + node : e.default_value;
}

// The table is ordered by (index, sub), VARs have only sub 0, and the
// sub 0 of an ARRAY/RECORD holds its highest sub-index.
constexpr bool well_formed() {
  for (size_t k = 0; k < kEntries; ++k) {
    const Entry& e = kTable[k];
    if (size_of(e.type) == 0) return false;
    if (e.object == ObjectCode::kVar && e.sub != 0) return false;
    if (k > 0) {
      const Entry& p = kTable[k - 1];
      if (p.index > e.index || (p.index == e.index && p.sub >= e.sub)) return false;
      if (p.index == e.index && p.object != e.object) return false;
    }
    if (e.object != ObjectCode::kVar && e.sub == 0) {
      uint32_t highest = 0;
      for (const Entry& s : kTable) {
        if (s.index == e.index && s.sub > highest) highest = s.sub;
      }
      if (e.default_value != highest) return false;
    }
  }
  return true;
}
static_assert(well_formed(), "object dictionary table: order, VAR sub 0, ARRAY/RECORD sub 0");
// The mapping objects describe the layout pdo_map.hpp encodes.
static_assert(find(0x1A00, 1)->default_value == 0x60640020 && find(0x1A00, 2)->default_value == 0x606C0020,
              "TPDO1 = position int32, velocity int32 (encode_tpdo1)");
static_assert(find(0x1600, 1)->default_value == 0x60710010 && find(0x1600, 2)->default_value == 0x60400010,
              "RPDO1 = target torque int16, controlword uint16 (encode_rpdo1)");
static_assert(find(0x1A01, 1)->default_value == 0x60410010, "TPDO2 = statusword uint16 (encode_tpdo2)");

}  // namespace ftsmc::drive::od
