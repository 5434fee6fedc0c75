// The last check between the law and the wire (PX4's pattern: the caller
// guards what reaches the HAL): a non-finite torque becomes 0, anything
// beyond the limit is clamped to it. The law already returns finite values;
// this holds even if it did not.
#pragma once

#include "ftsmc/math.hpp"

namespace ftsmc::task {

// limit_Nm > 0 and finite (ControlConfig validation).
inline float guard_torque(float u_Nm, float limit_Nm) {
  if (!is_finite(u_Nm)) return 0.0f;
  if (u_Nm > limit_Nm) return limit_Nm;
  if (u_Nm < -limit_Nm) return -limit_Nm;
  return u_Nm;
}

}  // namespace ftsmc::task
