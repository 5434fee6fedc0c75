// The trajectory CSV row (host_sim/sim/trajectory.cpp) is written with
// std::to_chars for speed (docs/benchmarks.md); its text must stay that of
// printf("%.6f,%.9g x 12,%d\n"): the HIL equivalence test, the plots and
// the report read these files, and %.9g round-trips every float.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "trajectory.hpp"

namespace ftsmc::sim {
namespace {

std::string printf_row(double t, const float (&f)[12], int phase) {
  char row[512];
  std::snprintf(row, sizeof row, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n", t,
                double{f[0]}, double{f[1]}, double{f[2]}, double{f[3]}, double{f[4]}, double{f[5]},
                double{f[6]}, double{f[7]}, double{f[8]}, double{f[9]}, double{f[10]}, double{f[11]}, phase);
  return row;
}

std::string our_row(double t, const float (&f)[12], int phase) {
  std::string s;
  const law::Measurement y{{f[0], f[1]}, {f[2], f[3]}};
  const RefSample r{{f[4], f[5]}, {f[6], f[7]}, {}};
  append_csv_row(s, t, y, r, Vec2{f[8], f[9]}, Vec2{f[10], f[11]}, static_cast<law::Phase>(phase));
  return s;
}

TEST(CsvRow, TextIsPrintfsForRandomFloatsOfEveryMagnitude) {
  std::mt19937 g(7);
  std::uniform_real_distribution<double> mant(-30.0, 30.0);
  std::uniform_int_distribution<int> ex(-160, 40);  // 10^-40 .. 10^10, subnormals included
  for (int k = 0; k < 20000; ++k) {
    float f[12];
    for (float& x : f) x = static_cast<float>(mant(g) * std::pow(10.0, ex(g) / 4.0));
    const double t = static_cast<double>(k) * 1e-3 * (k % 3 ? 1.0 : 1.37);
    ASSERT_EQ(our_row(t, f, k % 4), printf_row(t, f, k % 4)) << "row " << k;
  }
}

TEST(CsvRow, TextIsPrintfsForZerosIntegersAndNonFinite) {
  const float inf = std::numeric_limits<float>::infinity();
  const float f[12] = {0.0f, -0.0f, 1.0f, -300.0f, 1e-45f, 3.4028235e38f, inf, -inf,
                       std::numeric_limits<float>::quiet_NaN(), 0.1f, 123456789.0f, 1e-7f};
  for (double t : {0.0, 9.9999995, 1e5, 0.0000005, 2.5e-7}) EXPECT_EQ(our_row(t, f, 3), printf_row(t, f, 3));
}

}  // namespace
}  // namespace ftsmc::sim
