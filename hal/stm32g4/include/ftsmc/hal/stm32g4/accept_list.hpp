// The FDCAN acceptance list (FdcanConfig::accept) from a list of 11-bit ids
// that the caller's protocol exports; this driver knows frames and ids, not
// what they mean. The control task's list is ftsmc::task::rx_ids()
// (firmware/include/ftsmc/task/rx_ids.hpp):
//
//   cfg.accept = ftsmc::hal::stm32g4::accept_list(ftsmc::task::rx_ids(control_config.node_id));
//
// Ids: any type with `id[]` and `count`. Header-only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace ftsmc::hal::stm32g4 {

// An empty list (count 0, which FdcanPort::init refuses) when the list is
// empty, longer than kMaxStdIds or holds an id above 0x7FF.
template <class Ids>
constexpr StdIdList accept_list(const Ids& ids) {
  StdIdList l;
  for (size_t i = 0; i < ids.count; ++i) {
    if (!l.add(ids.id[i])) return StdIdList{};
  }
  return l;
}

}  // namespace ftsmc::hal::stm32g4
