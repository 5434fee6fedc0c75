// What a joint drive does between the true plant (double) and the wire
// (integers): encoder and velocity sampling, torque decoding. Shared by
// ftsmc-drive-sim and by ftsmc-sim's bus model, so that the two quantize
// identically (the lockstep equivalence test relies on it).
#pragma once

#include <cmath>
#include <cstdint>

#include "ftsmc/wire_units.hpp"

namespace ftsmc::plant {

// Nearest integer, saturated to int32.
inline int32_t round_sat_i32(double x) {
  if (!(x == x)) return 0;
  if (x >= 2147483647.0) return INT32_MAX;
  if (x <= -2147483648.0) return INT32_MIN;
  return static_cast<int32_t>(std::llround(x));
}

inline int32_t encoder_counts(double q_rad, const WireUnits& w) {
  constexpr double kTwoPi = 6.28318530717958647692;
  return round_sat_i32(q_rad * static_cast<double>(w.encoder_cpr) / kTwoPi);
}

inline int32_t velocity_raw(double dq_radps, const WireUnits& w) {
  return round_sat_i32(dq_radps / static_cast<double>(w.velocity_lsb_radps));
}

inline double torque_from_raw(int16_t raw, const WireUnits& w) {
  return static_cast<double>(raw) * static_cast<double>(w.torque_lsb_Nm);
}

}  // namespace ftsmc::plant
