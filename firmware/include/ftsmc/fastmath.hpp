// e^x and rational powers a^(num/den) in float, without libm.
//
// Why not newlib's expf (TVSMC, e^{-q~}) and powf (NTSMC, |dq~|^(2-beta)):
// powf is a large part of an NTSMC step on Cortex-M4F, and glibc and newlib
// round differently, so host and MCU would disagree in the last bit. These
// are the same code on every ISA (plain IEEE single +, -, *, /; build with
// -ffp-contract=off on both sides for bit-identical results) and a few tens
// of instructions each on the M4F (toolchain/bench-insns.sh and docs/mcu.md,
// "Instructions per step", give the figures).
//
// Accuracy against double-precision std::exp / std::pow ("ulp" = unit in
// the last place of the exact result rounded to float, 2^-149 for subnormal
// results). tests/unit/fastmath_test.cpp asserts these bounds over dense
// sweeps of the whole domain (every binade, a prime stride through the bit
// patterns):
//   exp_f:     <= 1.5 ulp for every x in [-103.9, 88.72] (finite result);
//              the test checks every float of that range with
//              FTSMC_FASTMATH_EXHAUSTIVE=1 (the measured maximum: docs/mcu.md);
//   pow_ratio: <= 3.5 ulp for every finite a >= 0 and 0 < num < den < 2^31,
//              swept over 14 exponents (1/3, 3/5, 5/7, 13/15, 97/99, ...,
//              2147483645/2147483647).
// For comparison, newlib's and glibc's expf/powf are within 1 ulp.
#pragma once

#include <cstdint>

namespace ftsmc {

// e^x. Exact special cases: NaN -> NaN, x > 88.7228 (e^x > FLT_MAX) ->
// +Inf, x < -103.98 (e^x below half the smallest subnormal) -> 0.
// Method: x = k ln2 + r with |r| <= ln2/2 (two-part ln2, Cody-Waite, exact
// for |k| <= 2^15), e^r by its Taylor series to r^7 (truncation < 6e-9
// relative), then the exact scaling by 2^k.
float exp_f(float x);

// The exponent num/den of pow_ratio(), with its float forms computed once
// (arm() does it, so the step does not divide). 0 < num < den.
struct RatioExponent {
  int32_t num = 1;
  int32_t den = 2;
  float num_f = 1.0f;     // num, rounded to float
  float inv_den = 0.5f;   // 1/den, rounded to float
  float ratio = 0.5f;     // num/den, rounded to float (the estimate of the integer part)
};

constexpr RatioExponent make_ratio_exponent(int32_t num, int32_t den) {
  RatioExponent x;
  x.num = num;
  x.den = den;
  x.num_f = static_cast<float>(num);
  x.inv_den = 1.0f / static_cast<float>(den);
  x.ratio = static_cast<float>(num) / static_cast<float>(den);
  return x;
}

// a^(num/den) for 0 < num < den (an exponent in (0, 1), as 2 - beta of the
// NTSMC law with beta = p1/p2 in (1, 2): num = 2 p2 - p1, den = p2).
// a = 0 -> 0, a = +Inf -> +Inf, a < 0 or NaN -> NaN; any other exponent
// (num <= 0 or num >= den) -> NaN, so a caller's finite check faults.
// Method: a = 2^k m with m in [sqrt(1/2), sqrt(2)), ln m by the atanh series
// in s = (m-1)/(m+1) to s^9 (|s| <= 0.172, truncation < 3e-9); the integer
// part of k num/den is taken exactly in integer arithmetic,
//   k num = j den + rem, 0 <= rem < den,
// so a^(num/den) = 2^j e^z with z = (rem ln2 + num ln m)/den in
// (-ln2/2, 3 ln2/2); one exact subtraction of ln2 brings z into
// [-ln2/2, ln2/2], and e^z is exp_f's polynomial. No error grows with |k|
// (|ln a| up to 103): the rounding happens only in z, which is below 1.04.
float pow_ratio(float a, const RatioExponent& x);

}  // namespace ftsmc
