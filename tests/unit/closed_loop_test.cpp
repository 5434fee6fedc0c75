// The law in closed loop with the true plant (host_sim/sim), at the
// paper's scenario. Tolerances are derived in the comments; the figures
// they guard are in docs/paper-reproduction.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "closed_loop.hpp"

namespace ftsmc::sim {
namespace {

double max_abs2(const double (&a)[2]) { return std::max(std::fabs(a[0]), std::fabs(a[1])); }

Config ideal_config() {
  Config c;
  c.law.nominal = kPaperTrueModel;  // nominal = true masses
  c.plant.disturbance = false;
  return c;
}

// The configuration this project recommends at 1 kHz without bus delay:
// a v that meets Theorem 2's bound with margin, the bumpless NTSMC layer
// and the sampling-aware TVSMC layer (law.hpp).
Config recommended_config(float n = 3.0f) {
  Config c;
  c.law.n = n;
  c.law.v = 20.0f;
  c.law.layer_dt_s = 1e-3f;
  c.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  return c;
}

TEST(ClosedLoopTest, IdealModelReachesZeroErrorAtTf) {
  const Summary s = run(ideal_config(), {});
  ASSERT_EQ(s.first_fault, law::Fault::kNone);
  // With d = 0 the only error sources are the zero-order hold and float
  // rounding of q (|q| ~ 2 rad: 2.4e-7 rad per ulp). 1e-5 rad is ~40 ulp;
  // measured 3.4e-7 rad and 3.0e-6 rad/s.
  EXPECT_LT(max_abs2(s.e_tf), 1e-5);
  EXPECT_LT(max_abs2(s.de_tf), 1e-4);
  EXPECT_LT(s.max_abs_e_after_tf, 1e-4);
  EXPECT_TRUE(s.sliding_bound_ok);
}

// Theorem 1 in closed loop: once alpha has vanished (t > T) the error
// follows q~ = ln(1 + b (tf - t)^n) with b fixed by the error at t1.
TEST(ClosedLoopTest, ErrorFollowsTheoremOneAfterT) {
  Config c = ideal_config();
  c.rate_hz = 10000.0;
  const double t1 = 1.5, n = static_cast<double>(c.law.n), tf = static_cast<double>(c.law.tf_s);
  std::vector<Sample> samples;
  run(c, [&](const Sample& s) {
    if (s.t_s >= t1 - 1e-9 && s.t_s <= 4.5) samples.push_back(s);
  });
  ASSERT_FALSE(samples.empty());
  for (int i = 0; i < 2; ++i) {
    const double e1 = samples.front().q_rad[i] - static_cast<double>(samples.front().qd_rad[i]);
    const double b = (std::exp(e1) - 1.0) / std::pow(tf - t1, n);
    double worst = 0.0;
    for (const Sample& s : samples) {
      const double e = s.q_rad[i] - static_cast<double>(s.qd_rad[i]);
      worst = std::max(worst, std::fabs(e - std::log(1.0 + b * std::pow(tf - s.t_s, n))));
    }
    // |e1| ~ 0.17 rad; float rounding of the measurement (2.4e-7) drives a
    // small residual sigma that shifts b: 1e-5 rad is 6e-5 relative.
    EXPECT_LT(worst, 1e-5) << "joint " << i << ", e(t1) = " << e1;
  }
}

TEST(ClosedLoopTest, PrintedGainFiveLosesTheSlidingSurface) {
  Config c;  // the paper's parameters as printed, v = 5
  const Summary s = run(c, {});
  EXPECT_FALSE(s.sliding_bound_ok);
  // The bound v > ||M0^-1 d|| fails by a factor ~3 on joint 2.
  EXPECT_GT(s.max_minv_d[1], 2.0 * static_cast<double>(c.law.v));
  // And the error does not converge: it runs away until the plausibility
  // limit (10 rad) faults the controller before tf.
  EXPECT_EQ(s.first_fault, law::Fault::kErrorOutOfRange);
  EXPECT_LT(s.first_fault_sample, 5000u);
}

TEST(ClosedLoopTest, SufficientGainConvergesUnderThePapersUncertainty) {
  Config c;
  c.law.v = 20.0f;  // > 1.2 x max ||M0^-1 d|| = 16.2 measured along the run
  const Summary s = run(c, {});
  ASSERT_EQ(s.first_fault, law::Fault::kNone);
  EXPECT_TRUE(s.sliding_bound_ok);
  // Inside the layer v sat(S1) balances M0^-1 d, so |sat(S1)| < 1 and
  // |S1| < eps; at tf, S1 = n (1 - e^{-q~}) ~ n q~: |q~(tf)| < eps / n.
  const double eps = static_cast<double>(c.law.eps);
  EXPECT_LT(max_abs2(s.e_tf), eps / 3.0);
  // After tf, |S2| ~ |q~| < eps in steady state; the switch from S1 to S2
  // adds a transient (3.4e-3 measured): 5 eps.
  EXPECT_LT(s.max_abs_e_after_tf, 5.0 * eps);
}

TEST(ClosedLoopTest, RecommendedConfigurationTracksWithinTheLayerAfterTf) {
  const Config c = recommended_config();
  const Summary s = run(c, {});
  ASSERT_EQ(s.first_fault, law::Fault::kNone);
  EXPECT_TRUE(s.sliding_bound_ok);
  const double eps = static_cast<double>(c.law.eps);
  EXPECT_LT(max_abs2(s.e_tf), eps / 3.0);
  // Bumpless transfer removes the switching transient: 2 eps (1.2e-3 measured).
  EXPECT_LT(s.max_abs_e_after_tf, 2.0 * eps);
  // No chattering at 1 kHz: the largest per-sample torque change outside
  // the first 0.1 s stays below 1 N m (0.19 measured; 98 N m with the
  // paper's fixed layer, see the next test).
  EXPECT_LT(s.max_du_elsewhere, 1.0);
}

TEST(ClosedLoopTest, FixedThinLayerChattersAtOneKilohertz) {
  Config c;
  c.law.v = 20.0f;
  const Summary s = run(c, {});
  // dt (tf - t) v / eps = 1e-3 * 5 * 20 / 1e-3 = 100 > 1: the sampled layer
  // overshoots every sample. This is why layer_dt_s exists.
  EXPECT_GT(s.max_du_elsewhere, 10.0);
}

// Theorem 7: the torque is continuous at tf for n > 2. The bound: the step
// at tf is at most 0.05 N m, ten times the per-millisecond change of the
// smooth feed-forward M0 qdd_d + G0 (~5 N m/s here) and 0.25 % of max |u|;
// max |u| over the run at most 25 N m (21.8 N m for the 50 kHz ideal loop).
TEST(ClosedLoopTest, TorqueStaysBoundedAndContinuousAcrossTf) {
  for (float n : {3.0f, 4.0f, 5.0f}) {
    const Summary s = run(recommended_config(n), {});
    ASSERT_EQ(s.first_fault, law::Fault::kNone) << "n = " << n;
    EXPECT_LT(s.u_jump_at_tf, 0.05) << "n = " << n;
    EXPECT_LT(s.max_abs_u, 25.0) << "n = " << n;
  }
}

// With the paper's equal layers S1 ~ n q~ and S2 ~ q~ at tf: sat() and so
// the torque step by a fraction of v ||M0||, several N m.
TEST(ClosedLoopTest, PapersEqualLayersStepTheTorqueAtTf) {
  Config c = recommended_config();
  c.law.ntsmc_layer = law::NtsmcLayer::kSameAsTvsmc;
  const Summary s = run(c, {});
  EXPECT_GT(s.u_jump_at_tf, 1.0);
}

// The bus case: one sample of delay and the wire's integer units. A layer
// sized for the delay (eps = 0.01, layer_dt = 4 dt) keeps the loop quiet;
// the price is a larger error, still within eps / n at tf.
TEST(ClosedLoopTest, OneSampleDelayAndWireQuantizationStayWithinTheLayer) {
  Config c = recommended_config();
  c.delay_samples = 1;
  c.wire = true;
  c.law.eps = 0.01f;
  c.law.layer_dt_s = 4e-3f;
  const Summary s = run(c, {});
  ASSERT_EQ(s.first_fault, law::Fault::kNone);
  EXPECT_LT(max_abs2(s.e_tf), 0.01 / 3.0);
  EXPECT_LT(s.max_abs_e_after_tf, 2.0 * 0.01);
  EXPECT_LT(s.max_du_elsewhere, 2.0);
}

TEST(ClosedLoopTest, RunIsDeterministic) {
  const Config c = recommended_config();
  std::vector<double> a, b;
  run(c, [&](const Sample& s) { a.push_back(static_cast<double>(s.u_cmd_Nm[0])); });
  run(c, [&](const Sample& s) { b.push_back(static_cast<double>(s.u_cmd_Nm[0])); });
  EXPECT_EQ(a, b);
}


// Delay compensation with an exact nominal model and no disturbance: the
// prediction differs from the plant only by its remainder (law.hpp,
// predict(): at most J (D h)^2 / 2 in dq, J (D h)^3 / 6 in q) and float
// rounding. With one period of delay that is ~1e-7 rad/s here and the
// compensated loop is the no-delay loop one period later: its e(tf) and
// max |e| after tf are the no-delay run's to within the float resolution of
// q near 2 rad, 4 ulp = 1e-6 rad (measured: within 2.1e-7 rad).
// With two periods the remainder is (D h)^2 = 4 times larger, and it shows:
// the NTSMC phase settles where the predicted dq~ cancels the prediction's
// dq error eps, i.e. with S2 = 0 at |q~| = K eps^beta, so the excess over
// the no-delay run grows like eps^beta: by 4^beta (10.1 for beta = 5/3)
// from one period to two at the same J (measured: 8.1). The two-period
// bounds are the one-period excess measured here (plus 4 ulp) times
// 4^beta, on top of the no-delay run and its 4 ulp.
// The same delay without compensation chatters (a period-2 oscillation of
// the switching term: 114 N m per sample measured against 0.24) and its
// error after tf grows 250-fold (2.1e-4 rad against 8.6e-7): the bounds
// below (10 N m, 10 x the no-delay bound, and 10 x the two-period bound)
// fail if compensation does nothing.
TEST(ClosedLoopTest, DelayCompensationRestoresTheNoDelayLoopWithAnExactModel) {
  Config c = recommended_config();
  c.law.nominal = kPaperTrueModel;
  c.plant.disturbance = false;
  const Summary s0 = run(c, {});
  ASSERT_EQ(s0.first_fault, law::Fault::kNone);
  const double ulp4 = 4 * 2.4e-7;
  const double beta = static_cast<double>(c.law.beta_p1) / c.law.beta_p2;
  double excess_tf = 0.0, excess_after = 0.0;  // one period's, then the two-period allowance
  for (uint32_t d : {1u, 2u}) {
    Config k = c;
    k.delay_samples = d;
    k.law.delay_periods = static_cast<int32_t>(d);
    const Summary sc = run(k, {});
    ASSERT_EQ(sc.first_fault, law::Fault::kNone) << d;
    const double e_tf = max_abs2(sc.e_tf) - max_abs2(s0.e_tf);
    const double e_after = sc.max_abs_e_after_tf - s0.max_abs_e_after_tf;
    EXPECT_LE(e_tf, ulp4 + excess_tf) << d;
    EXPECT_LE(e_after, ulp4 + excess_after) << d;
    EXPECT_LT(sc.max_du_elsewhere, 2 * s0.max_du_elsewhere + 0.1) << d;
    k.law.delay_periods = 0;
    const Summary su = run(k, {});
    EXPECT_GT(su.max_du_elsewhere, 10.0) << d;
    EXPECT_GT(su.max_abs_e_after_tf, 10 * (s0.max_abs_e_after_tf + ulp4 + excess_after)) << d;
    if (d == 1) {
      excess_tf = std::pow(4.0, beta) * (std::fabs(e_tf) + ulp4);
      excess_after = std::pow(4.0, beta) * (std::fabs(e_after) + ulp4);
    }
  }
}

// The bus (1 kHz, one period of delay, the wire's integer units, the
// paper's u_d, the 50 N m limit) with the true masses off the nominal ones
// (the heavy corner of +-50 %, a heavy upper and light lower link, a light
// upper and heavy lower one): the study's compensated tuning (v = 38.5,
// bumpless layer, eps = 0.1, layer_dt = 8 ms) without compensation, with
// the nominal prediction alone, and with the disturbance estimate (the
// study's gain 0.1, and 1).
//
// Bounds. The nominal prediction's excess error after tf over the
// uncompensated loop is driven by its bias h (M^-1 - M0^-1) u; the estimate
// cuts that bias by a factor of 25 or more (LawTest.DisturbanceEstimate-
// CutsTheOnePeriodPredictionErrorOfAHeavierPlant: what is left is its change
// over one period), so to first order it cuts the excess by as much: the
// test allows a tenth of it (a margin of 2.5 for the layer's nonlinearity)
// in |e(tf)| and in max |e| after tf. And it converges: max |e| after tf
// within the study's band, 0.02 rad, in every case, where the nominal
// prediction alone leaves it in the second.
// What fails: an estimate with the wrong sign or never updated (the
// nominal excess stays: 10x the allowance), one that is too slow to matter
// or clamped to nothing.
TEST(ClosedLoopTest, DisturbanceEstimateConvergesWhereTheNominalPredictionFails) {
  const double band = 0.02;
  int nominal_out_of_band = 0;
  for (const TwoLinkParams& tm : {TwoLinkParams{0.45f, 0.75f, 1.0f, 0.8f, kGravity_mps2},
                                  TwoLinkParams{0.45f, 0.40f, 1.0f, 0.8f, kGravity_mps2},
                                  TwoLinkParams{0.17f, 0.71f, 1.0f, 0.8f, kGravity_mps2}}) {
    Config c;
    c.plant = plant::TwoLinkPlant::Params::from(tm);
    c.law.v = 38.5f;
    c.law.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
    c.law.eps = 0.1f;
    c.law.layer_dt_s = 0.008f;
    c.delay_samples = 1;
    c.wire = true;
    c.torque_limit_Nm = 50.0;
    const Summary none = run(c, {});
    c.law.delay_periods = 1;
    const Summary nominal = run(c, {});
    ASSERT_EQ(none.first_fault, law::Fault::kNone);
    ASSERT_EQ(nominal.first_fault, law::Fault::kNone);
    const double excess_after = nominal.max_abs_e_after_tf - none.max_abs_e_after_tf;
    const double excess_tf = max_abs2(nominal.e_tf) - max_abs2(none.e_tf);
    ASSERT_GT(excess_after, 0.0) << tm.m1_kg << " " << tm.m2_kg;
    ASSERT_GT(excess_tf, 0.0) << tm.m1_kg << " " << tm.m2_kg;
    if (nominal.max_abs_e_after_tf > band) ++nominal_out_of_band;
    for (float gain : {0.1f, 1.0f}) {
      c.law.disturbance_gain = gain;
      const Summary est = run(c, {});
      ASSERT_EQ(est.first_fault, law::Fault::kNone) << gain;
      EXPECT_LE(est.max_abs_e_after_tf, none.max_abs_e_after_tf + excess_after / 10)
          << tm.m1_kg << " " << tm.m2_kg << " gain " << gain;
      EXPECT_LE(max_abs2(est.e_tf), max_abs2(none.e_tf) + excess_tf / 10)
          << tm.m1_kg << " " << tm.m2_kg << " gain " << gain;
      EXPECT_LE(est.max_abs_e_after_tf, band) << tm.m1_kg << " " << tm.m2_kg << " gain " << gain;
    }
  }
  EXPECT_GE(nominal_out_of_band, 1);
}

// The loop sets the law's prediction period from its rate (one source).
TEST(ClosedLoopTest, LoopLawTakesThePredictionPeriodFromTheRate) {
  Config c;
  c.rate_hz = 500.0;
  EXPECT_EQ(loop_law(c).period_s, 0.0f);  // no compensation: untouched
  c.law.delay_periods = 1;
  EXPECT_EQ(loop_law(c).period_s, 1.0f / 500.0f);
  std::string flag;
  EXPECT_EQ(validate_controller(c, flag), "");
}

}  // namespace
}  // namespace ftsmc::sim
