// Host-only: wraps the float libm calls of the scenario (linked with
// -Wl,--wrap=sinf,--wrap=cosf,--wrap=expf,--wrap=powf) and moves each
// result by one ulp up or down, pseudo-randomly (seed from FTSMC_ULP_SEED).
// A libm that differs from glibc by up to one ulp, as newlib's does, moves
// the closed-loop summary by about as much as this does: the spread over a
// few seeds is the yardstick for the host-vs-target tolerance
// (mcu_checks.py scenario, docs/mcu.md).
#include <cmath>
#include <cstdint>
#include <cstdlib>

extern "C" {
float __real_sinf(float);
float __real_cosf(float);
float __real_expf(float);
float __real_powf(float, float);
}

namespace {
uint32_t g_state = 0;
bool g_init = false;

float nudge(float y) {
  if (!g_init) {
    const char* s = std::getenv("FTSMC_ULP_SEED");
    g_state = s != nullptr ? static_cast<uint32_t>(std::strtoul(s, nullptr, 10)) : 0u;
    g_init = true;
  }
  if (g_state == 0u) return y;  // seed 0: unperturbed
  g_state ^= g_state << 13;     // xorshift32
  g_state ^= g_state >> 17;
  g_state ^= g_state << 5;
  const int r = static_cast<int>(g_state % 3u);  // -1, 0, +1 ulp
  if (r == 0) return std::nextafter(y, -INFINITY);
  if (r == 1) return std::nextafter(y, INFINITY);
  return y;
}
}  // namespace

extern "C" {
float __wrap_sinf(float x) { return nudge(__real_sinf(x)); }
float __wrap_cosf(float x) { return nudge(__real_cosf(x)); }
float __wrap_expf(float x) { return nudge(__real_expf(x)); }
float __wrap_powf(float x, float y) { return nudge(__real_powf(x, y)); }
}
