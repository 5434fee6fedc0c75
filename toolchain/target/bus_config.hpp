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

// Service mode with ControlConfig::motion_check_samples_per_cycle = 0: the
// samples of a pending torque check the idle loop computes after each
// cycle (ControlTask::advance_admission). A fixed count per period, so the
// cycle a move starts in does not depend on the loop's speed: 257 samples
// take 9 periods. Its cost per period is at most this many times one
// sample's (docs/mcu.md, "Service mode on the target").
constexpr int32_t kIdleCheckSamples = 32;

}  // namespace ftsmc::mcu
