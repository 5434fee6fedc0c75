// Host-only: wraps the elementary functions of the scenario and moves each
// result by one ulp up or down, pseudo-randomly (seed from FTSMC_ULP_SEED;
// 0 = unperturbed). Linked with
//   -Wl,--wrap=sinf,--wrap=cosf,--wrap=expf,--wrap=powf   (libm, if called)
//   -Wl,--wrap=<mangled ftsmc::exp_f, ftsmc::pow_ratio, ftsmc::sin_cos>
// The law once called libm's expf/powf, where glibc and newlib differ by up
// to one ulp; it now calls the project's own exp_f/pow_ratio/sin_cos (the
// same bits on both ISAs), so the libm wraps see no calls and the ftsmc
// wraps perturb those functions instead: an implementation one ulp
// different (another libm, an FMA-contracted build) moves the closed-loop
// summary by about as much as this does. The spread over a few seeds is the
// yardstick for the host-vs-target tolerance (mcu_checks.py scenario,
// docs/mcu.md).
#include <cmath>
#include <cstdint>
#include <cstdlib>

#include "ftsmc/fastmath.hpp"
#include "ftsmc/math.hpp"

extern "C" {
float __real_sinf(float);
float __real_cosf(float);
float __real_expf(float);
float __real_powf(float, float);
float __real__ZN5ftsmc5exp_fEf(float);
float __real__ZN5ftsmc9pow_ratioEfRKNS_13RatioExponentE(float, const ftsmc::RatioExponent&);
ftsmc::SinCos __real__ZN5ftsmc7sin_cosEf(float);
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
float __wrap__ZN5ftsmc5exp_fEf(float x) { return nudge(__real__ZN5ftsmc5exp_fEf(x)); }
float __wrap__ZN5ftsmc9pow_ratioEfRKNS_13RatioExponentE(float a, const ftsmc::RatioExponent& x) {
  return nudge(__real__ZN5ftsmc9pow_ratioEfRKNS_13RatioExponentE(a, x));
}
ftsmc::SinCos __wrap__ZN5ftsmc7sin_cosEf(float x) {
  const ftsmc::SinCos r = __real__ZN5ftsmc7sin_cosEf(x);
  return {nudge(r.sin), nudge(r.cos)};
}
}
