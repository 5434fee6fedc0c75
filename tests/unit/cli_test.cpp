// The law flags the CLI prints for a parameter set (cli::law_flags_from,
// behind ftsmc-controller --help and --print-defaults, which the HIL tests
// read the bus tuning from) parse back to that set.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "cli.hpp"

namespace ftsmc {
namespace {

law::Params parse_onto(law::Params p, const std::vector<std::string>& flags) {
  EXPECT_EQ(flags.size() % 2, 0u);
  for (size_t i = 0; i + 1 < flags.size(); i += 2) {
    std::string err;
    EXPECT_EQ(cli::parse_law_flag(flags[i], flags[i + 1].c_str(), p, err), 1) << flags[i] << ": " << err;
  }
  return p;
}

// Field by field, bit for bit (a float compared by its representation).
void expect_same(const law::Params& a, const law::Params& b) {
  auto bits = [](float x) {
    uint32_t u = 0;
    std::memcpy(&u, &x, sizeof u);
    return u;
  };
  EXPECT_EQ(bits(a.n), bits(b.n));
  EXPECT_EQ(bits(a.T_s), bits(b.T_s));
  EXPECT_EQ(bits(a.tf_s), bits(b.tf_s));
  EXPECT_EQ(a.beta_p1, b.beta_p1);
  EXPECT_EQ(a.beta_p2, b.beta_p2);
  EXPECT_EQ(bits(a.K), bits(b.K));
  EXPECT_EQ(bits(a.eps), bits(b.eps));
  EXPECT_EQ(bits(a.v), bits(b.v));
  EXPECT_EQ(a.ntsmc_layer, b.ntsmc_layer);
  EXPECT_EQ(bits(a.layer_dt_s), bits(b.layer_dt_s));
  EXPECT_EQ(bits(a.ntsmc_eps), bits(b.ntsmc_eps));
  EXPECT_EQ(a.delay_periods, b.delay_periods);
  EXPECT_EQ(bits(a.nominal.m1_kg), bits(b.nominal.m1_kg));
  EXPECT_EQ(bits(a.nominal.m2_kg), bits(b.nominal.m2_kg));
  EXPECT_EQ(bits(a.tau_min_s), bits(b.tau_min_s));
  EXPECT_EQ(bits(a.max_abs_error_rad), bits(b.max_abs_error_rad));
}

TEST(CliLawFlags, TheBusTuningsFlagsTakeThePaperParametersToTheBusTuning) {
  const std::vector<std::string> flags = cli::law_flags_from(law::kPaperParams, law::kBusTuning);
  EXPECT_FALSE(flags.empty());
  expect_same(parse_onto(law::kPaperParams, flags), law::kBusTuning);
}

TEST(CliLawFlags, EveryFlaggedFieldChangedFromThePaperParametersParsesBack) {
  law::Params p = law::kPaperParams;
  p.n = 3.3f;
  p.T_s = 0.7f;
  p.tf_s = 4.1f;
  p.beta_p1 = 7;
  p.beta_p2 = 5;
  p.K = 0.03f;
  p.eps = 0.003f;
  p.v = 38.5f;
  p.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  p.layer_dt_s = 1e-3f;
  p.ntsmc_eps = 2e-4f;
  p.delay_periods = 2;
  p.nominal.m1_kg = 0.45f;
  p.nominal.m2_kg = 0.75f;
  p.tau_min_s = 0.02f;
  p.max_abs_error_rad = 3.0f;
  const std::vector<std::string> flags = cli::law_flags_from(law::kPaperParams, p);
  EXPECT_EQ(flags.size(), 2u * 16u);  // one pair per field set above
  expect_same(parse_onto(law::kPaperParams, flags), p);
  EXPECT_TRUE(cli::law_flags_from(p, p).empty());
}

TEST(CliLawFlags, AFloatIsPrintedWithTheFewestDigitsThatParseBack) {
  EXPECT_EQ(cli::shortest_float(19.5f), "19.5");
  EXPECT_EQ(cli::shortest_float(0.01f), "0.01");
  EXPECT_EQ(cli::shortest_float(0.004f), "0.004");
  const float x = 0.1f + 1e-8f;  // one ulp or so above 0.1f: needs all nine digits
  float back = 0.0f;
  ASSERT_TRUE(cli::parse_float(cli::shortest_float(x).c_str(), back));
  EXPECT_EQ(back, x);
}

}  // namespace
}  // namespace ftsmc
