// The control task's configuration on a board: the defaults with the bus
// tuning (law::kBusTuning). One source for the
// footprint image and the NUCLEO-G474RE image.
#pragma once

#include "ftsmc/control_task.hpp"

namespace ftsmc::mcu {

inline ControlConfig bus_config() {
  ControlConfig c;
  c.law = law::kBusTuning;
  return c;
}

}  // namespace ftsmc::mcu
