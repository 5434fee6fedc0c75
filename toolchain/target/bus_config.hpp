// The control task's configuration on a board: the defaults with the bus
// tuning (law::kBusTuning). One source for the footprint image and the
// NUCLEO-G474RE image.
#pragma once

#include "ftsmc/control_task.hpp"

namespace ftsmc::mcu {

// Built at compile time: the image holds the one configuration, not the
// defaults and then the tuning over them.
constexpr ControlConfig make_bus_config() {
  ControlConfig c;
  c.law = law::kBusTuning;
  return c;
}
constexpr ControlConfig kBusConfig = make_bus_config();

inline ControlConfig bus_config() { return kBusConfig; }

}  // namespace ftsmc::mcu
