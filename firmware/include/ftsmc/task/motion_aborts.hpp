// The SDO abort code of every refusal of the motion core (docs/motion.md,
// "SDO abort codes"): one table for command, move and waypoint refusals and
// for the ParamStatus / LimitsStatus of a configuration write. The SDO
// server of service mode (task/service.hpp, task/controller_od.hpp) answers
// from it; tests/protocol/service_test.cpp checks it row by row against the
// tables of docs/motion.md.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/motion/limits.hpp"
#include "ftsmc/motion/move.hpp"
#include "ftsmc/motion/supervisor.hpp"
#include "ftsmc/motion/waypoints.hpp"

namespace ftsmc::task {

// CiA 301 abort codes the motion objects use besides cia301.hpp's.
constexpr uint32_t kSdoAbortIncompatible = 0x06040043;  // general parameter incompatibility
constexpr uint32_t kSdoAbortTooHigh = 0x06090031;       // value of parameter written too high
constexpr uint32_t kSdoAbortTooLow = 0x06090032;        // value of parameter written too low
constexpr uint32_t kSdoAbortMaxBelowMin = 0x06090036;   // maximum value is less than minimum value
constexpr uint32_t kSdoAbortNotStored = 0x08000020;     // data cannot be transferred or stored
constexpr uint32_t kSdoAbortGeneral = 0x08000000;       // general error
constexpr uint32_t kSdoAbortHardware = 0x06060000;      // access failed due to a hardware error

// 0x1010 / 0x1011 (docs/motion.md, the last rows of "SDO abort codes"): a
// wrong signature, the storage backend failed (or the task has none), a
// store while moving.
constexpr uint32_t kStoreAbortSignature = kSdoAbortNotStored;
constexpr uint32_t kStoreAbortBackend = kSdoAbortHardware;
constexpr uint32_t kStoreAbortMoving = canopen::kSdoAbortState;

// A fault reset (or a hold from stopped) whose walk of the drives latched a
// fault before the first cycle (service mode, task/running.hpp): the
// command did not take effect; 0x2001 says which fault.
constexpr uint32_t kResetAbortWalkFailed = kSdoAbortGeneral;

// Which numbered enum a row's code belongs to. Numbered.
enum class RefusalKind : uint8_t {
  kCommand = 1,   // motion::CommandRefusal
  kMove = 2,      // motion::MoveRefusal
  kWaypoint = 3,  // motion::WaypointRefusal
  kParam = 4,     // law::ParamStatus of a configuration write
  kLimits = 5,    // motion::LimitsStatus of a configuration write
};

// Where the refused value lies: above its range, below it, or at zero (a
// period of 0 with delay compensation is an incompatibility, not a range).
enum class Side : uint8_t { kAbove = 0, kBelow = 1, kZero = 2 };

struct RefusalAbort {
  RefusalKind kind;
  uint8_t code;
  uint32_t above;
  uint32_t below;
  uint32_t at_zero;
};

constexpr RefusalAbort same(RefusalKind k, uint8_t code, uint32_t abort) { return {k, code, abort, abort, abort}; }
constexpr RefusalAbort ranged(RefusalKind k, uint8_t code) {
  return {k, code, kSdoAbortTooHigh, kSdoAbortTooLow, kSdoAbortTooLow};
}

using RK = RefusalKind;
constexpr uint32_t kInvalid = canopen::kSdoAbortRange;  // 0x06090030 invalid value
constexpr uint32_t kState = canopen::kSdoAbortState;    // 0x08000022 present device state

// clang-format off
constexpr RefusalAbort kRefusalAborts[] = {
  same(RK::kCommand, 1, kInvalid), same(RK::kCommand, 2, kInvalid),
  same(RK::kCommand, 3, kState), same(RK::kCommand, 5, kState), same(RK::kCommand, 6, kSdoAbortHardware),
  same(RK::kMove, 1, kState), same(RK::kMove, 2, kInvalid), ranged(RK::kMove, 3), ranged(RK::kMove, 4),
  same(RK::kMove, 5, kSdoAbortIncompatible), same(RK::kMove, 6, kState),
  same(RK::kMove, 7, kSdoAbortIncompatible), same(RK::kMove, 8, kSdoAbortIncompatible),
  same(RK::kWaypoint, 1, kInvalid), same(RK::kWaypoint, 2, kSdoAbortNotStored),
  same(RK::kWaypoint, 3, kSdoAbortTooLow), same(RK::kWaypoint, 4, kSdoAbortTooLow), ranged(RK::kWaypoint, 5),
  same(RK::kWaypoint, 6, kSdoAbortTooHigh),
  same(RK::kParam, 1, kInvalid), same(RK::kParam, 2, kSdoAbortTooLow), same(RK::kParam, 3, kSdoAbortTooLow),
  same(RK::kParam, 4, kSdoAbortTooLow), same(RK::kParam, 5, kSdoAbortIncompatible),
  same(RK::kParam, 6, kInvalid), same(RK::kParam, 7, kInvalid), same(RK::kParam, 8, kSdoAbortIncompatible),
  same(RK::kParam, 9, kSdoAbortTooLow), same(RK::kParam, 10, kSdoAbortTooLow), same(RK::kParam, 11, kSdoAbortTooLow),
  same(RK::kParam, 12, kSdoAbortTooLow), same(RK::kParam, 13, kSdoAbortIncompatible), ranged(RK::kParam, 14),
  same(RK::kParam, 15, kSdoAbortTooLow), ranged(RK::kParam, 16), same(RK::kParam, 17, kInvalid),
  same(RK::kParam, 18, kSdoAbortTooHigh), ranged(RK::kParam, 19),
  {RK::kParam, 20, kSdoAbortTooHigh, kSdoAbortTooLow, kSdoAbortIncompatible},
  same(RK::kParam, 21, kSdoAbortTooLow),
  same(RK::kLimits, 1, kInvalid), same(RK::kLimits, 2, kSdoAbortMaxBelowMin), ranged(RK::kLimits, 3),
  same(RK::kLimits, 4, kSdoAbortTooLow), same(RK::kLimits, 5, kSdoAbortMaxBelowMin),
  same(RK::kLimits, 6, kSdoAbortTooHigh), same(RK::kLimits, 7, kSdoAbortTooLow),
  same(RK::kLimits, 8, kSdoAbortTooLow),
};
// clang-format on

// The abort of a refusal; kSdoAbortGeneral for a code the table lacks.
constexpr uint32_t refusal_abort(RefusalKind k, uint8_t code, Side side) {
  for (const RefusalAbort& r : kRefusalAborts) {
    if (r.kind == k && r.code == code) return side == Side::kAbove ? r.above : side == Side::kBelow ? r.below : r.at_zero;
  }
  return kSdoAbortGeneral;
}

// A refused command: a move refusal by its detail's kDetailAboveMax bit.
constexpr uint32_t command_abort(motion::CommandRefusal r, motion::MoveRefusal m, uint32_t detail) {
  if (r == motion::CommandRefusal::kMoveRefused) {
    const Side side = (detail & motion::kDetailAboveMax) != 0 ? Side::kAbove : Side::kBelow;
    return refusal_abort(RefusalKind::kMove, static_cast<uint8_t>(m), side);
  }
  return refusal_abort(RefusalKind::kCommand, static_cast<uint8_t>(r), Side::kBelow);
}

// A configuration write refused with `status` (a ParamStatus or LimitsStatus
// value): the side is the written value's sign, the ranges in question all
// starting at zero (or symmetric about it: the joint bounds).
constexpr Side side_of(float written) {
  return written > 0.0f ? Side::kAbove : written < 0.0f ? Side::kBelow : Side::kZero;
}

}  // namespace ftsmc::task
