// Optional cross-check of the hand-coded 2x2 algebra against Eigen.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "ftsmc/model.hpp"

namespace ftsmc {
namespace {

TEST(EigenCrossCheck, Solve2AndInverse2AgreeWithEigenOnInertiaMatrices) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<float> ang(-3.14159f, 3.14159f);
  for (int k = 0; k < 2000; ++k) {
    const Mat2 M = inertia(kPaperTrueModel, Vec2{ang(rng), ang(rng)});
    Eigen::Matrix2d E;
    E << M.a00, M.a01, M.a10, M.a11;
    const Eigen::Vector2d b(ang(rng), ang(rng));
    Vec2 x;
    ASSERT_TRUE(solve2(M, Vec2{static_cast<float>(b[0]), static_cast<float>(b[1])}, x));
    const Eigen::Vector2d xe = E.partialPivLu().solve(b);
    // cond(M) <= ~40 here: float solve error <= cond * 6e-8 * |x| ~ 3e-6 |x|.
    EXPECT_NEAR(x[0], xe[0], 1e-5 * (1.0 + xe.norm()));
    EXPECT_NEAR(x[1], xe[1], 1e-5 * (1.0 + xe.norm()));
    Mat2 inv{};
    ASSERT_TRUE(inverse2(M, inv));
    const Eigen::Matrix2d ie = E.inverse();
    EXPECT_NEAR(inv.a00, ie(0, 0), 1e-5 * ie.norm());
    EXPECT_NEAR(inv.a01, ie(0, 1), 1e-5 * ie.norm());
    EXPECT_NEAR(inv.a11, ie(1, 1), 1e-5 * ie.norm());
  }
}

}  // namespace
}  // namespace ftsmc
