// The controller's object dictionary (node 127), as one constexpr table of
// canopen::od entries (ftsmc/canopen/od.hpp) over its configuration: the
// entries that are configuration point at ControlConfig (a member or an
// accessor of Objects) and take their defaults from ControlConfig{} (kTable
// = with_defaults(kRows, ControlConfig{})), so the struct's initialisers are
// the one statement of those values. The motion objects (0x2000, 0x2001,
// 0x2100, 0x2101, 0x2102, and 0x1010 / 0x1011 store and restore:
// task/service_objects.hpp) are served by the SDO server
// of service mode (task/service.hpp); the process-data objects (0x2010..
// 0x2014, 0x2111, 0x2112) carry no storage yet. The EDS host_sim/controller/ftsmc-controller.eds and the controller's
// table in docs/object-dictionary.md are generated from this table
// (ftsmc-eds-gen). Firmware: no heap; REAL32 values are raw bits here.
//
// Adding an object is one row in kRows (and an accessor in Objects when
// its value is computed): {index, sub, object code, type, access,
// PDO-mappable, default (kFromConfig when `at` is set), default relative to
// the node id, object name, name, unit, at, range}; keep kRows ordered by
// (index, sub) (static_assert).
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/od.hpp"
#include "ftsmc/task/service_objects.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task::od {

// The motion command record: a write of sub 1 executes the command, and the
// task answers that write itself once the cycle has decided (running.hpp).
constexpr uint16_t kMotionCommandIndex = 0x2000;
constexpr uint8_t kMotionControlwordSub = 1;
// The waypoint record: what the waypoint RPDO (RPDO5) maps.
constexpr uint16_t kWaypointIndex = 0x2002;
// The configuration records: the law's fields, then the limits' (sub-index
// = field + 1, task/service_objects.hpp).
constexpr uint16_t kLawParametersIndex = 0x2100;
constexpr uint16_t kLimitsIndex = 0x2101;

using canopen::od::Access;
using canopen::od::DataType;
using canopen::od::map;
using canopen::od::ObjectCode;
using canopen::od::Table;
using canopen::kCobRpdo1;
using canopen::kCobSync;
using canopen::kCobTpdo1;
using canopen::kCobTpdo2;

using Entry = canopen::od::Entry<ControlConfig, ServiceObjects>;
using R = canopen::od::Storage<ControlConfig, ServiceObjects>;
using M = MotionObjects;

// Identity (0x1018 and the EDS [DeviceInfo]).
constexpr uint32_t kVendorId = 0x00000000;  // no CiA vendor id registered
constexpr uint32_t kProductCode = 0x00000002;
constexpr uint32_t kRevision = 0x00000001;
constexpr uint32_t kSerial = 0x00000000;
constexpr uint32_t kSyncProducer = 0x40000000u | kCobSync;  // 0x1005 bit 30: generates SYNC
// Event-driven (manufacturer specific): once per cycle, after both feedback sets.
constexpr uint8_t kEventDriven = 0xFE;
// The default of a row whose value lives in ControlConfig (with_defaults
// replaces it by the value read from ControlConfig{}).
constexpr uint32_t kFromConfig = 0;

// The configuration objects that are computed from ControlConfig.
struct Objects {
  // 0x1006: the SYNC period [us] at rate_hz.
  static constexpr uint32_t cycle_period_us(const ServiceObjects&, const ControlConfig& c) {
    return c.rate_hz == 0 ? 0 : 1000000u / c.rate_hz;
  }
  // 0x1016:1/2: drive node << 16 | heartbeat timeout [ms].
  template <int kJoint>
  static constexpr uint32_t consumer_heartbeat(const ServiceObjects&, const ControlConfig& c) {
    return (uint32_t{c.node_id[kJoint]} << 16) | (c.heartbeat_timeout_ms & 0xFFFFu);
  }
  // A PDO of the drive of joint kJoint.
  template <uint32_t kFunctionCode, int kJoint>
  static constexpr uint32_t cob_of_drive(const ServiceObjects&, const ControlConfig& c) {
    return canopen::cob_id(kFunctionCode, c.node_id[kJoint]);
  }
};

using DT = DataType;
using AC = Access;
using OC = ObjectCode;

// clang-format off
constexpr Entry kRows[] = {
  {0x1000, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, 0, false, "Device type", "Device type"},
  {0x1001, 0, OC::kVar, DT::kUnsigned8, AC::kRo, false, 0, false, "Error register", "Error register"},
  {0x1005, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, kSyncProducer, false, "COB-ID SYNC", "COB-ID SYNC"},
  {0x1006, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "Communication cycle period", "Communication cycle period", "us", R{&Objects::cycle_period_us}},
  {0x1010, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 1, false, "Store parameters", "Highest sub-index supported"},
  {0x1010, 1, OC::kArray, DT::kUnsigned32, AC::kRw, false, 1, false, "Store parameters", "Save all parameters", "", R{&M::saves_on_command, &M::write_store}},
  {0x1011, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 1, false, "Restore default parameters", "Highest sub-index supported"},
  {0x1011, 1, OC::kArray, DT::kUnsigned32, AC::kRw, false, 1, false, "Restore default parameters", "Restore all default parameters", "", R{&M::saves_on_command, &M::write_restore}},
  {0x1016, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 2, false, "Consumer heartbeat time", "Highest sub-index supported"},
  {0x1016, 1, OC::kArray, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "Consumer heartbeat time", "Consumer heartbeat time 1", "node << 16 | ms", R{&Objects::consumer_heartbeat<0>}},
  {0x1016, 2, OC::kArray, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "Consumer heartbeat time", "Consumer heartbeat time 2", "node << 16 | ms", R{&Objects::consumer_heartbeat<1>}},
  {0x1017, 0, OC::kVar, DT::kUnsigned16, AC::kConst, false, kFromConfig, false, "Producer heartbeat time", "Producer heartbeat time", "ms", &ControlConfig::heartbeat_period_ms},
  {0x1018, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 4, false, "Identity object", "Highest sub-index supported"},
  {0x1018, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kVendorId, false, "Identity object", "Vendor-ID"},
  {0x1018, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kProductCode, false, "Identity object", "Product code"},
  {0x1018, 3, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kRevision, false, "Identity object", "Revision number"},
  {0x1018, 4, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kSerial, false, "Identity object", "Serial number"},
  // ---- RPDO1..4: the drives' TPDO1 (feedback) and TPDO2 (statusword)
  {0x1400, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO1 communication parameter", "Highest sub-index supported"},
  {0x1400, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "RPDO1 communication parameter", "COB-ID used by RPDO", "", R{&Objects::cob_of_drive<kCobTpdo1, 0>}},
  {0x1400, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "RPDO1 communication parameter", "Transmission type"},
  {0x1401, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO2 communication parameter", "Highest sub-index supported"},
  {0x1401, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "RPDO2 communication parameter", "COB-ID used by RPDO", "", R{&Objects::cob_of_drive<kCobTpdo1, 1>}},
  {0x1401, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "RPDO2 communication parameter", "Transmission type"},
  {0x1402, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO3 communication parameter", "Highest sub-index supported"},
  {0x1402, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "RPDO3 communication parameter", "COB-ID used by RPDO", "", R{&Objects::cob_of_drive<kCobTpdo2, 0>}},
  {0x1402, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "RPDO3 communication parameter", "Transmission type"},
  {0x1403, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO4 communication parameter", "Highest sub-index supported"},
  {0x1403, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "RPDO4 communication parameter", "COB-ID used by RPDO", "", R{&Objects::cob_of_drive<kCobTpdo2, 1>}},
  {0x1403, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "RPDO4 communication parameter", "Transmission type"},
  // ---- RPDO5: the waypoints of service mode (0x2002; canopen/pdo_map.hpp), taken on the next cycle
  {0x1404, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO5 communication parameter (waypoints)", "Highest sub-index supported"},
  {0x1404, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kCobRpdo1, true, "RPDO5 communication parameter (waypoints)", "COB-ID used by RPDO"},
  {0x1404, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, kEventDriven, false, "RPDO5 communication parameter (waypoints)", "Transmission type"},
  {0x1600, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO1 mapping parameter", "Number of mapped objects"},
  {0x1600, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2010, 1, 32), false, "RPDO1 mapping parameter", "Mapped object 1"},
  {0x1600, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2011, 1, 32), false, "RPDO1 mapping parameter", "Mapped object 2"},
  {0x1601, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "RPDO2 mapping parameter", "Number of mapped objects"},
  {0x1601, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2010, 2, 32), false, "RPDO2 mapping parameter", "Mapped object 1"},
  {0x1601, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2011, 2, 32), false, "RPDO2 mapping parameter", "Mapped object 2"},
  {0x1602, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "RPDO3 mapping parameter", "Number of mapped objects"},
  {0x1602, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2012, 1, 16), false, "RPDO3 mapping parameter", "Mapped object 1"},
  {0x1603, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 1, false, "RPDO4 mapping parameter", "Number of mapped objects"},
  {0x1603, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2012, 2, 16), false, "RPDO4 mapping parameter", "Mapped object 1"},
  {0x1604, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 3, false, "RPDO5 mapping parameter (waypoints)", "Number of mapped objects"},
  {0x1604, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(kWaypointIndex, 1, 32), false, "RPDO5 mapping parameter (waypoints)", "Mapped object 1"},
  {0x1604, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(kWaypointIndex, 2, 16), false, "RPDO5 mapping parameter (waypoints)", "Mapped object 2"},
  {0x1604, 3, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(kWaypointIndex, 3, 16), false, "RPDO5 mapping parameter (waypoints)", "Mapped object 3"},
  // ---- TPDO1/2: the drives' RPDO1 (target torque, controlword); TPDO3/4: telemetry
  {0x1800, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO1 communication parameter", "Highest sub-index supported"},
  {0x1800, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "TPDO1 communication parameter", "COB-ID used by TPDO", "", R{&Objects::cob_of_drive<kCobRpdo1, 0>}},
  {0x1800, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, kEventDriven, false, "TPDO1 communication parameter", "Transmission type"},
  {0x1801, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO2 communication parameter", "Highest sub-index supported"},
  {0x1801, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "TPDO2 communication parameter", "COB-ID used by TPDO", "", R{&Objects::cob_of_drive<kCobRpdo1, 1>}},
  {0x1801, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, kEventDriven, false, "TPDO2 communication parameter", "Transmission type"},
  {0x1802, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO3 communication parameter (telemetry)", "Highest sub-index supported"},
  {0x1802, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kCobTpdo1, true, "TPDO3 communication parameter (telemetry)", "COB-ID used by TPDO"},
  // Transmission type N = every Nth SYNC: the telemetry divider (UNSIGNED8
  // on the wire).
  {0x1802, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, kFromConfig, false, "TPDO3 communication parameter (telemetry)", "Transmission type", "SYNCs", &ControlConfig::telemetry_divider},
  {0x1803, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO4 communication parameter (telemetry)", "Highest sub-index supported"},
  {0x1803, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, kCobTpdo2, true, "TPDO4 communication parameter (telemetry)", "COB-ID used by TPDO"},
  {0x1803, 2, OC::kRecord, DT::kUnsigned8, AC::kConst, false, kFromConfig, false, "TPDO4 communication parameter (telemetry)", "Transmission type", "SYNCs", &ControlConfig::telemetry_divider},
  {0x1A00, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO1 mapping parameter", "Number of mapped objects"},
  {0x1A00, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2013, 1, 16), false, "TPDO1 mapping parameter", "Mapped object 1"},
  {0x1A00, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2014, 1, 16), false, "TPDO1 mapping parameter", "Mapped object 2"},
  {0x1A01, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "TPDO2 mapping parameter", "Number of mapped objects"},
  {0x1A01, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2013, 2, 16), false, "TPDO2 mapping parameter", "Mapped object 1"},
  {0x1A01, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2014, 2, 16), false, "TPDO2 mapping parameter", "Mapped object 2"},
  {0x1A02, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 5, false, "TPDO3 mapping parameter (telemetry)", "Number of mapped objects"},
  {0x1A02, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2111, 1, 8), false, "TPDO3 mapping parameter (telemetry)", "Mapped object 1"},
  {0x1A02, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2111, 2, 16), false, "TPDO3 mapping parameter (telemetry)", "Mapped object 2"},
  {0x1A02, 3, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2111, 3, 16), false, "TPDO3 mapping parameter (telemetry)", "Mapped object 3"},
  {0x1A02, 4, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2111, 4, 16), false, "TPDO3 mapping parameter (telemetry)", "Mapped object 4"},
  {0x1A02, 5, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2111, 5, 8), false, "TPDO3 mapping parameter (telemetry)", "Mapped object 5"},
  {0x1A03, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 5, false, "TPDO4 mapping parameter (telemetry)", "Number of mapped objects"},
  {0x1A03, 1, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2112, 1, 8), false, "TPDO4 mapping parameter (telemetry)", "Mapped object 1"},
  {0x1A03, 2, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2112, 2, 8), false, "TPDO4 mapping parameter (telemetry)", "Mapped object 2"},
  {0x1A03, 3, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2112, 3, 16), false, "TPDO4 mapping parameter (telemetry)", "Mapped object 3"},
  {0x1A03, 4, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2112, 4, 16), false, "TPDO4 mapping parameter (telemetry)", "Mapped object 4"},
  {0x1A03, 5, OC::kRecord, DT::kUnsigned32, AC::kConst, false, map(0x2112, 5, 16), false, "TPDO4 mapping parameter (telemetry)", "Mapped object 5"},
  // ---- manufacturer objects: motion (docs/motion.md; service mode), what the PDOs carry (sub-index = joint), telemetry
  {kMotionCommandIndex, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 4, false, "Command", "Highest sub-index supported"},
  {kMotionCommandIndex, kMotionControlwordSub, OC::kRecord, DT::kUnsigned16, AC::kRw, false, 0, false, "Command", "Controlword", "", R{&M::controlword, &M::write_controlword}},
  {kMotionCommandIndex, 2, OC::kRecord, DT::kReal32, AC::kRw, false, 0, false, "Command", "Target q1 [rad]", "rad", R{&M::argument<0>, &M::write_argument<0>}},
  {kMotionCommandIndex, 3, OC::kRecord, DT::kReal32, AC::kRw, false, 0, false, "Command", "Target q2 [rad]", "rad", R{&M::argument<1>, &M::write_argument<1>}},
  {kMotionCommandIndex, 4, OC::kRecord, DT::kReal32, AC::kRw, false, 0, false, "Command", "Duration [s]", "s", R{&M::argument<2>, &M::write_argument<2>}},
  {0x2001, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 10, false, "Motion status", "Highest sub-index supported"},
  {0x2001, 1, OC::kRecord, DT::kUnsigned8, AC::kRo, false, 0, false, "Motion status", "Statusword", "", R{&M::state}},
  {0x2001, 2, OC::kRecord, DT::kUnsigned8, AC::kRo, false, 0, false, "Motion status", "Last command refusal", "", R{&M::last_refusal}},
  {0x2001, 3, OC::kRecord, DT::kUnsigned8, AC::kRo, false, 0, false, "Motion status", "Last move refusal", "", R{&M::last_move_refusal}},
  {0x2001, 4, OC::kRecord, DT::kUnsigned32, AC::kRo, false, 0, false, "Motion status", "Last move refusal detail", "", R{&M::last_move_detail}},
  {0x2001, 5, OC::kRecord, DT::kReal32, AC::kRo, false, 0, false, "Motion status", "Time left to tf [s]", "s", R{&M::time_to_tf}},
  {0x2001, 6, OC::kRecord, DT::kReal32, AC::kRo, false, 0, false, "Motion status", "Error at tf q1 [rad]", "rad", R{&M::e_at_tf<0>}},
  {0x2001, 7, OC::kRecord, DT::kReal32, AC::kRo, false, 0, false, "Motion status", "Error at tf q2 [rad]", "rad", R{&M::e_at_tf<1>}},
  {0x2001, 8, OC::kRecord, DT::kUnsigned32, AC::kRo, false, 0, false, "Motion status", "Fault code", "", R{&M::fault_code}},
  {0x2001, 9, OC::kRecord, DT::kInteger8, AC::kRo, false, 0, false, "Motion status", "Fault node", "", R{&M::fault_node}},
  {0x2001, 10, OC::kRecord, DT::kBoolean, AC::kRo, false, 0, false, "Motion status", "Admission check pending", "", R{&M::check_pending}},
  {kWaypointIndex, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 3, false, "Waypoint", "Highest sub-index supported"},
  {kWaypointIndex, 1, OC::kRecord, DT::kUnsigned32, AC::kRo, true, 0, false, "Waypoint", "Time [us since the waypoints start]", "us", R{&M::waypoint_t}},
  {kWaypointIndex, 2, OC::kRecord, DT::kInteger16, AC::kRo, true, 0, false, "Waypoint", "q1 [2^-13 rad]", "2^-13 rad", R{&M::waypoint_q<0>}},
  {kWaypointIndex, 3, OC::kRecord, DT::kInteger16, AC::kRo, true, 0, false, "Waypoint", "q2 [2^-13 rad]", "2^-13 rad", R{&M::waypoint_q<1>}},
  {0x2003, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 6, false, "Waypoint queue", "Highest sub-index supported"},
  {0x2003, 1, OC::kRecord, DT::kUnsigned8, AC::kRo, false, 0, false, "Waypoint queue", "Queued", "", R{&M::waypoints_queued}},
  {0x2003, 2, OC::kRecord, DT::kUnsigned32, AC::kRo, false, 0, false, "Waypoint queue", "Overflow count", "", R{&M::waypoint_overflows}},
  {0x2003, 3, OC::kRecord, DT::kUnsigned32, AC::kRo, false, 0, false, "Waypoint queue", "Underflow count", "", R{&M::waypoint_underflows}},
  {0x2003, 4, OC::kRecord, DT::kBoolean, AC::kRo, false, 0, false, "Waypoint queue", "Underflow now", "", R{&M::waypoint_underflow_now}},
  {0x2003, 5, OC::kRecord, DT::kUnsigned8, AC::kRo, false, 0, false, "Waypoint queue", "Last waypoint refusal", "", R{&M::last_waypoint_refusal}},
  {0x2003, 6, OC::kRecord, DT::kUnsigned32, AC::kRo, false, 0, false, "Waypoint queue", "Refused count", "", R{&M::waypoints_refused}},
  {0x2010, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 2, false, "Joint position actual value", "Highest sub-index supported"},
  {0x2010, 1, OC::kArray, DT::kInteger32, AC::kRo, true, 0, false, "Joint position actual value", "Joint 1 position [counts]"},
  {0x2010, 2, OC::kArray, DT::kInteger32, AC::kRo, true, 0, false, "Joint position actual value", "Joint 2 position [counts]"},
  {0x2011, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 2, false, "Joint velocity actual value", "Highest sub-index supported"},
  {0x2011, 1, OC::kArray, DT::kInteger32, AC::kRo, true, 0, false, "Joint velocity actual value", "Joint 1 velocity [1e-4 rad/s]"},
  {0x2011, 2, OC::kArray, DT::kInteger32, AC::kRo, true, 0, false, "Joint velocity actual value", "Joint 2 velocity [1e-4 rad/s]"},
  {0x2012, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 2, false, "Joint drive statusword", "Highest sub-index supported"},
  {0x2012, 1, OC::kArray, DT::kUnsigned16, AC::kRo, true, 0, false, "Joint drive statusword", "Joint 1 statusword"},
  {0x2012, 2, OC::kArray, DT::kUnsigned16, AC::kRo, true, 0, false, "Joint drive statusword", "Joint 2 statusword"},
  {0x2013, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 2, false, "Joint target torque", "Highest sub-index supported"},
  {0x2013, 1, OC::kArray, DT::kInteger16, AC::kRo, true, 0, false, "Joint target torque", "Joint 1 target torque [0.01 N m]"},
  {0x2013, 2, OC::kArray, DT::kInteger16, AC::kRo, true, 0, false, "Joint target torque", "Joint 2 target torque [0.01 N m]"},
  {0x2014, 0, OC::kArray, DT::kUnsigned8, AC::kConst, false, 2, false, "Joint controlword", "Highest sub-index supported"},
  {0x2014, 1, OC::kArray, DT::kUnsigned16, AC::kRo, true, 0, false, "Joint controlword", "Joint 1 controlword"},
  {0x2014, 2, OC::kArray, DT::kUnsigned16, AC::kRo, true, 0, false, "Joint controlword", "Joint 2 controlword"},
  {kLawParametersIndex, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 21, false, "Law parameters", "Highest sub-index supported"},
  {kLawParametersIndex, 1, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "n", "", R{&M::config_read<0>, &M::config_write<0>}},
  {kLawParametersIndex, 2, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "T_s", "s", R{&M::config_read<1>, &M::config_write<1>}},
  {kLawParametersIndex, 3, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "tf_s", "s", R{&M::config_read<2>, &M::config_write<2>}},
  {kLawParametersIndex, 4, OC::kRecord, DT::kInteger32, AC::kRw, false, kFromConfig, false, "Law parameters", "beta_p1", "", R{&M::config_read<3>, &M::config_write<3>}},
  {kLawParametersIndex, 5, OC::kRecord, DT::kInteger32, AC::kRw, false, kFromConfig, false, "Law parameters", "beta_p2", "", R{&M::config_read<4>, &M::config_write<4>}},
  {kLawParametersIndex, 6, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "K", "", R{&M::config_read<5>, &M::config_write<5>}},
  {kLawParametersIndex, 7, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "eps", "", R{&M::config_read<6>, &M::config_write<6>}},
  {kLawParametersIndex, 8, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "v", "", R{&M::config_read<7>, &M::config_write<7>}},
  {kLawParametersIndex, 9, OC::kRecord, DT::kUnsigned8, AC::kRw, false, kFromConfig, false, "Law parameters", "ntsmc_layer", "", R{&M::config_read<8>, &M::config_write<8>}},
  {kLawParametersIndex, 10, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "layer_dt_s", "s", R{&M::config_read<9>, &M::config_write<9>}},
  {kLawParametersIndex, 11, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "ntsmc_eps", "", R{&M::config_read<10>, &M::config_write<10>}},
  {kLawParametersIndex, 12, OC::kRecord, DT::kInteger32, AC::kRw, false, kFromConfig, false, "Law parameters", "delay_periods", "periods", R{&M::config_read<11>, &M::config_write<11>}},
  {kLawParametersIndex, 13, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "period_s", "s", R{&M::config_read<12>, &M::config_write<12>}},
  {kLawParametersIndex, 14, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "nominal.m1_kg", "kg", R{&M::config_read<13>, &M::config_write<13>}},
  {kLawParametersIndex, 15, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "nominal.m2_kg", "kg", R{&M::config_read<14>, &M::config_write<14>}},
  {kLawParametersIndex, 16, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "nominal.l1_m", "m", R{&M::config_read<15>, &M::config_write<15>}},
  {kLawParametersIndex, 17, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "nominal.l2_m", "m", R{&M::config_read<16>, &M::config_write<16>}},
  {kLawParametersIndex, 18, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "nominal.g_mps2", "m/s^2", R{&M::config_read<17>, &M::config_write<17>}},
  {kLawParametersIndex, 19, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "tau_min_s", "s", R{&M::config_read<18>, &M::config_write<18>}},
  {kLawParametersIndex, 20, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "max_abs_error_rad", "rad", R{&M::config_read<19>, &M::config_write<19>}},
  {kLawParametersIndex, 21, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Law parameters", "max_abs_velocity_radps", "rad/s", R{&M::config_read<20>, &M::config_write<20>}},
  {kLimitsIndex, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 8, false, "Limits", "Highest sub-index supported"},
  {kLimitsIndex, 1, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Limits", "joint[0].min_rad", "rad", R{&M::config_read<21>, &M::config_write<21>}},
  {kLimitsIndex, 2, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Limits", "joint[0].max_rad", "rad", R{&M::config_read<22>, &M::config_write<22>}},
  {kLimitsIndex, 3, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Limits", "joint[1].min_rad", "rad", R{&M::config_read<23>, &M::config_write<23>}},
  {kLimitsIndex, 4, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Limits", "joint[1].max_rad", "rad", R{&M::config_read<24>, &M::config_write<24>}},
  {kLimitsIndex, 5, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Limits", "duration_min_s", "s", R{&M::config_read<25>, &M::config_write<25>}},
  {kLimitsIndex, 6, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Limits", "duration_max_s", "s", R{&M::config_read<26>, &M::config_write<26>}},
  {kLimitsIndex, 7, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Limits", "torque_limit_Nm", "N m", R{&M::config_read<27>, &M::config_write<27>}},
  {kLimitsIndex, 8, OC::kRecord, DT::kReal32, AC::kRw, false, kFromConfig, false, "Limits", "arrival_tolerance_rad", "rad", R{&M::config_read<28>, &M::config_write<28>}},
  {0x2102, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 2, false, "Configuration source", "Highest sub-index supported"},
  {0x2102, 1, OC::kRecord, DT::kUnsigned8, AC::kRo, false, 0, false, "Configuration source", "Source at start (ConfigSource)", "", R{&M::config_source}},
  {0x2102, 2, OC::kRecord, DT::kUnsigned8, AC::kRo, false, 0, false, "Configuration source", "Detail (ConfigCheck status << 5 | detail)", "", R{&M::config_detail}},
  {0x2110, 0, OC::kVar, DT::kUnsigned32, AC::kConst, false, kFromConfig, false, "Telemetry divider", "Telemetry divider", "cycles", &ControlConfig::telemetry_divider},
  {0x2111, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 5, false, "Telemetry cycle", "Highest sub-index supported"},
  {0x2111, 1, OC::kRecord, DT::kUnsigned8, AC::kRo, true, 0, false, "Telemetry cycle", "Phase (1 TVSMC+alpha, 2 TVSMC, 3 NTSMC)"},
  {0x2111, 2, OC::kRecord, DT::kInteger16, AC::kRo, true, 0, false, "Telemetry cycle", "S joint 1 [1e-3]"},
  {0x2111, 3, OC::kRecord, DT::kInteger16, AC::kRo, true, 0, false, "Telemetry cycle", "S joint 2 [1e-3]"},
  {0x2111, 4, OC::kRecord, DT::kUnsigned16, AC::kRo, true, 0, false, "Telemetry cycle", "Time to tf [ms]"},
  {0x2111, 5, OC::kRecord, DT::kUnsigned8, AC::kRo, true, 0, false, "Telemetry cycle", "Bus state | motion state << 4 (bus 0 active 1 warning 2 passive 3 off; MotionState)"},
  {0x2112, 0, OC::kRecord, DT::kUnsigned8, AC::kConst, false, 5, false, "Telemetry status", "Highest sub-index supported"},
  {0x2112, 1, OC::kRecord, DT::kUnsigned8, AC::kRo, true, 0, false, "Telemetry status", "Fault code (TaskFault)"},
  {0x2112, 2, OC::kRecord, DT::kUnsigned8, AC::kRo, true, 0, false, "Telemetry status", "Fault node"},
  {0x2112, 3, OC::kRecord, DT::kUnsigned16, AC::kRo, true, 0, false, "Telemetry status", "Feedback age [us]"},
  {0x2112, 4, OC::kRecord, DT::kUnsigned16, AC::kRo, true, 0, false, "Telemetry status", "Late cycles"},
  {0x2112, 5, OC::kRecord, DT::kUnsigned16, AC::kRo, true, 0, false, "Telemetry status", "Incomplete cycles"},
};
// clang-format on

constexpr auto kTable = canopen::od::with_defaults(kRows, ServiceObjects{}, ControlConfig{});
constexpr Table<Entry> kDictionary = kTable.table();
constexpr size_t kEntries = kDictionary.size;

static_assert(kDictionary.well_formed(), "controller object dictionary: ordered, VAR sub 0, ARRAY/RECORD sub 0");

}  // namespace ftsmc::task::od
