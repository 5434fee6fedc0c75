// Fixed-point conversions shared by the bus codec and the in-process
// simulator, so that both quantize feedback and commands identically.
#pragma once

#include <cstdint>

#include "ftsmc/math.hpp"

namespace ftsmc {

// Rounds value / lsb to the nearest integer, saturating at the int32 range.
// Returns false (out untouched) for a non-finite value or a non-positive lsb.
bool to_fixed(float value, float lsb, int32_t& out);
constexpr float from_fixed(int32_t raw, float lsb) { return static_cast<float>(raw) * lsb; }

// Encoder: angle in rad <-> counts at `cpr` counts per revolution.
constexpr float kTwoPi = 6.28318530717958647692f;
constexpr float counts_lsb_rad(uint32_t cpr) { return kTwoPi / static_cast<float>(cpr); }

}  // namespace ftsmc
