#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "ftsmc/math.hpp"

namespace ftsmc {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(MathTest, IsFiniteRejectsNaNAndInfAndIsConstexpr) {
  static_assert(is_finite(1.0f) && !is_finite(kNaN) && !is_finite(kInf) && !is_finite(-kInf),
                "constexpr finiteness");
  EXPECT_TRUE(is_finite(std::numeric_limits<float>::max()));
  EXPECT_TRUE(is_finite(std::numeric_limits<float>::denorm_min()));
}

TEST(MathTest, Solve2MatchesKnownSolution) {
  const Mat2 A{4.0f, 1.0f, 2.0f, 3.0f};
  Vec2 x;
  ASSERT_TRUE(solve2(A, Vec2{1.0f, 2.0f}, x));
  // 4x + y = 1, 2x + 3y = 2 -> x = 0.1, y = 0.6
  EXPECT_NEAR(x[0], 0.1f, 1e-6f);
  EXPECT_NEAR(x[1], 0.6f, 1e-6f);
}

TEST(MathTest, Solve2LeavesOutputUntouchedWhenSingular) {
  Vec2 x{7.0f, -7.0f};
  EXPECT_FALSE(solve2(Mat2{1.0f, 2.0f, 2.0f, 4.0f}, Vec2{1.0f, 1.0f}, x));
  EXPECT_FALSE(solve2(Mat2{1.0f, 2.0f, 2.0f, 4.0f + 1e-7f}, Vec2{1.0f, 1.0f}, x));
  EXPECT_FALSE(solve2(Mat2{0.0f, 0.0f, 0.0f, 0.0f}, Vec2{1.0f, 1.0f}, x));
  EXPECT_EQ(x[0], 7.0f);
  EXPECT_EQ(x[1], -7.0f);
}

TEST(MathTest, Solve2RejectsNonFiniteInputs) {
  Vec2 x{7.0f, -7.0f};
  EXPECT_FALSE(solve2(Mat2{kNaN, 0.0f, 0.0f, 1.0f}, Vec2{1.0f, 1.0f}, x));
  EXPECT_FALSE(solve2(Mat2{1.0f, 0.0f, 0.0f, 1.0f}, Vec2{kInf, 1.0f}, x));
  // Finite entries whose determinant overflows float.
  EXPECT_FALSE(solve2(Mat2{3e38f, -3e38f, 3e38f, 3e38f}, Vec2{1.0f, 1.0f}, x));
  EXPECT_EQ(x[0], 7.0f);
}

TEST(MathTest, Inverse2TimesMatrixIsIdentity) {
  const Mat2 A{2.5f, 0.7f, 0.7f, 0.32f};
  Mat2 inv{};
  ASSERT_TRUE(inverse2(A, inv));
  const Mat2 I = inv * A;
  EXPECT_NEAR(I.a00, 1.0f, 1e-5f);
  EXPECT_NEAR(I.a01, 0.0f, 1e-5f);
  EXPECT_NEAR(I.a10, 0.0f, 1e-5f);
  EXPECT_NEAR(I.a11, 1.0f, 1e-5f);
  Mat2 untouched{9.0f, 9.0f, 9.0f, 9.0f};
  EXPECT_FALSE(inverse2(Mat2{1.0f, 1.0f, 1.0f, 1.0f}, untouched));
  EXPECT_EQ(untouched.a00, 9.0f);
}

TEST(MathTest, SinCosIsWithinThreeTenthsOfAMicroradianOfDoubleOverAThousandRadians) {
  double worst_s = 0.0, worst_c = 0.0;
  for (int i = -2000000; i <= 2000000; ++i) {
    const float x = static_cast<float>(i) * 5e-4f;  // [-1000, 1000] rad
    const SinCos sc = sin_cos(x);
    worst_s = std::max(worst_s, std::fabs(sc.sin - std::sin(static_cast<double>(x))));
    worst_c = std::max(worst_c, std::fabs(sc.cos - std::cos(static_cast<double>(x))));
  }
  // Truncation 6e-8 + reduction and Horner rounding; libm's float sin is
  // within ~6e-8, so this costs at most 2.4e-7 of accuracy.
  EXPECT_LT(worst_s, 3e-7);
  EXPECT_LT(worst_c, 3e-7);
}

TEST(MathTest, SinCosIsExactAtZeroAndOddEven) {
  EXPECT_EQ(sin_cos(0.0f).sin, 0.0f);
  EXPECT_EQ(sin_cos(0.0f).cos, 1.0f);
  for (float x : {0.1f, 1.0f, 2.0f, 3.0f, 3.2f, 10.0f, 123.4f}) {
    EXPECT_EQ(sin_cos(-x).sin, -sin_cos(x).sin) << x;
    EXPECT_EQ(sin_cos(-x).cos, sin_cos(x).cos) << x;
  }
}

TEST(MathTest, SinCosGivesNaNOutsideItsRangeInsteadOfGarbage) {
  for (float x : {kNaN, kInf, -kInf, 4.1e5f, -1e30f}) {
    const SinCos sc = sin_cos(x);
    EXPECT_FALSE(is_finite(sc.sin)) << x;
    EXPECT_FALSE(is_finite(sc.cos)) << x;
  }
  EXPECT_TRUE(is_finite(sin_cos(kMaxTrigArg_rad).sin));
  EXPECT_NEAR(sin_cos(kMaxTrigArg_rad).sin, std::sin(static_cast<double>(kMaxTrigArg_rad)), 1e-3);
}

}  // namespace
}  // namespace ftsmc
