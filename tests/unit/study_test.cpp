// The study's Monte Carlo and gain design (host_sim/study): reproducible
// output, the design's v holds the sliding bound inside its interval, a v
// below the bound is reported as failing, and the vertices are the worst
// case of the mass box.
#include <gtest/gtest.h>

#include <cmath>

#include "gain_design.hpp"
#include "monte_carlo.hpp"
#include "prediction_error.hpp"

namespace ftsmc::study {
namespace {

// A small scenario: 6 s at 500 Hz keeps each run at a few ms.
Scenario small_scenario() {
  Scenario s;
  s.base.duration_s = 6.0;
  s.base.law.v = 25.0f;
  s.base.law.eps = 0.03f;
  s.base.law.layer_dt_s = 0.004f;
  s.base.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  s.rates_hz = {500.0, 1000.0};
  s.noise_q_rad = {0.0, 1e-4};
  return s;
}

// The same seed gives the same bytes whether one thread or three ran the
// runs (each run has its own derived seed; rows are written in index
// order), and another seed gives other draws. Catches a shared generator
// (the bytes would depend on scheduling) and a seed that is ignored.
TEST(StudyTest, SameSeedGivesTheSameCsvBytesOnAnyThreadCount) {
  const Scenario s = small_scenario();
  const std::string a = to_csv(run_all(s, 42, 8, 1, false), "ftsmc", "t");
  const std::string b = to_csv(run_all(s, 42, 8, 3, false), "ftsmc", "t");
  const std::string c = to_csv(run_all(s, 43, 8, 2, false), "ftsmc", "t");
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // Run 5 alone is row 5 of the batch: independent of the other runs.
  const std::string one = csv_row(run_one(s, 42, 5), "ftsmc", "t");
  EXPECT_NE(a.find(one), std::string::npos);
}

TEST(StudyTest, DrawsStayInsideTheirIntervals) {
  Scenario s = small_scenario();
  s.m1_kg = {0.2, 0.3};
  s.m2_kg = {0.6, 0.7};
  s.delay_lo = 1;
  s.delay_hi = 2;
  bool saw[3] = {false, false, false};
  for (uint64_t i = 0; i < 200; ++i) {
    RunResult d;
    const sim::Config c = config_for_run(s, 9, i, d);
    EXPECT_GE(c.plant.m1_kg, 0.2);
    EXPECT_LE(c.plant.m1_kg, 0.3);
    EXPECT_GE(c.plant.m2_kg, 0.6);
    EXPECT_LE(c.plant.m2_kg, 0.7);
    ASSERT_LE(c.delay_samples, 2u);
    EXPECT_GE(c.delay_samples, 1u);
    saw[c.delay_samples] = true;
    EXPECT_LE(c.plant.ud_amp_Nm[0], 0.6);
    EXPECT_TRUE(c.rate_hz == 500.0 || c.rate_hz == 1000.0);
  }
  EXPECT_TRUE(saw[1] && saw[2]);  // both ends of the delay interval occur
}

// The vertex argument (gain_design.hpp): on a 9 x 9 grid over the box no
// point exceeds the vertex maximum, and a box's bound is at least that of
// any point inside it. A design that took the centre of the box would fail
// the second check.
TEST(StudyTest, VerticesAreTheWorstCaseOfTheMassBox) {
  DesignInput in;
  in.m1_kg = {0.15, 0.45};
  in.m2_kg = {0.25, 0.75};
  in.grid = 9;
  const DesignResult box = design(in);
  EXPECT_LE(box.grid_max, box.v_bound * (1.0 + 1e-12));
  DesignInput centre = in;
  // The nominal masses exactly as the controller holds them (float).
  centre.m1_kg = {static_cast<double>(0.3f), static_cast<double>(0.3f)};
  centre.m2_kg = {static_cast<double>(0.5f), static_cast<double>(0.5f)};
  centre.grid = 0;
  const DesignResult c = design(centre);
  EXPECT_LT(c.v_bound, box.v_bound);
  // Nominal masses and no disturbance: d = 0 along any motion.
  centre.ud_bound_Nm[0] = centre.ud_bound_Nm[1] = 0.0;
  EXPECT_LT(design(centre).v_bound, 1e-9);
}

// The design's bound is the uncertainty along the ideal sliding motion: a
// closed loop at 10 kHz, without delay, with a thin layer stays close to
// that motion, and the d it measures (u_d off, so only the mass error)
// must match the design's bound (the design takes no worst-case u_d here).
// 5 %: the sampled loop's departure from the ideal motion (the layer and
// the tau_min guard before tf). A wrong alpha or sign in the ideal motion
// changes the bound by far more (the reaching phase dominates: the worst
// instant is at t ~ 1.2 s).
TEST(StudyTest, DesignBoundMatchesTheClosedLoopNearTheIdealMotion) {
  DesignInput in;
  in.ud_bound_Nm[0] = in.ud_bound_Nm[1] = 0.0;
  const DesignResult r = design(in);
  sim::Config c;
  c.plant.disturbance = false;
  c.rate_hz = 10000.0;
  c.plant.substeps = 2;
  c.law.v = static_cast<float>(r.v);
  c.law.layer_dt_s = 1e-4f;
  c.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  const sim::Summary s = sim::run(c, {});
  ASSERT_EQ(s.first_fault, law::Fault::kNone);
  const double measured = std::max(s.max_minv_d[0], s.max_minv_d[1]);
  EXPECT_NEAR(measured, r.v_bound, 0.05 * r.v_bound);
}

// The design's v holds the sliding bound (v > max |M0^-1 d| measured along
// each run) in Monte Carlo runs inside its interval: masses within +-20 %
// of the paper's, |u_d| up to the paper's with any phase, the paper's x0,
// 1 kHz without delay.
TEST(StudyTest, DesignedVKeepsTheSlidingBoundInsideItsInterval) {
  DesignInput in;
  in.m1_kg = {0.4, 0.6};
  in.m2_kg = {0.64, 0.96};
  in.margin = 1.2;
  const DesignResult r = design(in);
  Scenario s;
  s.m1_kg = in.m1_kg;
  s.m2_kg = in.m2_kg;
  s.ud_scale = {0.0, 1.0};
  s.q0_spread_rad = 0.0;
  s.dq0_spread_radps = 0.0;
  s.delay_lo = s.delay_hi = 0;
  s.base.duration_s = 8.0;
  s.base.law.v = static_cast<float>(r.v);
  s.base.law.eps = 0.01f;
  s.base.law.layer_dt_s = 0.001f;
  s.base.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  for (const RunResult& x : run_all(s, 3, 16, 2, false)) {
    EXPECT_TRUE(x.sliding_bound_ok) << "run " << x.index << ": max |M0^-1 d| " << x.max_minv_d << " v " << r.v;
    EXPECT_TRUE(x.converged) << "run " << x.index;
  }
}

// A v below the design's bound is reported as failing: by the design's
// check, and by the loop at the interval's worst vertex (where the bound
// is attained; elsewhere in the box a lower v may still hold, which is why
// the design takes the vertices). u_d is off in both so that the worst
// case is a plant the loop can run; 0.85 of the bound is below the 5 %
// agreement of design and loop (DesignBoundMatchesTheClosedLoop...).
TEST(StudyTest, VBelowTheBoundIsReportedAsFailing) {
  DesignInput in;
  in.m1_kg = {0.4, 0.6};
  in.m2_kg = {0.64, 0.96};
  in.ud_bound_Nm[0] = in.ud_bound_Nm[1] = 0.0;
  const DesignResult r = design(in);
  EXPECT_FALSE(meets_bound(r, 0.85 * r.v_bound));
  EXPECT_TRUE(meets_bound(r, 1.01 * r.v_bound));
  Scenario s;
  s.m1_kg = {r.worst_m1, r.worst_m1};
  s.m2_kg = {r.worst_m2, r.worst_m2};
  s.ud_scale = {0.0, 0.0};
  s.q0_spread_rad = 0.0;
  s.dq0_spread_radps = 0.0;
  s.delay_lo = s.delay_hi = 0;
  s.base.duration_s = 6.0;
  s.base.law.layer_dt_s = 0.001f;
  s.base.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  for (double f : {0.85, 1.2}) {
    s.base.law.v = static_cast<float>(f * r.v_bound);
    s.base.law.eps = static_cast<float>(0.01 * f);
    const RunResult x = run_one(s, 1, 0);
    EXPECT_EQ(x.sliding_bound_ok, f > 1.0) << "v = " << f << " x bound: max |M0^-1 d| " << x.max_minv_d
                                           << ", bound " << r.v_bound;
  }
}

// Remark 3: a short T and tf ask for much more torque; the design warns
// above the limit and does not for the paper's T = 1 s, tf = 5 s.
TEST(StudyTest, DesignWarnsWhenTfAndTAskForMoreTorqueThanTheLimit) {
  DesignInput in;
  in.torque_limit_Nm = 50.0;
  const DesignResult slow = design(in);
  EXPECT_FALSE(slow.torque_warning);
  EXPECT_LT(slow.peak_torque_Nm, 50.0);
  in.law.T_s = 0.2f;
  in.law.tf_s = 0.5f;
  const DesignResult fast = design(in);
  EXPECT_TRUE(fast.torque_warning);
  EXPECT_GT(fast.peak_torque_Nm, 50.0);
}

// The mechanism docs/study.md quotes (ftsmc-study prediction): the delay
// compensation's one-period error in dq is the model's, h (M0^-1 - M^-1) u,
// plus the scheme's remainder. With the true masses 1.5 x the nominal ones
// (both), M, C and G all scale by 1.5, so M^-1 (u - C dq - G) =
// M0^-1 u / 1.5 - M0^-1 (C0 dq + G0): the error is exactly the model term
// h (1 - 1/1.5) M0^-1 u plus the remainder, at most J h^2/2 per sample (J
// the true acceleration's rate over the period, 1.5 x its secant, + 4 ulp of
// |dq|): no sample may leave it. Without u_d and wire units nothing else
// enters. So the median error is the median model term to within the
// largest remainder (a shift by at most R per sample moves the median by at
// most R), from both sides, and with the exact model the model term is 0
// and every error is within the remainder bound. Fails for a predictor that
// ignores the torque (then the error is h M^-1 u, not the model term) or
// one on the wrong model.
TEST(StudyTest, PredictionErrorIsTheModelTermPlusTheRemainder) {
  sim::Config c;
  c.law.v = 38.5f;
  c.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  c.law.eps = 0.1f;
  c.law.layer_dt_s = 0.008f;
  c.law.delay_periods = 1;
  c.delay_samples = 1;
  c.plant.disturbance = false;
  c.plant.m1_kg = static_cast<double>(c.law.nominal.m1_kg);
  c.plant.m2_kg = static_cast<double>(c.law.nominal.m2_kg);
  uint64_t n_exact = 0;
  for (const PredictionBin& b : prediction_error(c)) {
    n_exact += b.n;
    EXPECT_EQ(b.residual_over_bound, 0u) << b.u_lo_Nm;
    EXPECT_LE(b.median_model_radps, 1e-12) << b.u_lo_Nm;
  }
  EXPECT_GT(n_exact, 9000u);
  c.plant.m1_kg *= 1.5;
  c.plant.m2_kg *= 1.5;
  int bins = 0;
  for (const PredictionBin& b : prediction_error(c)) {
    EXPECT_EQ(b.residual_over_bound, 0u) << b.u_lo_Nm;
    if (b.n < 50) continue;
    ++bins;
    EXPECT_LE(b.median_err_radps, b.median_model_radps + b.max_residual_radps) << b.u_lo_Nm;
    EXPECT_GE(b.median_err_radps, b.median_model_radps - b.max_residual_radps) << b.u_lo_Nm;
    // ... and the model term is what the error is made of.
    EXPECT_GT(b.median_model_radps, 10 * b.max_residual_radps) << b.u_lo_Nm;
  }
  EXPECT_GE(bins, 2);
}

}  // namespace
}  // namespace ftsmc::study
