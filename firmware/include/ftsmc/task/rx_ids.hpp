// The 11-bit ids the control task receives: for each drive node n, TPDO1
// (0x180 + n, feedback), SDO server response (0x580 + n), heartbeat/boot-up
// (0x700 + n), EMCY (0x080 + n) and TPDO2 (0x280 + n, the statusword checked
// every cycle). ControlTask::on_frame dispatches exactly these function
// codes; every receive filter is built from this list (the SocketCAN
// filters of ftsmc-controller, the FDCAN acceptance list of a board), so a
// filter cannot drop a frame the task needs. A task with service mode
// (control_task.hpp, kService) also receives the SDO requests to its own
// node (0x600 + own node id) and its waypoint RPDO (0x200 + own node id,
// canopen/pdo_map.hpp): rx_ids(node_id, own_node_id). Neither collides with
// a drive's id: ControlConfig's validate() keeps own_node_id off the drives'
// node ids, and the drives' RPDO1 (0x200 + drive node) is sent only. SYNC,
// RPDO1, SDO requests to the drives and NMT are sent only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task {

constexpr uint32_t kRxFunctionCodes[] = {canopen::kCobTpdo1, canopen::kCobSdoTx, canopen::kCobHeartbeat,
                                         canopen::kCobEmcy, canopen::kCobTpdo2};
constexpr size_t kRxFunctionCodeCount = sizeof kRxFunctionCodes / sizeof kRxFunctionCodes[0];

// What service mode adds: the SDO requests and the waypoint RPDO of its own node.
constexpr uint32_t kOwnRxFunctionCodes[] = {canopen::kCobSdoRx, canopen::kCobRpdo1};
constexpr size_t kOwnRxFunctionCodeCount = sizeof kOwnRxFunctionCodes / sizeof kOwnRxFunctionCodes[0];

struct RxIds {
  uint32_t id[kDrives * kRxFunctionCodeCount + kOwnRxFunctionCodeCount] = {};
  size_t count = 0;
};

// Empty (count 0) when a node id is outside 1..127.
template <size_t N>
constexpr RxIds rx_ids(const uint8_t (&node_id)[N]) {
  static_assert(N <= kDrives, "at most kDrives drives");
  RxIds l;
  for (size_t i = 0; i < N; ++i) {
    if (!canopen::node_id_valid(node_id[i])) return RxIds{};
    for (uint32_t fc : kRxFunctionCodes) l.id[l.count++] = canopen::cob_id(fc, node_id[i]);
  }
  return l;
}

// The same and the ids of own_node_id (service mode's SDO server and waypoint RPDO).
template <size_t N>
constexpr RxIds rx_ids(const uint8_t (&node_id)[N], uint8_t own_node_id) {
  RxIds l = rx_ids(node_id);
  if (l.count == 0 || !canopen::node_id_valid(own_node_id)) return RxIds{};
  for (uint32_t fc : kOwnRxFunctionCodes) l.id[l.count++] = canopen::cob_id(fc, own_node_id);
  return l;
}

}  // namespace ftsmc::task
