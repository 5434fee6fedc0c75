// STM32G4 FDCAN driver (header: ftsmc/hal/stm32g4/fdcan.hpp). Untested on
// silicon; see docs/fdcan.md.
#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace ftsmc::hal::stm32g4 {

// Checked in every build, the cross build included.
static_assert(is_can_port_v<FdcanPort>, "FdcanPort must meet the CanPort contract (hal/can.hpp)");

const char* to_string(FdcanStatus s) {
  switch (s) {
    case FdcanStatus::kOk: return "ok";
    case FdcanStatus::kBitTimingInexact: return "bit_timing_inexact";
    case FdcanStatus::kTimeout: return "timeout";
    case FdcanStatus::kBadFilterList: return "bad_filter_list";
    case FdcanStatus::kConfigRejected: return "config_rejected";
  }
  return "unknown";
}

template class BasicFdcanPort<FdcanMmio>;

}  // namespace ftsmc::hal::stm32g4
