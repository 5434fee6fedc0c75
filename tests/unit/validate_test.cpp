// Each condition of the paper on the parameters has its own status code.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <set>

#include "ftsmc/law.hpp"

namespace ftsmc::law {
namespace {

// Usable at compile time: a firmware build can static_assert its tuning.
constexpr Params with_n(float n) {
  Params p{};
  p.n = n;
  return p;
}
static_assert(validate(with_n(3.0f)) == ParamStatus::kOk, "paper n");
static_assert(validate(with_n(2.0f)) == ParamStatus::kNNotAboveTwo, "n = 2 is singular");
static_assert(validate(with_n(1.0f)) == ParamStatus::kNNotAboveOne, "n = 1");

struct Case {
  const char* what;
  std::function<void(Params&)> spoil;
  ParamStatus want;
};

TEST(ValidateTest, EachInvalidParameterGivesItsOwnStatus) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const Case cases[] = {
      {"n NaN", [](Params& p) { p.n = kNaN; }, ParamStatus::kNonFinite},
      {"v Inf", [](Params& p) { p.v = std::numeric_limits<float>::infinity(); }, ParamStatus::kNonFinite},
      {"nominal m1 NaN", [](Params& p) { p.nominal.m1_kg = kNaN; }, ParamStatus::kNonFinite},
      {"n = 1", [](Params& p) { p.n = 1.0f; }, ParamStatus::kNNotAboveOne},
      {"n = 0.5", [](Params& p) { p.n = 0.5f; }, ParamStatus::kNNotAboveOne},
      {"n = 1.5", [](Params& p) { p.n = 1.5f; }, ParamStatus::kNNotAboveTwo},
      {"n = 2", [](Params& p) { p.n = 2.0f; }, ParamStatus::kNNotAboveTwo},
      {"T = 0", [](Params& p) { p.T_s = 0.0f; }, ParamStatus::kTNotPositive},
      {"T < 0", [](Params& p) { p.T_s = -1.0f; }, ParamStatus::kTNotPositive},
      {"T = tf", [](Params& p) { p.T_s = p.tf_s; }, ParamStatus::kTNotBeforeTf},
      {"T > tf", [](Params& p) { p.T_s = 6.0f; }, ParamStatus::kTNotBeforeTf},
      {"tf huge", [](Params& p) { p.tf_s = 3.4e38f; }, ParamStatus::kTfTooLarge},
      {"tf 1001 s", [](Params& p) { p.tf_s = 1001.0f; }, ParamStatus::kTfTooLarge},
      {"p1 even", [](Params& p) { p.beta_p1 = 4; }, ParamStatus::kBetaP1NotPositiveOdd},
      {"p1 negative", [](Params& p) { p.beta_p1 = -5; }, ParamStatus::kBetaP1NotPositiveOdd},
      {"p2 even", [](Params& p) { p.beta_p2 = 2; }, ParamStatus::kBetaP2NotPositiveOdd},
      {"p2 zero", [](Params& p) { p.beta_p2 = 0; }, ParamStatus::kBetaP2NotPositiveOdd},
      {"beta = 1", [](Params& p) { p.beta_p1 = 3; }, ParamStatus::kBetaNotBetweenOneAndTwo},
      {"beta < 1", [](Params& p) { p.beta_p1 = 1; }, ParamStatus::kBetaNotBetweenOneAndTwo},
      {"beta > 2", [](Params& p) { p.beta_p1 = 7; }, ParamStatus::kBetaNotBetweenOneAndTwo},
      {"beta rounds to 2 in float", [](Params& p) { p.beta_p1 = 2147483647; p.beta_p2 = 1073741825; },
       ParamStatus::kBetaNotBetweenOneAndTwo},
      {"K = 0", [](Params& p) { p.K = 0.0f; }, ParamStatus::kKNotPositive},
      {"eps < 0", [](Params& p) { p.eps = -1e-3f; }, ParamStatus::kEpsNotPositive},
      {"v = 0", [](Params& p) { p.v = 0.0f; }, ParamStatus::kVNotPositive},
      {"nominal m2 = 0", [](Params& p) { p.nominal.m2_kg = 0.0f; }, ParamStatus::kNominalModelInvalid},
      {"nominal l1 < 0", [](Params& p) { p.nominal.l1_m = -1.0f; }, ParamStatus::kNominalModelInvalid},
      {"tau_min = 0", [](Params& p) { p.tau_min_s = 0.0f; }, ParamStatus::kTauMinInvalid},
      {"tau_min >= tf - T", [](Params& p) { p.tau_min_s = 4.0f; }, ParamStatus::kTauMinInvalid},
      {"error limit 0", [](Params& p) { p.max_abs_error_rad = 0.0f; }, ParamStatus::kErrorLimitInvalid},
      {"error limit 50", [](Params& p) { p.max_abs_error_rad = 50.0f; }, ParamStatus::kErrorLimitInvalid},
      {"velocity limit 0", [](Params& p) { p.max_abs_velocity_radps = 0.0f; },
       ParamStatus::kVelocityLimitInvalid},
      {"layer dt < 0", [](Params& p) { p.layer_dt_s = -1e-3f; }, ParamStatus::kLayerDtInvalid},
      {"ntsmc layer 7", [](Params& p) { p.ntsmc_layer = static_cast<NtsmcLayer>(7); },
       ParamStatus::kNtsmcLayerInvalid},
      {"delay 3 periods", [](Params& p) { p.delay_periods = 3; p.period_s = 1e-3f; },
       ParamStatus::kDelayPeriodsInvalid},
      {"delay -1 periods", [](Params& p) { p.delay_periods = -1; }, ParamStatus::kDelayPeriodsInvalid},
      {"delay without a period", [](Params& p) { p.delay_periods = 1; }, ParamStatus::kPeriodInvalid},
      {"period NaN", [](Params& p) { p.delay_periods = 1; p.period_s = kNaN; }, ParamStatus::kPeriodInvalid},
      {"period NaN, no delay", [](Params& p) { p.period_s = kNaN; }, ParamStatus::kPeriodInvalid},
      {"period < 0", [](Params& p) { p.delay_periods = 2; p.period_s = -1e-3f; }, ParamStatus::kPeriodInvalid},
      {"period 0.2 s", [](Params& p) { p.delay_periods = 1; p.period_s = 0.2f; }, ParamStatus::kPeriodInvalid},
      {"ntsmc eps NaN", [](Params& p) { p.ntsmc_eps = kNaN; }, ParamStatus::kNtsmcEpsInvalid},
      {"ntsmc eps Inf", [](Params& p) { p.ntsmc_eps = std::numeric_limits<float>::infinity(); },
       ParamStatus::kNtsmcEpsInvalid},
      {"ntsmc eps < 0", [](Params& p) { p.ntsmc_eps = -1e-3f; }, ParamStatus::kNtsmcEpsInvalid},
      // The disturbance estimate: a gain in [0, 1] (a pole 1 - gain inside
      // the unit circle), only on top of a prediction.
      {"disturbance gain NaN", [](Params& p) { p.delay_periods = 1; p.period_s = 1e-3f; p.disturbance_gain = kNaN; },
       ParamStatus::kDisturbanceGainInvalid},
      {"disturbance gain Inf",
       [](Params& p) {
         p.delay_periods = 1;
         p.period_s = 1e-3f;
         p.disturbance_gain = std::numeric_limits<float>::infinity();
       },
       ParamStatus::kDisturbanceGainInvalid},
      {"disturbance gain < 0", [](Params& p) { p.delay_periods = 1; p.period_s = 1e-3f; p.disturbance_gain = -0.1f; },
       ParamStatus::kDisturbanceGainInvalid},
      {"disturbance gain > 1",
       [](Params& p) {
         p.delay_periods = 2;
         p.period_s = 1e-3f;
         p.disturbance_gain = std::nextafter(1.0f, 2.0f);
       },
       ParamStatus::kDisturbanceGainInvalid},
      {"disturbance gain without delay", [](Params& p) { p.period_s = 1e-3f; p.disturbance_gain = 0.1f; },
       ParamStatus::kDisturbanceGainInvalid},
  };
  std::set<ParamStatus> seen;
  for (const Case& c : cases) {
    Params p = kPaperParams;
    c.spoil(p);
    EXPECT_EQ(validate(p), c.want) << c.what;
    seen.insert(validate(p));
  }
  // Every non-ok code is reachable from some spoiled parameter.
  EXPECT_EQ(seen.size(), 22u);
}

TEST(ValidateTest, DelayCompensationAndTheNtsmcLayerAcceptTheirWholeRange) {
  for (int32_t d = 0; d <= kMaxDelayPeriods; ++d) {
    for (float period : {1e-4f, 1e-3f, kMaxPeriod_s}) {
      Params p = kPaperParams;
      p.delay_periods = d;
      p.period_s = period;
      p.ntsmc_eps = 1e-3f;
      EXPECT_EQ(validate(p), ParamStatus::kOk) << d << " " << period;
      // The disturbance gain over [0, 1] with a delay; 0 (off) without.
      for (float g : {0.0f, 1e-3f, 0.1f, 1.0f}) {
        p.disturbance_gain = d > 0 || g == 0.0f ? g : 0.0f;
        EXPECT_EQ(validate(p), ParamStatus::kOk) << d << " " << period << " " << g;
      }
    }
  }
}

TEST(ValidateTest, ThePaperParametersAreValidAndEveryStatusHasAText) {
  EXPECT_EQ(validate(kPaperParams), ParamStatus::kOk);
  for (int i = 0; i <= 22; ++i) {
    const char* t = to_string(static_cast<ParamStatus>(i));
    ASSERT_NE(t, nullptr);
    EXPECT_STRNE(t, "unknown") << i;
  }
}

}  // namespace
}  // namespace ftsmc::law
