// Maximum error of exp_f and pow_ratio (ftsmc/fastmath.hpp) against
// double-precision std::exp / std::pow, over their whole domains: dense
// sweeps through the float bit patterns (a prime stride, so every mantissa
// pattern class and every binade is visited), plus the special cases.
// FTSMC_FASTMATH_EXHAUSTIVE=1 visits every float instead (minutes).
// The bounds asserted here are the ones stated in fastmath.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "ftsmc/fastmath.hpp"

namespace ftsmc {
namespace {

constexpr double kExpMaxUlp = 1.5;  // fastmath.hpp: exp_f <= 1.5 ulp
constexpr double kPowMaxUlp = 3.5;  // fastmath.hpp: pow_ratio <= 3.5 ulp

float float_of(uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// The ulp of the exact result r rounded to float (2^-149 when subnormal).
double ulp_of(double r) {
  const double a = std::fabs(r);
  if (a < static_cast<double>(std::numeric_limits<float>::min())) return std::ldexp(1.0, -149);
  int e = 0;
  std::frexp(static_cast<double>(static_cast<float>(a)), &e);
  return std::ldexp(1.0, e - 24);
}

uint32_t stride(uint32_t dense) {
  const char* s = std::getenv("FTSMC_FASTMATH_EXHAUSTIVE");
  return (s != nullptr && s[0] == '1') ? 1u : dense;
}

struct Worst {
  double ulp = 0.0;
  float at = 0.0f;
  void add(double err_ulp, float x) {
    if (err_ulp > ulp) {
      ulp = err_ulp;
      at = x;
    }
  }
};

TEST(FastMathTest, ExpIsWithinItsStatedUlpBoundOverItsWholeDomain) {
  // Every float x with a finite, nonzero e^x: [-103.9, 88.72], both signs,
  // all binades (the tiny |x| included: there e^x rounds to 1 or 1 - ulp).
  Worst w;
  uint64_t n = 0;
  const uint32_t step = stride(61);
  for (uint64_t u = 0; u < 0x100000000ull; u += step) {
    const float x = float_of(static_cast<uint32_t>(u));
    if (!(x >= -103.9f && x <= 88.72f)) continue;
    const double r = std::exp(static_cast<double>(x));
    w.add(std::fabs(static_cast<double>(exp_f(x)) - r) / ulp_of(r), x);
    ++n;
  }
  std::printf("exp_f: %llu points, max error %.3f ulp at x = %.9g\n",
              static_cast<unsigned long long>(n), w.ulp, static_cast<double>(w.at));
  EXPECT_GT(n, 100000000ull / step);
  EXPECT_LE(w.ulp, kExpMaxUlp) << "at x = " << w.at;
  // The law's operating range, |x| <= 20 (max_abs_error_rad <= 20), and a
  // bound that a plain Taylor series without range reduction would miss.
  EXPECT_LE(std::fabs(static_cast<double>(exp_f(20.0f)) - std::exp(20.0)) / ulp_of(std::exp(20.0)),
            kExpMaxUlp);
}

TEST(FastMathTest, ExpSpecialCases) {
  const float kInf = std::numeric_limits<float>::infinity();
  EXPECT_EQ(exp_f(0.0f), 1.0f);
  EXPECT_EQ(exp_f(-0.0f), 1.0f);
  EXPECT_EQ(exp_f(88.8f), kInf);
  EXPECT_EQ(exp_f(kInf), kInf);
  EXPECT_EQ(exp_f(-kInf), 0.0f);
  EXPECT_EQ(exp_f(-104.0f), 0.0f);
  EXPECT_TRUE(std::isnan(exp_f(std::numeric_limits<float>::quiet_NaN())));
  // Largest finite result: e^88.72 = 3.38e38, finite.
  EXPECT_TRUE(std::isfinite(exp_f(88.72f)));
  EXPECT_GT(exp_f(88.72f), 3.3e38f);
  // Subnormal results: e^-100 = 3.7e-44, 26 subnormal steps of 1.4e-45.
  EXPECT_NEAR(static_cast<double>(exp_f(-100.0f)), std::exp(-100.0), ulp_of(std::exp(-100.0)));
}

// Exponents num/den as the law uses them (num = 2 p2 - p1, den = p2 for
// beta = p1/p2: 5/3 -> 1/3, 7/5 -> 3/5, 9/7 -> 5/7, ...) and extremes.
struct Ratio {
  int32_t num, den;
};
constexpr Ratio kRatios[] = {
    {1, 3}, {3, 5}, {1, 5}, {5, 7}, {3, 7}, {1, 7}, {7, 9}, {13, 15}, {1, 99}, {97, 99},
    {3, 2147483647}, {2147483645, 2147483647}, {715827883, 1073741825}, {999999997, 999999999}};

TEST(FastMathTest, PowRatioIsWithinItsStatedUlpBoundForEveryPositiveFloat) {
  for (const Ratio& q : kRatios) {
    const RatioExponent x = make_ratio_exponent(q.num, q.den);
    const double xd = static_cast<double>(q.num) / static_cast<double>(q.den);
    Worst w;
    uint64_t n = 0;
    // 1/3 (the printed beta = 5/3) densest; every positive finite float,
    // subnormals included.
    const uint32_t step = stride(q.num == 1 && q.den == 3 ? 127u : 2003u);
    for (uint64_t u = 1; u < 0x7F800000ull; u += step) {
      const float a = float_of(static_cast<uint32_t>(u));
      const double r = std::pow(static_cast<double>(a), xd);
      w.add(std::fabs(static_cast<double>(pow_ratio(a, x)) - r) / ulp_of(r), a);
      ++n;
    }
    std::printf("pow_ratio %d/%d: %llu points, max error %.3f ulp at a = %.9g\n", q.num, q.den,
                static_cast<unsigned long long>(n), w.ulp, static_cast<double>(w.at));
    EXPECT_LE(w.ulp, kPowMaxUlp) << q.num << "/" << q.den << " at a = " << w.at;
  }
}

TEST(FastMathTest, CubeRootIsWithinTheBoundOverTheLawsVelocityRange) {
  // |dq~| in [1e-6, 200] rad/s, every float (the NTSMC phase's range with
  // the default max_abs_velocity_radps = 100 and a reference speed below it).
  const RatioExponent x = make_ratio_exponent(1, 3);
  Worst w;
  uint32_t lo, hi;
  const float a_lo = 1e-6f, a_hi = 200.0f;
  std::memcpy(&lo, &a_lo, sizeof lo);
  std::memcpy(&hi, &a_hi, sizeof hi);
  const uint32_t step = stride(13);
  for (uint32_t u = lo; u <= hi; u += step) {
    const float a = float_of(u);
    const double r = std::cbrt(static_cast<double>(a));
    w.add(std::fabs(static_cast<double>(pow_ratio(a, x)) - r) / ulp_of(r), a);
  }
  std::printf("pow_ratio 1/3 on [1e-6, 200]: max error %.3f ulp at a = %.9g\n", w.ulp,
              static_cast<double>(w.at));
  EXPECT_LE(w.ulp, kPowMaxUlp) << "at a = " << w.at;
}

TEST(FastMathTest, PowRatioSpecialCasesAndInvalidExponents) {
  const float kInf = std::numeric_limits<float>::infinity();
  const RatioExponent third = make_ratio_exponent(1, 3);
  EXPECT_EQ(pow_ratio(0.0f, third), 0.0f);
  EXPECT_EQ(pow_ratio(1.0f, third), 1.0f);
  EXPECT_EQ(pow_ratio(8.0f, third), 2.0f);
  EXPECT_EQ(pow_ratio(kInf, third), kInf);
  EXPECT_TRUE(std::isnan(pow_ratio(-1.0f, third)));
  EXPECT_TRUE(std::isnan(pow_ratio(std::numeric_limits<float>::quiet_NaN(), third)));
  // Exponents outside (0, 1) are refused with NaN, not approximated.
  EXPECT_TRUE(std::isnan(pow_ratio(2.0f, make_ratio_exponent(3, 3))));
  EXPECT_TRUE(std::isnan(pow_ratio(2.0f, make_ratio_exponent(5, 3))));
  EXPECT_TRUE(std::isnan(pow_ratio(2.0f, make_ratio_exponent(0, 3))));
  EXPECT_TRUE(std::isnan(pow_ratio(2.0f, make_ratio_exponent(-1, 3))));
  // Subnormal input: (2^-149)^(1/3) = 2^(-149/3), a normal float.
  const float dmin = std::numeric_limits<float>::denorm_min();
  const double r = std::pow(std::ldexp(1.0, -149), 1.0 / 3.0);
  EXPECT_NEAR(static_cast<double>(pow_ratio(dmin, third)), r, kPowMaxUlp * ulp_of(r));
}

}  // namespace
}  // namespace ftsmc
