// The generic object dictionary (canopen/od.hpp) and the controller's table
// (task/controller_od.hpp) are header-only and constexpr; this unit compiles
// them with the firmware's flags on every target (host and Cortex-M), where
// their static_asserts (order, ranges, defaults from ControlConfig{}) run.
// It emits no code: the image serves no SDO yet.
#include "ftsmc/canopen/od.hpp"
#include "ftsmc/task/controller_od.hpp"

namespace ftsmc::task::od {
static_assert(kEntries > 0, "the controller's table is compiled with the firmware's flags");
}  // namespace ftsmc::task::od
