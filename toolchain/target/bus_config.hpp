// The control task's configuration on a board: the defaults with the bus
// tuning (docs/paper-reproduction.md, section 4). One source for the
// footprint image and the NUCLEO-G474RE image.
#pragma once

#include "ftsmc/control_task.hpp"

namespace ftsmc::mcu {

inline ControlConfig bus_config() {
  ControlConfig c;
  c.law.v = 19.5f;
  c.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  c.law.eps = 0.01f;
  c.law.layer_dt_s = 0.004f;
  return c;
}

}  // namespace ftsmc::mcu
