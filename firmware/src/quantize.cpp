#include "ftsmc/quantize.hpp"

#include <cmath>

namespace ftsmc {

bool to_fixed(float value, float lsb, int32_t& out) {
  if (!is_finite(value) || !is_finite(lsb) || !(lsb > 0.0f)) return false;
  const float scaled = value / lsb;
  // 2147483520 is the largest float below 2^31: the comparison and the
  // conversion below are both exact, so no out-of-range float->int cast (UB).
  constexpr float kMax = 2147483520.0f;
  if (!is_finite(scaled) || scaled >= kMax) {
    out = (is_finite(scaled) || scaled > 0.0f) ? INT32_MAX : INT32_MIN;
    return true;
  }
  if (scaled <= -kMax) {
    out = INT32_MIN;
    return true;
  }
  out = static_cast<int32_t>(std::lround(scaled));
  return true;
}

}  // namespace ftsmc
