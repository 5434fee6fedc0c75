// Worst-case CAN bus load of the per-cycle frame set.
//
// A classic frame with an 11-bit id and n data bytes has 47 + 8n bits
// (SOF, id, RTR, IDE, r0, DLC, data, CRC, delimiters, ACK, EOF, 3 bits of
// intermission); of these 34 + 8n (SOF .. CRC) are subject to bit stuffing,
// at worst one stuff bit per 4 after the first: floor((34 + 8n - 1) / 4)
// (Davis et al., "Controller Area Network schedulability analysis", 2007).
#pragma once

#include <cstdint>

namespace ftsmc::canopen {

constexpr uint32_t worst_case_frame_bits(uint32_t data_bytes) {
  return 47u + 8u * data_bytes + (34u + 8u * data_bytes - 1u) / 4u;
}

// One cycle: SYNC (0 bytes); per drive TPDO1 (8 bytes: position, velocity),
// TPDO2 (2 bytes: statusword, so that the controller sees every cycle
// whether the drive is still operation enabled) and RPDO1 (4 bytes).
constexpr uint32_t kSyncBytes = 0;
constexpr uint32_t kTpdo1Bytes = 8;
constexpr uint32_t kTpdo2Bytes = 2;
constexpr uint32_t kRpdo1Bytes = 4;

constexpr uint32_t cycle_bits(uint32_t drives) {
  return worst_case_frame_bits(kSyncBytes) +
         drives * (worst_case_frame_bits(kTpdo1Bytes) + worst_case_frame_bits(kTpdo2Bytes) +
                   worst_case_frame_bits(kRpdo1Bytes));
}

// The controller's telemetry (task/telemetry.hpp): two 8-byte TPDOs per
// `divider` cycles, in bits per cycle (a float: 270 / divider is not whole).
constexpr float telemetry_bits_per_cycle(uint32_t divider) {
  return divider == 0 ? 0.0f
                      : 2.0f * static_cast<float>(worst_case_frame_bits(8)) / static_cast<float>(divider);
}

// Percent of the bus occupied, as float: 100 * bits/cycle * cycles/s / bit/s.
constexpr float bus_load_percent(uint32_t drives, uint32_t rate_hz, uint32_t bitrate_bps) {
  return 100.0f * static_cast<float>(cycle_bits(drives)) * static_cast<float>(rate_hz) /
         static_cast<float>(bitrate_bps);
}

constexpr float bus_load_percent(uint32_t drives, uint32_t rate_hz, uint32_t bitrate_bps,
                                 uint32_t telemetry_divider) {
  return 100.0f * (static_cast<float>(cycle_bits(drives)) + telemetry_bits_per_cycle(telemetry_divider)) *
         static_cast<float>(rate_hz) / static_cast<float>(bitrate_bps);
}

// 55 + 2 * (135 + 75 + 95) = 665 bit per cycle: 66.5 % at 1 kHz, 1 Mbit/s
// (515 bit = 51.5 % before TPDO2 was added).
static_assert(cycle_bits(2) == 665, "per-cycle worst case of the documented frame set");
static_assert(bus_load_percent(2, 1000, 1000000) < 70.0f, "bus load budget: 70 % at 1 kHz");
// With telemetry every 20 cycles (the default): 665 + 13.5 = 678.5 bit, 67.85 %;
// at the smallest divider accepted (8): 665 + 33.75 = 698.75 bit, 69.9 %.
static_assert(bus_load_percent(2, 1000, 1000000, 20) < 70.0f, "default telemetry within the budget");
static_assert(bus_load_percent(2, 1000, 1000000, 8) < 70.0f, "smallest telemetry divider within the budget");
static_assert(bus_load_percent(2, 1000, 1000000, 7) > 70.0f, "divider 7 would exceed it: keep the minimum at 8");

}  // namespace ftsmc::canopen
