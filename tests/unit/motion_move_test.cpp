// Move planning and admission (firmware/include/ftsmc/motion/move.hpp): the
// move's law Params, each refusal with its code, the ideal sliding motion
// against an independent double-precision integration, and the sampled
// torque bound against a dense evaluation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "ftsmc/motion/move.hpp"
#include "motion_oracle.hpp"

namespace ftsmc::motion {
namespace {

using oracle::dense_peak;
using oracle::IdealJointD;
using oracle::MotionD;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

law::Measurement at_rest(float q1, float q2) { return {{q1, q2}, {0.0f, 0.0f}}; }

Limits wide_torque() {
  Limits l;
  l.torque_limit_Nm = 1e6f;
  return l;
}

// Runs a begun check to its end in slices of m samples; returns the calls.
int run(AdmissionChecker& c, int32_t m) {
  int calls = 0;
  while (c.status() == CheckStatus::kPending) {
    c.advance(m);
    ++calls;
  }
  return calls;
}

TEST(MotionLimitsTest, ValidateNamesEachViolatedConditionInOrder) {
  EXPECT_EQ(validate(kDefaultLimits), LimitsStatus::kOk);
  auto with = [](auto edit) {
    Limits l;
    edit(l);
    return validate(l);
  };
  EXPECT_EQ(with([](Limits& l) { l.joint[1].max_rad = kNaN; }), LimitsStatus::kNonFinite);
  EXPECT_EQ(with([](Limits& l) { l.torque_limit_Nm = kNaN; }), LimitsStatus::kNonFinite);
  EXPECT_EQ(with([](Limits& l) { l.joint[0].min_rad = l.joint[0].max_rad; }), LimitsStatus::kJointRangeEmpty);
  EXPECT_EQ(with([](Limits& l) { l.joint[1].min_rad = -10.5f; }), LimitsStatus::kJointBoundTooLarge);
  EXPECT_EQ(with([](Limits& l) { l.duration_min_s = 0.04f; }), LimitsStatus::kDurationMinTooSmall);
  EXPECT_EQ(with([](Limits& l) { l.duration_max_s = 0.4f; }), LimitsStatus::kDurationRangeEmpty);
  EXPECT_EQ(with([](Limits& l) { l.duration_max_s = 1000.5f; }), LimitsStatus::kDurationMaxTooLarge);
  EXPECT_EQ(with([](Limits& l) { l.torque_limit_Nm = 0.0f; }), LimitsStatus::kTorqueLimitNotPositive);
  EXPECT_EQ(with([](Limits& l) { l.arrival_tolerance_rad = 0.0f; }), LimitsStatus::kToleranceNotPositive);
}

TEST(MotionMoveTest, MoveParamsSetTfToDAndTToAFifthAndKeepTauMinValid) {
  law::Params cfg = law::kPaperParams;
  cfg.tau_min_s = 0.05f;  // valid for the paper's tf - T = 4 s, not for a 0.05 s move
  for (float D : {0.05f, 0.1f, 0.5f, 2.0f, 60.0f, 1000.0f}) {
    const law::Params p = move_params(cfg, D);
    EXPECT_EQ(p.tf_s, D);
    EXPECT_EQ(p.T_s, kSwitchFraction * D);
    EXPECT_EQ(law::validate(p), law::ParamStatus::kOk) << "D = " << D;
    EXPECT_EQ(p.tau_min_s, std::min(0.05f, kTauMinFraction * (D - kSwitchFraction * D))) << "D = " << D;
    EXPECT_EQ(p.v, cfg.v);
  }
}

TEST(MotionMoveTest, EachRefusalHasItsCodeAndDetail) {
  const law::Params cfg = law::kPaperParams;
  const law::Measurement rest = at_rest(0.0f, 0.0f);
  uint32_t d = 99;
  Limits bad = kDefaultLimits;
  bad.arrival_tolerance_rad = -1.0f;
  EXPECT_EQ(AdmissionChecker::screen(bad, cfg, {{0.1f, 0.1f}, 1.0f}, rest, d), MoveRefusal::kLimitsInvalid);
  EXPECT_EQ(d, static_cast<uint32_t>(LimitsStatus::kToleranceNotPositive));
  EXPECT_EQ(AdmissionChecker::screen(kDefaultLimits, cfg, {{kNaN, 0.1f}, 1.0f}, rest, d),
            MoveRefusal::kTargetNotFinite);
  EXPECT_EQ(AdmissionChecker::screen(kDefaultLimits, cfg, {{0.1f, 3.6f}, 1.0f}, rest, d),
            MoveRefusal::kTargetOutsideJointLimits);
  EXPECT_EQ(d, 1u | kDetailAboveMax);
  EXPECT_EQ(AdmissionChecker::screen(kDefaultLimits, cfg, {{-3.6f, 0.1f}, 1.0f}, rest, d),
            MoveRefusal::kTargetOutsideJointLimits);
  EXPECT_EQ(d, 0u);
  const struct {
    float D;
    uint32_t detail;
  } durations[] = {{0.49f, 0u}, {60.5f, kDetailAboveMax}, {kNaN, 0u}};
  for (const auto& x : durations) {
    EXPECT_EQ(AdmissionChecker::screen(kDefaultLimits, cfg, {{0.1f, 0.1f}, x.D}, rest, d),
              MoveRefusal::kDurationOutOfRange) << x.D;
    EXPECT_EQ(d, x.detail) << x.D;
  }
  law::Params v0 = cfg;
  v0.v = 0.0f;
  EXPECT_EQ(AdmissionChecker::screen(kDefaultLimits, v0, {{0.1f, 0.1f}, 1.0f}, rest, d), MoveRefusal::kParamsInvalid);
  EXPECT_EQ(d, static_cast<uint32_t>(law::ParamStatus::kVNotPositive));
  law::Params small_err = cfg;
  small_err.max_abs_error_rad = 0.5f;
  const struct {
    law::Measurement m;
    law::Params p;
    law::Fault f;
  } starts[] = {{{{kNaN, 0.0f}, {0.0f, 0.0f}}, cfg, law::Fault::kNonFiniteMeasurement},
                {{{0.0f, 0.0f}, {0.0f, 101.0f}}, cfg, law::Fault::kVelocityOutOfRange},
                {rest, small_err, law::Fault::kErrorOutOfRange}};
  for (const auto& s : starts) {
    EXPECT_EQ(AdmissionChecker::screen(kDefaultLimits, s.p, {{0.6f, 0.1f}, 1.0f}, s.m, d),
              MoveRefusal::kStartStateInvalid);
    EXPECT_EQ(d, static_cast<uint32_t>(s.f));
  }
  EXPECT_EQ(AdmissionChecker::screen(kDefaultLimits, cfg, {{0.6f, 0.1f}, 1.0f}, rest, d), MoveRefusal::kNone);
  // begin() reports the same refusals as screen().
  AdmissionChecker c;
  EXPECT_EQ(c.begin(kDefaultLimits, cfg, {{0.1f, 3.6f}, 1.0f}, rest), MoveRefusal::kTargetOutsideJointLimits);
  EXPECT_EQ(c.status(), CheckStatus::kRefused);
  EXPECT_EQ(c.detail(), 1u | kDetailAboveMax);
}

// The float motion against the double one: e within 2e-5 rad, the
// derivatives within 2e-4 (relative to their scale 1 + |.|). Derivation:
// 32 RK4 steps before T, each rounding e by a few ulp of |e| <= 2 rad
// (2.4e-7 each: 1e-5 in all); de and dde divide by tf - t >= 0.8 D and
// by tau after T, which costs one more order near tf, where they vanish.
// A wrong alpha (e.g. B = -A T) or exponent breaks e by > 1e-2.
TEST(MotionMoveTest, IdealMotionMatchesADoublePrecisionIntegrationOfS1EqualsZero) {
  for (const float D : {0.5f, 2.0f, 10.0f}) {
    const law::Params p = move_params(law::kPaperParams, D);
    for (const float e0 : {-1.5f, 0.3f, 2.0f}) {
      const float de0 = -0.4f;
      IdealJoint f;
      f.begin(p, e0, de0);
      IdealJointD g(p, e0, de0);
      double worst_e = 0, worst_d = 0;
      for (int k = 0; k <= 400; ++k) {
        const float t = D * static_cast<float>(k) / 400.0f;
        JointMotion a;
        ASSERT_TRUE(f.at(t, a));
        const MotionD b = g.at(static_cast<double>(t));
        worst_e = std::max(worst_e, std::fabs(a.e - b.e));
        worst_d = std::max({worst_d, std::fabs(a.de - b.de) / (1 + std::fabs(b.de)),
                            std::fabs(a.dde - b.dde) / (1 + std::fabs(b.dde))});
        if (k == 0) {
          EXPECT_EQ(a.e, e0);
          EXPECT_NEAR(a.de, de0, 1e-5f);  // S1(0) = 0 gives back the start velocity
        }
      }
      EXPECT_LT(worst_e, 2e-5) << "D " << D << " e0 " << e0;
      EXPECT_LT(worst_d, 2e-4) << "D " << D << " e0 " << e0;
      JointMotion end;
      ASSERT_TRUE(f.at(D, end));
      EXPECT_EQ(end.e, 0.0f);
      EXPECT_EQ(end.de, 0.0f);
    }
  }
}

// With N = kSamples the segment bound is never below the dense maximum
// (20000 samples, double) and at most 1 % above it: its excess is the
// correction h^2/8 |u''| at the peak, (D / 256)^2 / 8 |u''|, a fraction of a
// percent for these moves (the largest |u''| / |u| is at the start, where the
// ideal motion's acceleration changes on the scale of T = 0.2 D = 51 h).
// The lower side allows 1e-6 relative for float against double.
TEST(MotionMoveTest, SampledTorqueBoundCoversTheDenseMaximumWithinOnePercent) {
  const struct {
    MoveRequest r;
    law::Measurement m;
  } moves[] = {{{{1.2f, -0.8f}, 0.5f}, at_rest(-0.6f, 0.9f)},
               {{{-1.5f, 1.5f}, 1.0f}, at_rest(1.5f, -1.5f)},
               {{{0.2f, 0.3f}, 0.5f}, {{-0.2f, 0.1f}, {2.0f, -3.0f}}},
               {{{2.0f, -1.0f}, 5.0f}, at_rest(-1.0f, 1.0f)},
               {{{-0.6f, 0.9f}, 10.0f}, at_rest(1.2f, -0.8f)},
               {{{0.5f, 0.5f}, 30.0f}, at_rest(0.4f, -0.4f)}};
  for (const auto& mv : moves) {
    AdmissionChecker c;
    ASSERT_EQ(c.begin(wide_torque(), law::kPaperParams, mv.r, mv.m), MoveRefusal::kNone);
    run(c, 1000);
    ASSERT_EQ(c.status(), CheckStatus::kAccepted);
    const double dense = dense_peak(c.params(), mv.r, mv.m, 20000);
    EXPECT_GE(c.peak_bound_Nm(), dense * (1 - 1e-6)) << "D " << mv.r.D_s;
    EXPECT_LE(c.peak_bound_Nm(), dense * 1.01) << "D " << mv.r.D_s;
  }
}

// Where the sampling does miss the peak (few samples, a peak between them:
// the gravity torque of a slow move through the horizontal), the |d2| / 8
// correction still covers it: the plain sampled maximum is below the dense
// one, the bound is not.
TEST(MotionMoveTest, TheSecondDifferenceCorrectionCoversAPeakBetweenSamples) {
  const MoveRequest r{{-0.6f, 0.9f}, 10.0f};
  const law::Measurement m = at_rest(1.2f, -0.8f);
  for (int32_t n : {10, 16}) {
    AdmissionChecker c;
    ASSERT_EQ(c.begin(wide_torque(), law::kPaperParams, r, m, n), MoveRefusal::kNone);
    run(c, 1000);
    ASSERT_EQ(c.status(), CheckStatus::kAccepted);
    const double dense = dense_peak(c.params(), r, m, 20000);
    const double sampled = dense_peak(c.params(), r, m, n);
    ASSERT_LT(sampled, dense * (1 - 1e-4)) << n;  // the samples do miss the peak
    EXPECT_GE(c.peak_bound_Nm(), dense * (1 - 1e-6)) << n;
  }
}

// The limit is compared with the segment bound, not only with the samples:
// between the largest sample and the bound (few samples: the correction is
// large) the move is refused; just above the bound it is accepted.
TEST(MotionMoveTest, TorqueLimitJustBelowTheBoundRefusesAndJustAboveAccepts) {
  const MoveRequest r{{-0.6f, 0.9f}, 10.0f};
  const law::Measurement m = at_rest(1.2f, -0.8f);
  AdmissionChecker c;
  c.begin(wide_torque(), law::kPaperParams, r, m, 10);
  run(c, 1000);
  const float bound = c.peak_bound_Nm();
  const double sampled = dense_peak(c.params(), r, m, 10);
  ASSERT_LT(sampled, bound * 0.999);
  Limits l;
  l.torque_limit_Nm = bound * 0.999f;
  c.begin(l, law::kPaperParams, r, m, 10);
  run(c, 1000);
  EXPECT_EQ(c.status(), CheckStatus::kRefused);
  EXPECT_EQ(c.refusal(), MoveRefusal::kTorqueLimitExceeded);
  EXPECT_LE(c.detail(), 1u);
  l.torque_limit_Nm = bound * 1.001f;
  c.begin(l, law::kPaperParams, r, m, 10);
  run(c, 1000);
  EXPECT_EQ(c.status(), CheckStatus::kAccepted);
}

// The RK4 steps a sample needs: (D / N) / (0.5 / lambda) with lambda =
// n e^{-e} / (tf - t) <= n e^{-e} / (0.8 D), i.e. about n e^{-e} / (0.4 N),
// independent of D. An error of -7 rad (the whole default joint range) has
// e^7 = 1097: 32 steps for the first sample, above kMaxSubsteps = 16: refused
// as too fast (or for its torque), never a NaN accepted.
TEST(MotionMoveTest, AMotionTooFastToResolveIsRefusedNotAccepted) {
  AdmissionChecker c;
  ASSERT_EQ(c.begin(wide_torque(), law::kPaperParams, {{3.5f, 0.0f}, 5.0f}, at_rest(-3.5f, 0.0f)),
            MoveRefusal::kNone);
  run(c, 1000);
  EXPECT_EQ(c.status(), CheckStatus::kRefused);
  EXPECT_EQ(c.refusal(), MoveRefusal::kMotionTooFast);
  EXPECT_EQ(c.detail(), 0u);
  EXPECT_LT(c.samples_done(), AdmissionChecker::kSamples);
  // The same move under a realistic torque limit: refused by its first sample.
  c.begin(kDefaultLimits, law::kPaperParams, {{3.5f, 0.0f}, 5.0f}, at_rest(-3.5f, 0.0f));
  c.advance(1);
  EXPECT_EQ(c.status(), CheckStatus::kRefused);
  EXPECT_EQ(c.refusal(), MoveRefusal::kTorqueLimitExceeded);
}

TEST(MotionMoveTest, AdvanceComputesAtMostItsSliceOfSamples) {
  AdmissionChecker c;
  ASSERT_EQ(c.begin(wide_torque(), law::kPaperParams, {{0.5f, 0.5f}, 2.0f}, at_rest(0.0f, 0.0f)),
            MoveRefusal::kNone);
  int32_t before = 0;
  while (c.status() == CheckStatus::kPending) {
    c.advance(5);
    const int32_t done = c.samples_done();
    EXPECT_LE(done - before, 5);
    EXPECT_GE(done - before, 1);
    before = done;
  }
  EXPECT_EQ(c.samples_done(), AdmissionChecker::kSamples + 1);
  EXPECT_EQ(c.status(), CheckStatus::kAccepted);
}

// defer() + advance() (the check run from the idle loop) is begin() +
// advance(): the same verdict, detail, bound, first sample and move Params,
// for an accepted move and for one the torque refuses. Catches a deferred
// half that skips or repeats part of begin() (e.g. the move's Params not
// derived, the joints started from the wrong state).
TEST(MotionMoveTest, DeferredBeginGivesTheSameCheckAsBegin) {
  const law::Measurement m{{-0.4f, 0.7f}, {0.5f, -1.0f}};
  for (const float limit_Nm : {1000.0f, 20.0f}) {
    Limits lim = wide_torque();
    lim.torque_limit_Nm = limit_Nm;
    const MoveRequest r{{1.0f, -0.5f}, 0.8f};
    AdmissionChecker a, b;
    ASSERT_EQ(a.begin(lim, law::kPaperParams, r, m), MoveRefusal::kNone);
    b.defer(lim, law::kPaperParams, r, m);
    EXPECT_EQ(b.status(), CheckStatus::kPending);
    EXPECT_EQ(b.samples_done(), 0);
    while (a.status() == CheckStatus::kPending) a.advance(7);
    while (b.status() == CheckStatus::kPending) b.advance(7);
    EXPECT_EQ(a.status(), b.status()) << limit_Nm;
    EXPECT_EQ(a.refusal(), b.refusal()) << limit_Nm;
    EXPECT_EQ(a.detail(), b.detail()) << limit_Nm;
    EXPECT_EQ(a.samples_done(), b.samples_done()) << limit_Nm;
    EXPECT_EQ(a.peak_bound_Nm(), b.peak_bound_Nm()) << limit_Nm;
    EXPECT_EQ(a.first_sample_Nm()[0], b.first_sample_Nm()[0]) << limit_Nm;
    EXPECT_EQ(a.first_sample_Nm()[1], b.first_sample_Nm()[1]) << limit_Nm;
    EXPECT_EQ(a.params().tf_s, b.params().tf_s);
    EXPECT_EQ(a.params().T_s, b.params().T_s);
    EXPECT_EQ(a.params().tau_min_s, b.params().tau_min_s);
  }
}

// The law armed for the move gives, at activation, the torque the checker
// found at t = 0 (S1(0) = 0, so the switching term vanishes and the law's
// bracket is the ideal motion's acceleration): the check is about the torque
// the law will command. Float rounding of the two computations (about ten
// operations on values up to 1e3 rad/s^2 times M0 ~ 1 kg m^2): 1e-3 N m
// relative to the torque's scale.
TEST(MotionMoveTest, LawTorqueAtActivationIsTheCheckersFirstSample) {
  const MoveRequest r{{1.0f, -0.5f}, 0.8f};
  const law::Measurement m{{-0.4f, 0.7f}, {0.5f, -1.0f}};
  AdmissionChecker c;
  ASSERT_EQ(c.begin(wide_torque(), law::kPaperParams, r, m), MoveRefusal::kNone);
  run(c, 1000);
  law::State st;
  const HoldReference ref(r.q_target_rad);
  ASSERT_EQ(law::arm(c.params(), st, m, ref.sample(0.0f)), law::Fault::kNone);
  const law::Command cmd = law::step(c.params(), st, 0.0f, m, ref.sample(0.0f));
  ASSERT_EQ(cmd.fault, law::Fault::kNone);
  const Vec2 u0 = c.first_sample_Nm();
  ASSERT_GT(max_abs(u0), 1.0f);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(cmd.torque_Nm[i], u0[i], 1e-3f * (1.0f + abs_f(u0[i]))) << i;
  }
}

TEST(MotionMoveTest, LogMatchesTheLibraryLogarithmToAFewUlp) {
  for (float x : {1e-30f, 1e-7f, 0.3f, 0.70710677f, 1.0f, 1.0000001f, 1.41421354f, 2.0f, 123.4f, 3e38f}) {
    const double ref = std::log(static_cast<double>(x));
    EXPECT_NEAR(log_f(x), ref, 4 * 1.2e-7 * std::max(1.0, std::fabs(ref))) << x;
  }
  EXPECT_TRUE(std::isnan(log_f(-1.0f)));
  EXPECT_TRUE(std::isnan(log_f(kNaN)));
  EXPECT_TRUE(std::isinf(log_f(0.0f)));
}

}  // namespace
}  // namespace ftsmc::motion
