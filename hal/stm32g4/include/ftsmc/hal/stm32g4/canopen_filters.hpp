// The 11-bit ids the control task receives, as one list for the FDCAN
// acceptance filters: for each drive node n, TPDO1 (0x180 + n), SDO server
// response (0x580 + n), heartbeat/boot-up (0x700 + n), EMCY (0x080 + n) and
// TPDO2 (0x280 + n, the statusword the task checks every cycle).
// The function codes are the firmware's (canopen/cia301.hpp), the node ids
// the task's (ControlConfig::node_id): one source for both. SYNC (0x080) is
// sent by the task, not received; RPDO1/SDO requests/NMT are sent only.
//
//   cfg.accept = ftsmc::hal::stm32g4::controller_rx_ids(control_config.node_id);
//
// Header-only; a target that includes it links ftsmc::firmware (for the
// header) and ftsmc::fdcan.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace ftsmc::hal::stm32g4 {

// Function codes of the frames the control task consumes (its on_frame
// dispatch): the list the filters are built from.
constexpr uint32_t kControllerRxFunctionCodes[] = {canopen::kCobTpdo1, canopen::kCobSdoTx,
                                                   canopen::kCobHeartbeat, canopen::kCobEmcy,
                                                   canopen::kCobTpdo2};

// An empty list (count 0, which FdcanPort::init refuses) when a node id is
// outside 1..127.
template <size_t N>
constexpr StdIdList controller_rx_ids(const uint8_t (&node_id)[N]) {
  StdIdList l;
  for (size_t i = 0; i < N; ++i) {
    if (!canopen::node_id_valid(node_id[i])) return StdIdList{};
    for (uint32_t fc : kControllerRxFunctionCodes) {
      if (!l.add(canopen::cob_id(fc, node_id[i]))) return StdIdList{};
    }
  }
  return l;
}

}  // namespace ftsmc::hal::stm32g4
