// The control law against the paper's statements, one property per test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <utility>
#include <limits>

#include "ftsmc/law.hpp"
#include "two_link_plant.hpp"

namespace ftsmc::law {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kDeg = 3.14159265f / 180.0f;

// The paper's initial state.
Measurement paper_initial() {
  return {{70.0f * kDeg, 50.0f * kDeg}, {20.0f * kDeg, -20.0f * kDeg}};
}

// A measurement at reference + error.
Measurement at(const RefSample& r, const Vec2& e, const Vec2& de) {
  return {r.q_rad + e, r.dq_radps + de};
}

State armed(const Params& p, const Measurement& m = paper_initial()) {
  State s;
  EXPECT_EQ(arm(p, s, m, PaperReference().sample(0.0f)), Fault::kNone);
  return s;
}

void expect_zero_torque(const Command& c) {
  EXPECT_EQ(c.torque_Nm[0], 0.0f);
  EXPECT_EQ(c.torque_Nm[1], 0.0f);
}

TEST(LawTest, SlidingVariableIsExactlyZeroAtArming) {
  for (float n : {3.0f, 4.0f, 5.0f}) {
    Params p;
    p.n = n;
    const State s = armed(p);
    const Command c = step(p, s, 0.0f, paper_initial(), PaperReference().sample(0.0f));
    ASSERT_EQ(c.fault, Fault::kNone);
    EXPECT_EQ(c.phase, Phase::kTvsmcReaching);
    EXPECT_EQ(c.s[0], 0.0f) << "n = " << n;
    EXPECT_EQ(c.s[1], 0.0f) << "n = " << n;
  }
}

TEST(LawTest, AlphaStartsAtMinusSigmaZeroAndVanishesWithItsRateAtT) {
  for (float T : {1.0f, 0.7f, 2.5f}) {
    Params p;
    p.T_s = T;
    const State s = armed(p);
    const Vec2 a0 = alpha(p, s, 0.0f);
    EXPECT_EQ(a0[0], s.D[0]);
    EXPECT_EQ(a0[1], s.D[1]);
    const Vec2 aT = alpha(p, s, T);
    const Vec2 daT = alpha_dot(p, s, T);
    // A T^2 + B T + D cancels to zero up to float rounding of terms of size
    // |D| (~6 here): 4 ulp of |D|.
    const float tol = 4.0f * 6e-7f * max_abs(s.D);
    EXPECT_NEAR(aT[0], 0.0f, tol) << "T = " << T;
    EXPECT_NEAR(aT[1], 0.0f, tol);
    EXPECT_NEAR(daT[0], 0.0f, tol / T);
    EXPECT_NEAR(daT[1], 0.0f, tol / T);
    // Truncated after T (13).
    const Vec2 after = alpha(p, s, T * 1.0001f);
    EXPECT_EQ(after[0], 0.0f);
    EXPECT_EQ(alpha_dot(p, s, T * 1.0001f)[1], 0.0f);
  }
}

TEST(LawTest, AlphaIsExactlyZeroAtTWhenTIsOne) {
  const Params p;  // T = 1: A = D, B = -2D, all exact in float
  const State s = armed(p);
  EXPECT_EQ(alpha(p, s, 1.0f)[0], 0.0f);
  EXPECT_EQ(alpha(p, s, 1.0f)[1], 0.0f);
  EXPECT_EQ(alpha_dot(p, s, 1.0f)[0], 0.0f);
}

// Theorem 1: on sigma = 0 the error is q~ = ln(1 + b (tf - t)^n) (9) with
// dq~ from (10). The law's S (= sigma after T) must vanish along it.
TEST(LawTest, AnalyticSolutionOfTheoremOneLiesOnTheSurface) {
  for (float n : {3.0f, 4.0f, 5.0f}) {
    Params p;
    p.n = n;
    const State s = armed(p);
    const PaperReference ref;
    const double t1 = 1.5, tf = 5.0;
    for (double q1 : {0.3, -0.2, 1.2}) {
      const double b = (std::exp(q1) - 1.0) / std::pow(tf - t1, n);
      for (double t = t1; t < tf - 0.05; t += 0.1) {
        const double tau = tf - t;
        const double e = std::log(1.0 + b * std::pow(tau, n));
        const double de = -b * n * std::pow(tau, n - 1) / (1.0 + b * std::pow(tau, n));
        const float tt = static_cast<float>(t);
        const RefSample r = ref.sample(tt);
        // Build the measurement in double so the float error is only one rounding.
        Measurement m;
        for (int i = 0; i < 2; ++i) {
          m.q_rad[i] = static_cast<float>(static_cast<double>(r.q_rad[i]) + e);
          m.dq_radps[i] = static_cast<float>(static_cast<double>(r.dq_radps[i]) + de);
        }
        const Command c = step(p, s, tt, m, r);
        ASSERT_EQ(c.fault, Fault::kNone);
        // sigma's terms are O(n) ~ 3..5 and the float rounding of q (|q| ~ 2)
        // is 1.2e-7 rad, amplified by n e^{-q~} <= 5 * 1.4: 2e-6 covers it.
        EXPECT_NEAR(c.s[0], 0.0f, 2e-6f) << "n=" << n << " q1=" << q1 << " t=" << t;
        EXPECT_NEAR(c.s[1], 0.0f, 2e-6f);
      }
    }
  }
}

// And (9) is the solution of sigma = 0, i.e. of dq~ = -n (1 - e^{-q~})/(tf - t) (7):
// integrate (7) independently and compare.
TEST(LawTest, TheoremOneOdeIntegratesToTheClosedForm) {
  const double n = 3.0, t1 = 1.0, tf = 5.0, q1 = 0.8;
  const double b = (std::exp(q1) - 1.0) / std::pow(tf - t1, n);
  auto f = [&](double t, double q) { return -n * (1.0 - std::exp(-q)) / (tf - t); };
  double q = q1, t = t1;
  const double h = 1e-4;
  while (t < 4.5 - 1e-12) {
    const double k1 = f(t, q), k2 = f(t + h / 2, q + h / 2 * k1), k3 = f(t + h / 2, q + h / 2 * k2),
                 k4 = f(t + h, q + h * k3);
    q += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += h;
  }
  EXPECT_NEAR(q, std::log(1.0 + b * std::pow(tf - t, n)), 1e-10);
}

TEST(LawTest, NtsmcTorqueIsFiniteAndExactAtZeroVelocityError) {
  const Params p;
  const State s = armed(p);
  const PaperReference ref;
  const float t = 7.0f;
  const RefSample r = ref.sample(t);
  const Command c = step(p, s, t, at(r, {}, {}), r);
  ASSERT_EQ(c.fault, Fault::kNone);
  EXPECT_EQ(c.phase, Phase::kNtsmc);
  // On the target: S2 = 0, F = qdd_d, so u = M0 qdd_d + C0 dq + G0 (29).
  const DynamicsTerms nom = terms(p.nominal, r.q_rad, r.dq_radps);
  const Vec2 u = nom.M * r.ddq_radps2 + nom.Cdq + nom.G;
  EXPECT_FLOAT_EQ(c.torque_Nm[0], u[0]);
  EXPECT_FLOAT_EQ(c.torque_Nm[1], u[1]);
  // And finite for the smallest non-zero errors (|dq~|^(2-beta) with denormals).
  for (float de : {std::numeric_limits<float>::denorm_min(), -1e-30f, 1e-12f}) {
    const Command d = step(p, s, t, at(r, {0.0f, 0.0f}, {de, -de}), r);
    ASSERT_EQ(d.fault, Fault::kNone);
    EXPECT_TRUE(is_finite(d.torque_Nm));
    EXPECT_NEAR(d.torque_Nm[0], u[0], 1e-3f);
  }
}

// S2 = q~ + K |dq~|^beta sgn(dq~) (22) and F's |dq~|^(2-beta), against
// double pow, over twelve decades of dq~ and for beta = 5/3, 7/5, 9/7.
TEST(LawTest, NtsmcPowersMatchDoublePrecisionOverTwelveDecades) {
  for (auto pq : {std::pair<int, int>{5, 3}, {7, 5}, {9, 7}}) {
    Params p;
    p.beta_p1 = pq.first;
    p.beta_p2 = pq.second;
    const double beta = static_cast<double>(pq.first) / pq.second;
    Params hp = p;
    hp.v = 1e-30f;  // take the switching term out: u = M0 F + C0 dq + G0
    const State s = armed(hp);  // step() runs only with the params it was armed with
    // A set point (dq_d = 0), so that dq = dq~ is exact in float.
    const HoldReference ref(Vec2{0.3f, -0.4f});
    const float t = 7.0f;
    const RefSample r = ref.sample(t);
    for (double de = 1e-10; de < 10.0; de *= 1.7) {
      for (double sg : {1.0, -1.0}) {
        const float def = static_cast<float>(sg * de);
        const Measurement m = at(r, {}, {def, 0.0f});
        const Command c = step(hp, s, t, m, r);
        ASSERT_EQ(c.fault, Fault::kNone);
        const double a = std::fabs(static_cast<double>(def));
        const double s2 = static_cast<double>(p.K) * std::pow(a, beta) * sg;
        // The bound was set for powf with a float exponent (rounded by 3e-8,
        // costing 3e-8 |ln a| relative) plus about 4 ulp (2.4e-7) for powf,
        // a*a, division and K product. pow_ratio takes the exponent
        // (2 p2 - p1)/p2 exactly and is within 3.5 ulp (fastmath_test); the
        // bound is kept as it was.
        const double rel = 3e-8 * std::fabs(std::log(a)) + 2.4e-7;
        EXPECT_NEAR(c.s[0], s2, rel * std::fabs(s2)) << "dq~ = " << def;
        // F_0 from the torque: (u - C0 dq - G0) = M0 F, joint 2's F is qdd_d.
        const double f0 = static_cast<double>(r.ddq_radps2[0]) -
                          sg * std::pow(a, 2.0 - beta) / (static_cast<double>(p.K) * beta);
        const double f1 = static_cast<double>(r.ddq_radps2[1]);
        const DynamicsTerms nm = terms(p.nominal, m.q_rad, m.dq_radps);
        const double u0 = nm.M.a00 * f0 + nm.M.a01 * f1 + nm.Cdq[0] + nm.G[0];
        EXPECT_NEAR(c.torque_Nm[0], u0, 2e-6 * (1.0 + std::fabs(u0))) << "dq~ = " << def;
      }
    }
  }
}

// The tau_min guard (docs/paper-reproduction.md, section 1): with dq~ off the surface, the plain 1/(tf - t) gain would
// give |u| ~ M0 |dq~| (n - 1)/(tf - t) -> 2e4 N m one microsecond before tf.
// The guard caps the divisor at tau_min.
TEST(LawTest, TauGuardBoundsTheTorqueJustBeforeTf) {
  const Params p;
  const State s = armed(p);
  const PaperReference ref;
  const Vec2 de{0.01f, -0.01f};
  for (float dt_before : {1e-2f, 1e-3f, 1e-6f, 0.0f}) {
    const float t = p.tf_s - dt_before;
    const RefSample r = ref.sample(t);
    const Command c = step(p, s, t, at(r, {}, de), r);
    ASSERT_EQ(c.fault, Fault::kNone);
    EXPECT_GE(c.tau_s, p.tau_min_s);
    // Bound: ||M0|| (|qdd_d| + |dq~| (n - 1)/tau_min + v) + |C0 dq| + |G0|,
    // with ||M0||_inf <= 2.2 kg m^2, |qdd_d| <= 0.92, 0.01 * 2/0.01 = 2, v = 5,
    // |G0| <= 9.81 * (0.8 + 0.4) = 11.8: 2.2 * 7.92 + 11.8 + 1 < 31 N m.
    EXPECT_LT(max_abs(c.torque_Nm), 31.0f) << "t = tf - " << dt_before;
  }
}

TEST(LawTest, ExponentialTermCannotOverflowFloat) {
  Params p;
  p.max_abs_error_rad = kMaxErrorLimit_rad;
  const State s = armed(p);
  const PaperReference ref;
  const RefSample r = ref.sample(2.0f);
  // q~ = -100 rad would make e^{-q~} = Inf.
  for (float e : {-100.0f, 100.0f, -20.5f, 3e38f}) {
    const Command c = step(p, s, 2.0f, at(r, {e, 0.0f}, {}), r);
    EXPECT_EQ(c.fault, Fault::kErrorOutOfRange) << e;
    expect_zero_torque(c);
  }
  // At the limit the torque is huge but finite.
  const Command c = step(p, s, 2.0f, at(r, {-19.9f, 0.0f}, {}), r);
  EXPECT_EQ(c.fault, Fault::kNone);
  EXPECT_TRUE(is_finite(c.torque_Nm));
}

TEST(LawTest, EveryBadInputGivesItsOwnFaultAndZeroTorque) {
  const Params p;
  const State s = armed(p);
  const PaperReference ref;
  const RefSample r = ref.sample(1.0f);
  const Measurement good = at(r, {0.1f, 0.1f}, {});
  RefSample bad_ref = r;
  bad_ref.ddq_radps2[1] = kNaN;
  struct Case {
    const char* what;
    Command c;
    Fault want;
  };
  Params bad_p = p;
  bad_p.n = 2.0f;
  Params other_p = p;  // valid, but not what s was armed with
  other_p.v = 19.5f;
  const Case cases[] = {
      {"NaN q", step(p, s, 1.0f, {{kNaN, 0.0f}, {}}, r), Fault::kNonFiniteMeasurement},
      {"Inf dq", step(p, s, 1.0f, {r.q_rad, {0.0f, -kInf}}, r), Fault::kNonFiniteMeasurement},
      {"NaN reference", step(p, s, 1.0f, good, bad_ref), Fault::kNonFiniteReference},
      {"NaN time", step(p, s, kNaN, good, r), Fault::kNonFiniteTime},
      {"Inf time", step(p, s, kInf, good, r), Fault::kNonFiniteTime},
      {"negative time", step(p, s, -1e-3f, good, r), Fault::kTimeBeforeArming},
      {"not armed", step(p, State{}, 1.0f, good, r), Fault::kNotArmed},
      {"invalid params", step(bad_p, s, 1.0f, good, r), Fault::kInvalidParams},
      {"invalid params, not armed", step(bad_p, State{}, 1.0f, good, r), Fault::kInvalidParams},
      {"params changed since arming", step(other_p, s, 1.0f, good, r),
       Fault::kParamsChangedSinceArming},
      {"NaN dq_d", step(p, s, 1.0f, good, [&] { RefSample b = r; b.dq_radps[0] = kNaN; return b; }()),
       Fault::kNonFiniteReference},
      {"Inf q_d", step(p, s, 1.0f, good, [&] { RefSample b = r; b.q_rad[1] = kInf; return b; }()),
       Fault::kNonFiniteReference},
      {"error too large", step(p, s, 1.0f, at(r, {0.0f, 10.5f}, {}), r), Fault::kErrorOutOfRange},
      {"too fast", step(p, s, 1.0f, {r.q_rad, {150.0f, 0.0f}}, r), Fault::kVelocityOutOfRange},
  };
  for (const Case& k : cases) {
    EXPECT_EQ(k.c.fault, k.want) << k.what;
    expect_zero_torque(k.c);
  }
}

// step() does not re-validate its Params: arm() latches the validated set
// and step() requires the same bits. A caller that edits its Params after
// arming (in place, the same object) gets a fault until it re-arms, never
// a torque computed with unvalidated values.
TEST(LawTest, ParamsEditedAfterArmingFaultUntilRearmed) {
  Params p;
  State s = armed(p);
  const PaperReference ref;
  const RefSample r = ref.sample(0.5f);
  const Measurement m = at(r, {0.01f, -0.01f}, {});
  ASSERT_EQ(step(p, s, 0.5f, m, r).fault, Fault::kNone);
  p.eps = -1.0f;  // invalid, in place
  EXPECT_EQ(step(p, s, 0.5f, m, r).fault, Fault::kInvalidParams);
  expect_zero_torque(step(p, s, 0.5f, m, r));
  p.eps = 2e-3f;  // valid but different
  EXPECT_EQ(step(p, s, 0.5f, m, r).fault, Fault::kParamsChangedSinceArming);
  expect_zero_torque(step(p, s, 0.5f, m, r));
  s = armed(p);
  EXPECT_EQ(step(p, s, 0.5f, m, r).fault, Fault::kNone);
}

TEST(LawTest, SameParamsSeesEveryField) {
  const Params p;
  EXPECT_TRUE(same_params(p, Params{}));
  // One change per field; each must be seen by same_params and by the
  // digest step() checks (a field left out of either would let step() run
  // with an unvalidated value).
  auto changed = [&](auto edit) {
    Params q = p;
    edit(q);
    return !same_params(p, q) && !same_params(q, p) && params_digest_of(p) != params_digest_of(q);
  };
  EXPECT_TRUE(changed([](Params& q) { q.n = 3.5f; }));
  EXPECT_TRUE(changed([](Params& q) { q.T_s = 0.5f; }));
  EXPECT_TRUE(changed([](Params& q) { q.tf_s = 6.0f; }));
  EXPECT_TRUE(changed([](Params& q) { q.beta_p1 = 7; }));
  EXPECT_TRUE(changed([](Params& q) { q.beta_p2 = 5; }));
  EXPECT_TRUE(changed([](Params& q) { q.K = 11.0f; }));
  EXPECT_TRUE(changed([](Params& q) { q.eps = 2e-3f; }));
  EXPECT_TRUE(changed([](Params& q) { q.v = 19.5f; }));
  EXPECT_TRUE(changed([](Params& q) { q.ntsmc_layer = NtsmcLayer::kScaledByOneOverN; }));
  EXPECT_TRUE(changed([](Params& q) { q.layer_dt_s = 1e-3f; }));
  EXPECT_TRUE(changed([](Params& q) { q.nominal.m1_kg = 0.31f; }));
  EXPECT_TRUE(changed([](Params& q) { q.nominal.m2_kg = 0.51f; }));
  EXPECT_TRUE(changed([](Params& q) { q.nominal.l1_m = 1.01f; }));
  EXPECT_TRUE(changed([](Params& q) { q.nominal.l2_m = 0.81f; }));
  EXPECT_TRUE(changed([](Params& q) { q.nominal.g_mps2 = 9.8f; }));
  EXPECT_TRUE(changed([](Params& q) { q.tau_min_s = 0.02f; }));
  EXPECT_TRUE(changed([](Params& q) { q.max_abs_error_rad = 11.0f; }));
  EXPECT_TRUE(changed([](Params& q) { q.max_abs_velocity_radps = 101.0f; }));
  EXPECT_TRUE(changed([](Params& q) { q.ntsmc_eps = 1e-3f; }));
  EXPECT_TRUE(changed([](Params& q) { q.delay_periods = 1; }));
  EXPECT_TRUE(changed([](Params& q) { q.period_s = 1e-3f; }));
  EXPECT_TRUE(changed([](Params& q) { q.disturbance_gain = 0.1f; }));
  // Bits, not values: -0 is not +0 (layer_dt_s = -0 would validate too,
  // but it is not the latched set).
  EXPECT_TRUE(changed([](Params& q) { q.layer_dt_s = -0.0f; }));
  // Every byte of the fields counts: the smallest change of a float.
  EXPECT_TRUE(changed([](Params& q) { q.v = std::nextafter(q.v, 10.0f); }));
}

// The law's nominal dynamics (two sin_cos calls, constants latched by arm())
// are model.hpp's inertia/coriolis/gravity: one model, checked here.
TEST(LawTest, NominalTermsEqualTheModelsTerms) {
  Params p;
  p.nominal = TwoLinkParams{0.37f, 0.61f, 1.1f, 0.7f, 9.81f};
  const State s = armed(p);
  double worst = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const Vec2 q{-7.0f + 0.0071f * static_cast<float>(i), 3.0f - 0.0043f * static_cast<float>(i)};
    const Vec2 dq{2.0f * std::sin(0.1f * static_cast<float>(i)), -1.5f + 0.0017f * static_cast<float>(i)};
    const DynamicsTerms a = nominal_terms(s, q, dq);
    const DynamicsTerms b = terms(p.nominal, q, dq);
    // Inertia and Coriolis use the same sin_cos(phi) and operation order:
    // identical bits.
    EXPECT_EQ(a.M.a00, b.M.a00);
    EXPECT_EQ(a.M.a01, b.M.a01);
    EXPECT_EQ(a.M.a10, b.M.a10);
    EXPECT_EQ(a.M.a11, b.M.a11);
    EXPECT_EQ(a.Cdq[0], b.Cdq[0]);
    EXPECT_EQ(a.Cdq[1], b.Cdq[1]);
    // Gravity takes cos(theta + phi) from the addition theorem: a few ulp
    // of the 9.8 N m scale (sin_cos is within 3e-7; four products).
    for (int j = 0; j < 2; ++j) {
      const double d = std::fabs(static_cast<double>(a.G[j]) - static_cast<double>(b.G[j]));
      worst = std::max(worst, d);
      EXPECT_LE(d, 1e-5) << "q = " << q[0] << ", " << q[1];
    }
  }
  std::printf("gravity, law vs model.hpp: max |diff| %.3g N m\n", worst);
}

TEST(LawTest, ArmRefusesBadInputsAndStaysDisarmed) {
  const Params p;
  State s;
  EXPECT_EQ(arm(p, s, {{kNaN, 0.0f}, {}}, PaperReference().sample(0.0f)),
            Fault::kNonFiniteMeasurement);
  EXPECT_FALSE(s.armed);
  Params bad = p;
  bad.eps = 0.0f;
  EXPECT_EQ(arm(bad, s, paper_initial(), PaperReference().sample(0.0f)), Fault::kInvalidParams);
  EXPECT_FALSE(s.armed);
}

TEST(LawTest, PhasesSwitchAtTAndTf) {
  const Params p;
  EXPECT_EQ(phase_at(p, 0.0f), Phase::kTvsmcReaching);
  EXPECT_EQ(phase_at(p, 1.0f), Phase::kTvsmcReaching);
  EXPECT_EQ(phase_at(p, 1.001f), Phase::kTvsmc);
  EXPECT_EQ(phase_at(p, 5.0f), Phase::kTvsmc);
  EXPECT_EQ(phase_at(p, 5.001f), Phase::kNtsmc);
}

TEST(LawTest, BumplessLayerMatchesSaturationAcrossTf) {
  // At tf with q~ small and dq~ = 0: S1 = n (1 - e^{-q~}) ~ n q~, S2 = q~.
  Params p;
  p.ntsmc_layer = NtsmcLayer::kScaledByOneOverN;
  const State s = armed(p);
  const PaperReference ref;
  const Vec2 e{2e-4f, -1e-4f};
  const RefSample r0 = ref.sample(p.tf_s);
  const Command before = step(p, s, p.tf_s, at(r0, e, {}), r0);
  const float t1 = p.tf_s + 1e-6f;
  const RefSample r1 = ref.sample(t1);
  const Command after = step(p, s, t1, at(r1, e, {}), r1);
  ASSERT_EQ(after.phase, Phase::kNtsmc);
  EXPECT_NEAR(before.sat_s[0], after.sat_s[0], 1e-3f);
  EXPECT_NEAR(before.sat_s[1], after.sat_s[1], 1e-3f);
  // The paper's equal layers differ by a factor ~n there (alpha's
  // coefficients do not depend on the layer: the same arming state).
  p.ntsmc_layer = NtsmcLayer::kSameAsTvsmc;
  const Command paper_after = step(p, armed(p), t1, at(r1, e, {}), r1);
  EXPECT_GT(std::fabs(before.sat_s[0] - paper_after.sat_s[0]), 0.2f);
}

TEST(LawTest, SampledLayerShrinksToEpsAtTf) {
  Params p;
  p.layer_dt_s = 1e-3f;
  p.v = 20.0f;
  const State s = armed(p);
  const PaperReference ref;
  const RefSample r = ref.sample(0.5f);
  // max(1e-3, 1e-3 * 4.5 * 20) = 0.09 at t = 0.5; eps at tf.
  EXPECT_FLOAT_EQ(step(p, s, 0.5f, at(r, {}, {}), r).eps, 0.09f);
  const RefSample rf = ref.sample(p.tf_s);
  EXPECT_FLOAT_EQ(step(p, s, p.tf_s, at(rf, {}, {}), rf).eps, p.eps);
}


// FNV-1a over every field of the Commands of a sweep: three tunings, times
// in every phase, errors and velocities over their ranges.
uint64_t fnv(uint64_t h, const void* p, size_t n) {
  const unsigned char* b = static_cast<const unsigned char*>(p);
  for (size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 1099511628211ull;
  }
  return h;
}
uint64_t hash_command(uint64_t h, const Command& c) {
  const float f[] = {c.torque_Nm[0], c.torque_Nm[1], c.s[0], c.s[1], c.sat_s[0], c.sat_s[1],
                     c.error_rad[0], c.error_rad[1], c.derror_radps[0], c.derror_radps[1], c.tau_s, c.eps};
  h = fnv(h, f, sizeof f);
  const uint8_t e[] = {static_cast<uint8_t>(c.phase), static_cast<uint8_t>(c.fault)};
  return fnv(h, e, sizeof e);
}
// u_hist: what the State's torque history holds before every step (the law
// without compensation must not read it).
uint64_t sweep_hash(float u_hist) {
  uint64_t h = 14695981039346656037ull;
  Params ps[3];
  ps[1].v = 19.5f;
  ps[1].ntsmc_layer = NtsmcLayer::kScaledByOneOverN;
  ps[1].eps = 0.01f;
  ps[1].layer_dt_s = 0.004f;
  ps[2].v = 38.5f;
  ps[2].eps = 0.1f;
  ps[2].layer_dt_s = 0.008f;
  ps[2].K = 0.03f;
  ps[2].n = 4.0f;
  const PaperReference ref;
  for (const Params& p : ps) {
    State s;
    const Measurement m0{{1.2f, 0.8f}, {0.3f, -0.3f}};
    if (arm(p, s, m0, ref.sample(0.0f)) != Fault::kNone) return 0;
    for (int it = 0; it < 1200; ++it) {
      const float t = static_cast<float>(it) * 0.0071f;  // 0 .. 8.5 s: every phase
      const RefSample r = ref.sample(t);
      const float a = static_cast<float>((it * 37) % 101 - 50) / 50.0f;  // -1 .. 1
      const float b = static_cast<float>((it * 53) % 97 - 48) / 48.0f;
      const Measurement m{{r.q_rad[0] + 0.3f * a * a * a, r.q_rad[1] - 0.2f * b},
                          {r.dq_radps[0] + 2.0f * b * b * b, r.dq_radps[1] + 0.7f * a}};
      s.u_hist_Nm[0] = {u_hist, -u_hist};
      s.u_hist_Nm[1] = {-u_hist, u_hist};
      h = hash_command(h, step(p, s, t, m, r));
    }
  }
  return h;
}

// Without delay compensation (delay_periods = 0, ntsmc_eps = 0) every bit
// of every Command is what the law computed before it had either option:
// the constant is this sweep's hash under the implementation that had
// neither (same inputs, same fields), so any change to the uncompensated
// path, however small (one ulp of one torque), changes it. The torque
// history is filled with 0 and with 1e3 N m: never read without a delay.
TEST(LawTest, WithoutDelayCompensationEveryCommandIsBitIdenticalToTheLawAsPrinted) {
  constexpr uint64_t kHashOfTheLawWithoutCompensation = 0x04501ce9437f7c4aull;
  EXPECT_EQ(sweep_hash(0.0f), kHashOfTheLawWithoutCompensation);
  EXPECT_EQ(sweep_hash(1e3f), kHashOfTheLawWithoutCompensation);
}

TEST(LawTest, LoopStepRecordsTheTorqueItReturnsAndTheConstStepDoesNot) {
  Params p;
  p.delay_periods = 2;
  p.period_s = 1e-3f;
  State s = armed(p);
  const PaperReference ref;
  const RefSample r = ref.sample(0.0f);
  const Command c1 = step(p, s, 0.0f, paper_initial(), r);
  ASSERT_EQ(c1.fault, Fault::kNone);
  EXPECT_EQ(s.u_hist_Nm[1][0], c1.torque_Nm[0]);
  EXPECT_EQ(s.u_hist_Nm[0][0], 0.0f);
  const Command c2 = step(p, s, 1e-3f, paper_initial(), ref.sample(1e-3f));
  EXPECT_EQ(s.u_hist_Nm[0][1], c1.torque_Nm[1]);
  EXPECT_EQ(s.u_hist_Nm[1][1], c2.torque_Nm[1]);
  const State before = s;
  const State& cs = s;
  (void)step(p, cs, 2e-3f, paper_initial(), ref.sample(2e-3f));
  EXPECT_EQ(s.u_hist_Nm[1][0], before.u_hist_Nm[1][0]);
  // A fault records zero torque (what the loop sends then).
  Measurement bad = paper_initial();
  bad.q_rad[0] = kNaN;
  EXPECT_EQ(step(p, s, 3e-3f, bad, ref.sample(3e-3f)).fault, Fault::kNonFiniteMeasurement);
  EXPECT_EQ(s.u_hist_Nm[1][0], 0.0f);
  EXPECT_EQ(s.u_hist_Nm[1][1], 0.0f);
}

// predict() against the true plant (host_sim/plant: double, RK4 with 100
// sub-steps per period, so its own error is ~1e-15) over one and two
// periods at 1 kHz, with the torque held as the drive holds it.
//
// Bounds, per component, from the scheme (law.hpp, predict()): the model
// is evaluated once, at the measured state, and each period's acceleration
// a_j = M0^-1 (u_j - C0 dq - G0) is held; over D periods the state-dependent
// part drifts by at most J t after t, J = max |d/dt qdd(x(t), u_j)| over
// the interval and over both torques, so the error is at most
// J (D h)^2 / 2 in dq and J (D h)^3 / 6 in q.
//  - exact model (nominal = true, no u_d): only that remainder, with J taken
//    as 1.5 x the largest secant slope of the plant's qdd(x(t), u_j) over
//    its 10 sub-intervals per period, for each u_j along the trajectory
//    (the jerk varies by far less than half its size within 1 ms: the arm's
//    fastest dynamics are ~0.1 s), plus float rounding: 4 ulp of |q| (<=
//    2.4e-7 rad at 2 rad) and of |dq|.
//  - mismatched model (true masses 0.5/0.8 kg, nominal 0.3/0.5): the error
//    is then dominated by the model, h |qdd - qdd0| in dq and h^2/2 |qdd -
//    qdd0| in q for one period, with qdd - qdd0 from the two plants at the
//    start; what is left must be within the remainder of the nominal model.
// Both sides are checked: the error stays inside the bound, and for the
// mismatched case it is the model's (so a predictor that ignored the torque
// or the model would miss it by far more than the bound).
TEST(LawTest, PredictionMatchesTheTruePlantOverOneAndTwoPeriods) {
  using plant::TwoLinkPlant;
  const double h = 1e-3;
  const double ulp_q = 4 * 2.4e-7, ulp_dq = 4 * 1.2e-6;  // |dq| < 10 rad/s here
  int cases = 0;
  for (bool exact : {true, false}) {
    Params p;
    p.delay_periods = 1;
    p.period_s = 1e-3f;
    p.nominal = exact ? kPaperTrueModel : kPaperNominalModel;
    TwoLinkPlant::Params tp = TwoLinkPlant::Params::from(kPaperTrueModel, false);
    tp.substeps = 100;
    TwoLinkPlant::Params np = TwoLinkPlant::Params::from(p.nominal, false);
    np.substeps = 100;
    for (int periods : {1, 2}) {
      p.delay_periods = periods;
      for (int k = 0; k < 12; ++k) {
        const float a = static_cast<float>(k) * 0.55f;
        const Measurement m{{0.3f + 0.9f * std::sin(a), -0.4f + 1.1f * std::cos(1.3f * a)},
                            {2.0f * std::cos(0.7f * a), -3.0f * std::sin(a)}};
        const Vec2 u0{8.0f * std::cos(a), -3.0f + std::sin(2.0f * a)};
        const Vec2 u1{u0[0] + 1.5f, u0[1] - 0.5f};
        State s = armed(p, m);
        s.u_hist_Nm[0] = periods == 2 ? u0 : Vec2{};
        s.u_hist_Nm[1] = periods == 2 ? u1 : u0;
        const Measurement x = predict(p, s, m);
        // The two plants over the same periods, with the jerk estimate.
        TwoLinkPlant::State x0;
        x0.q_rad = {m.q_rad[0], m.q_rad[1]};
        x0.dq_radps = {m.dq_radps[0], m.dq_radps[1]};
        TwoLinkPlant tru(tp, x0), nom(np, x0);
        double J = 0;
        const plant::Vec2d ua{u0[0], u0[1]}, ub{u1[0], u1[1]};
        for (int j = 0; j < periods; ++j) {
          const plant::Vec2d ud = periods == 2 && j == 1 ? ub : ua;
          for (TwoLinkPlant* pl : {&tru, &nom}) {
            for (int sub = 0; sub < 10; ++sub) {
              const auto st = pl->state();
              pl->step(h / 10, ud);
              const auto sn = pl->state();
              // The drift of qdd(x(t), u_j) for each torque the prediction holds.
              for (const plant::Vec2d& uj : {ua, ub}) {
                if (periods == 1 && &uj == &ub) continue;
                const auto qa = pl->acceleration(st.t_s, st.q_rad, st.dq_radps, uj);
                const auto qb = pl->acceleration(sn.t_s, sn.q_rad, sn.dq_radps, uj);
                for (int i = 0; i < 2; ++i) J = std::max(J, 1.5 * std::fabs(qb[i] - qa[i]) / (h / 10));
              }
            }
          }
        }
        const double P = periods;
        // The remainder of the frozen model over P h.
        const double rem_dq = J * (P * h) * (P * h) / 2;
        const double rem_q = J * (P * h) * (P * h) * (P * h) / 6;
        double model_dq = 0;
        for (int i = 0; i < 2; ++i) {
          const double eq = static_cast<double>(x.q_rad[i]) - tru.state().q_rad[i];
          const double edq = static_cast<double>(x.dq_radps[i]) - tru.state().dq_radps[i];
          if (exact) {
            EXPECT_LE(std::fabs(eq), rem_q + P * ulp_q) << k << " joint " << i;
            EXPECT_LE(std::fabs(edq), rem_dq + P * ulp_dq) << k << " joint " << i;
          } else {
            // The model's part: the nominal plant's state against the true one.
            const double mq = nom.state().q_rad[i] - tru.state().q_rad[i];
            const double mdq = nom.state().dq_radps[i] - tru.state().dq_radps[i];
            EXPECT_LE(std::fabs(eq - mq), rem_q + P * ulp_q) << k << " joint " << i;
            EXPECT_LE(std::fabs(edq - mdq), rem_dq + P * ulp_dq) << k << " joint " << i;
            model_dq = std::max(model_dq, std::fabs(mdq));
          }
          ++cases;
        }
        // ... and that part is what the error is made of: far above the
        // bound, 10 x for one period. The model's part grows like P h, the
        // frozen model's remainder like (P h)^2: over two periods the margin
        // is half, 10 / P x.
        if (!exact) EXPECT_GT(model_dq, 10 / P * (rem_dq + P * ulp_dq)) << k;
      }
    }
  }
  EXPECT_EQ(cases, 96);
}

// The disturbance estimate against the true plant (host_sim/plant, RK4 with
// 100 sub-steps per period), true masses 1.5 x nominal (0.45 / 0.75 kg, the
// heavy corner of the study's +-50 %), a smooth torque held one period at
// a time, one period of prediction at 1 kHz. The loop's State runs the
// estimator: step(State&) each period; the test overwrites the recorded
// torque with its own before the next prediction, as the drive would apply.
//
// Bounds. Let p_k be the nominal prediction of dq(k+1) (M0 alone) and
// E_k = dq(k+1) - p_k its error: h times the period's mean of the
// acceleration M0 misses, scheme remainder included. With gain 1 the
// estimate at k is d_k = E_{k-1} / h (the residual of the last prediction,
// which already held d_{k-1}, plus d_{k-1}), so the corrected error is
//   E_k - h d_k = E_k - E_{k-1}:
// the change of the model term over one period plus the change of the
// remainder, exactly up to float rounding (the residual is divided by h and
// multiplied by it again: 4 ulp of |dq| <= 4 rad/s per stage, three
// stages). The test checks that identity, and so the factor by which the
// estimate cuts the error is |E|max / |E_k - E_{k-1}|max: the period over
// which the model term changes by its own size, in periods. Here the torque
// (gravity of the true arm, damping 2 N m s, a 0.5 Hz excitation) is
// smooth, but its damping follows the measured velocity, which the model
// error itself moves: the term changes within a few tens of periods, and
// the test asks for a factor of 25.
//  - with the exact model E_k is the scheme remainder alone, and the
//    corrected error E_k - E_{k-1} is at most twice the largest remainder
//    (plus rounding): no worse than uncorrected within that bound.
// What fails: an estimate with the wrong sign (error doubled), one never
// updated (error unchanged: factor 1), one whose gain is not the Params'.
TEST(LawTest, DisturbanceEstimateCutsTheOnePeriodPredictionErrorOfAHeavierPlant) {
  using plant::TwoLinkPlant;
  const double h = 1e-3;
  const double ulp_dq = 4 * 4.8e-7;  // 4 ulp of |dq| <= 4 rad/s
  for (bool exact : {false, true}) {
    const TwoLinkParams heavy{0.45f, 0.75f, 1.0f, 0.8f, kGravity_mps2};
    Params p;
    p.delay_periods = 1;
    p.period_s = 1e-3f;
    p.disturbance_gain = 1.0f;
    p.nominal = exact ? heavy : kPaperNominalModel;
    Params p0 = p;
    p0.disturbance_gain = 0.0f;
    TwoLinkPlant::Params tp = TwoLinkPlant::Params::from(heavy, false);
    tp.substeps = 100;
    TwoLinkPlant::State x0;
    x0.q_rad = {0.4, -0.3};
    x0.dq_radps = {0.5, -0.8};
    TwoLinkPlant tru(tp, x0);
    const Measurement m0{{0.4f, -0.3f}, {0.5f, -0.8f}};
    State s = armed(p, m0);
    State s0 = armed(p0, m0);
    double e_c = 0, e_u = 0, de_u = 0, dev = 0, max_dq = 0;
    double prev_u[2] = {0, 0};
    bool have_prev = false;
    for (int k = 0; k < 1000; ++k) {
      const double t = k * h;
      const auto st = tru.state();
      const Measurement m{{static_cast<float>(st.q_rad[0]), static_cast<float>(st.q_rad[1])},
                          {static_cast<float>(st.dq_radps[0]), static_cast<float>(st.dq_radps[1])}};
      // The true gravity (1.5 x the nominal one), damping and a 0.5 Hz
      // excitation: a bounded, smooth motion.
      const DynamicsTerms g0 = nominal_terms(s0, m.q_rad, m.dq_radps);
      const Vec2 u{1.5f * g0.G[0] - 2.0f * m.dq_radps[0] + static_cast<float>(4.0 * std::sin(3.14159265 * t)),
                   1.5f * g0.G[1] - 2.0f * m.dq_radps[1] + static_cast<float>(2.0 * std::cos(3.14159265 * t))};
      s.u_hist_Nm[1] = u;
      s0.u_hist_Nm[1] = u;
      const Measurement pc = predict(p, s, m);
      const Measurement pu = predict(p0, s0, m);
      // The estimator's update: the reference at the measurement (no fault).
      const RefSample r{m.q_rad, m.dq_radps, Vec2{}};
      ASSERT_EQ(step(p, s, static_cast<float>(t), m, r).fault, Fault::kNone) << k;
      ASSERT_EQ(step(p0, s0, static_cast<float>(t), m, r).fault, Fault::kNone) << k;
      tru.step(h, plant::Vec2d{u[0], u[1]});
      const auto sn = tru.state();
      for (int i = 0; i < 2; ++i) {
        const double eu = sn.dq_radps[i] - pu.dq_radps[i];
        const double ec = sn.dq_radps[i] - pc.dq_radps[i];
        max_dq = std::max(max_dq, std::fabs(sn.dq_radps[i]));
        if (k >= 1) {
          e_u = std::max(e_u, std::fabs(eu));
          e_c = std::max(e_c, std::fabs(ec));
          if (have_prev) {
            de_u = std::max(de_u, std::fabs(eu - prev_u[i]));
            // The identity E_k - h d_k = E_k - E_{k-1}, to rounding.
            dev = std::max(dev, std::fabs(ec - (eu - prev_u[i])));
          }
        }
        prev_u[i] = eu;
      }
      have_prev = true;
    }
    ASSERT_LE(max_dq, 3.0);
    EXPECT_LE(dev, 3 * ulp_dq) << exact;
    EXPECT_LE(e_c, de_u + 3 * ulp_dq) << exact;
    if (!exact) {
      // The factor: |E|max / |E_k - E_{k-1}|max of this motion, >= 25.
      EXPECT_LE(25 * de_u, e_u);
      EXPECT_LE(25 * e_c, e_u) << e_c << " " << e_u;
    } else {
      EXPECT_LE(e_c, 2 * e_u + 3 * ulp_dq) << e_c << " " << e_u;
    }
  }
}

// The estimate's state: arm() resets it, a huge residual is clamped to
// the bound arm() derives (kDisturbanceTorque_Nm x trace_max / det_min of
// M0: 50 x 2.24 / 0.096 = 1166.7 rad/s^2 for the paper's nominal model), a
// NaN in a corrupted State does not come through as NaN, and a faulted step
// holds the estimate (no residual against a prediction its zero torque
// broke). What fails: no reset at arm() (an old estimate biases the first
// prediction), no clamp (1e6 rad/s^2 reaches the prediction), a clamp
// that drops the sign, a residual taken after a fault.
TEST(LawTest, DisturbanceEstimateIsResetAtArmingClampedAndHeldOverAFault) {
  Params p;
  p.delay_periods = 1;
  p.period_s = 1e-3f;
  p.disturbance_gain = 1.0f;
  State s;
  s.dist_excess_radps2 = {5.0f, -5.0f};
  s.dist_gain_next_per_s = 7.0f;
  ASSERT_EQ(arm(p, s, paper_initial(), PaperReference().sample(0.0f)), Fault::kNone);
  EXPECT_EQ(s.dist_excess_radps2[0], 0.0f);
  EXPECT_EQ(s.dist_excess_radps2[1], 0.0f);
  EXPECT_EQ(s.dist_gain_next_per_s, 0.0f);
  EXPECT_NEAR(s.dist_max_radps2, 50.0 * 2.24 / 0.096, 1e-3);
  EXPECT_NEAR(s.dist_gain_per_s, 1000.0f, 1e-3f);  // 1 / 1e-3f
  const Measurement m = paper_initial();
  const RefSample r{m.q_rad, m.dq_radps, Vec2{}};
  ASSERT_EQ(step(p, s, 0.0f, m, r).fault, Fault::kNone);
  EXPECT_EQ(s.dist_gain_next_per_s, s.dist_gain_per_s);
  // A residual of +-2 rad/s: 2000 rad/s^2, clamped with its sign.
  s.dq_next_radps = m.dq_radps + Vec2{2.0f, -2.0f};
  const Measurement base = predict(p, s, m);
  State s_off = s;
  s_off.dist_gain_next_per_s = 0.0f;
  ASSERT_EQ(step(p, s, 1e-3f, m, r).fault, Fault::kNone);
  EXPECT_EQ(s.dist_excess_radps2[0], s.dist_max_radps2);
  EXPECT_EQ(s.dist_excess_radps2[1], -s.dist_max_radps2);
  // The prediction moved by the clamped estimate d = -excess: h times it.
  EXPECT_NEAR(base.dq_radps[0] - predict(p, s_off, m).dq_radps[0], -1e-3 * s.dist_max_radps2, 1e-4);
  EXPECT_NEAR(base.dq_radps[1] - predict(p, s_off, m).dq_radps[1], 1e-3 * s.dist_max_radps2, 1e-4);
  // NaN in the State: bounded, not NaN.
  State bad = s;
  bad.dist_excess_radps2[0] = kNaN;
  const Measurement xb = predict(p, bad, m);
  EXPECT_TRUE(std::isfinite(xb.dq_radps[0]));
  EXPECT_LE(std::fabs(xb.dq_radps[0] - m.dq_radps[0]), 1e-3 * (s.dist_max_radps2 + 200.0));
  // A fault: the estimate holds, the next residual is not taken.
  const Vec2 held = s.dist_excess_radps2;
  Measurement nan_m = m;
  nan_m.q_rad[0] = kNaN;
  ASSERT_EQ(step(p, s, 2e-3f, nan_m, r).fault, Fault::kNonFiniteMeasurement);
  EXPECT_EQ(s.dist_gain_next_per_s, 0.0f);
  s.dq_next_radps = m.dq_radps + Vec2{0.5f, 0.5f};
  ASSERT_EQ(step(p, s, 3e-3f, m, r).fault, Fault::kNone);
  EXPECT_EQ(s.dist_excess_radps2[0], held[0]);
  EXPECT_EQ(s.dist_excess_radps2[1], held[1]);
}

// With disturbance_gain = 0 the compensated law is the one without the
// estimate, bit for bit, whatever the estimator's fields hold: the excess
// stays +0 (0 x residual + 0), and x - (+0) keeps every x, -0 included.
// The sweep of the compensated step over both delays and every phase, with
// the estimator's fields left at their arm() values and with a residual
// pending, gives the same bits. What fails: an estimate read when the gain
// is 0 (a residual that is not scaled by the gain).
TEST(LawTest, WithoutTheDisturbanceEstimateTheCompensatedCommandIsUnchanged) {
  const PaperReference ref;
  int n = 0;
  for (int32_t d = 1; d <= kMaxDelayPeriods; ++d) {
    Params p;
    p.delay_periods = d;
    p.period_s = 1e-3f;
    p.v = 19.5f;
    for (float t : {0.0f, 0.5f, 3.0f, 7.0f}) {
      for (float e : {0.0f, -0.0f, 0.01f, -0.02f}) {
        const RefSample r = ref.sample(t);
        const Measurement m = at(r, {e, -e}, {-0.0f, e});
        State a = armed(p, m);
        a.u_hist_Nm[0] = {-0.0f, 3.0f};
        a.u_hist_Nm[1] = {2.0f, -0.0f};
        State b = a;
        b.dq_next_radps = {1e3f, -1e3f};  // a pending residual, gain 0
        b.dist_gain_next_per_s = b.dist_gain_per_s;
        const Command ca = step(p, a, t, m, r);
        const Command cb = step(p, b, t, m, r);
        const auto bits = [](float x) {
          uint32_t u;
          std::memcpy(&u, &x, sizeof u);
          return u;
        };
        for (int i = 0; i < 2; ++i) {
          EXPECT_EQ(bits(ca.torque_Nm[i]), bits(cb.torque_Nm[i])) << d << " " << t;
          EXPECT_EQ(bits(ca.s[i]), bits(cb.s[i])) << d << " " << t;
          EXPECT_EQ(bits(ca.derror_radps[i]), bits(cb.derror_radps[i])) << d << " " << t;
          EXPECT_EQ(bits(ca.error_rad[i]), bits(cb.error_rad[i])) << d << " " << t;
        }
        EXPECT_EQ(ca.fault, cb.fault);
        ++n;
      }
    }
  }
  EXPECT_EQ(n, 32);
}

TEST(LawTest, PredictedStateBeyondTheLimitsIsItsOwnFault) {
  Params p;
  p.delay_periods = 2;
  p.period_s = 0.1f;
  State s = armed(p);
  const PaperReference ref;
  // Inside the limits as measured; 0.2 s at 99 rad/s is far beyond |q~| <= 10.
  const Measurement m{paper_initial().q_rad, {99.0f, 0.0f}};
  s.u_hist_Nm[0] = s.u_hist_Nm[1] = Vec2{};
  const Command c = step(p, s, 0.5f, m, ref.sample(0.5f));
  EXPECT_EQ(c.fault, Fault::kPredictedStateOutOfRange);
  EXPECT_EQ(c.phase, Phase::kTvsmcReaching);
  expect_zero_torque(c);
  EXPECT_STRNE(to_string(Fault::kPredictedStateOutOfRange), "unknown");
}

// The NTSMC phase's own layer: eps up to T, then linearly to n ntsmc_eps at
// tf (bumpless: the saturations agree across tf as with eps / n), ntsmc_eps
// after; the TVSMC layer is no longer tied to the NTSMC one.
TEST(LawTest, NtsmcLayerOfItsOwnKeepsTheTransferBumpless) {
  Params p;
  p.eps = 0.1f;
  p.ntsmc_eps = 2e-3f;
  p.ntsmc_layer = NtsmcLayer::kScaledByOneOverN;
  const State s = armed(p);
  const PaperReference ref;
  const auto eps_at = [&](float t) {
    const RefSample r = ref.sample(t);
    return step(p, s, t, at(r, {}, {}), r).eps;
  };
  EXPECT_EQ(eps_at(0.5f), 0.1f);
  EXPECT_NEAR(eps_at(p.T_s + 1e-3f), 0.1f, 1e-4f);
  EXPECT_NEAR(eps_at(3.0f), 0.5f * (0.1f + 3.0f * 2e-3f), 1e-6f);
  EXPECT_NEAR(eps_at(p.tf_s), 3.0f * 2e-3f, 1e-6f);
  EXPECT_EQ(eps_at(p.tf_s + 1e-3f), 2e-3f);
  // Saturation across tf, as in BumplessLayerMatchesSaturationAcrossTf.
  const Vec2 e{2e-4f, -1e-4f};
  const RefSample r0 = ref.sample(p.tf_s);
  const Command before = step(p, s, p.tf_s, at(r0, e, {}), r0);
  const float t1 = p.tf_s + 1e-6f;
  const RefSample r1 = ref.sample(t1);
  const Command after = step(p, s, t1, at(r1, e, {}), r1);
  ASSERT_EQ(after.phase, Phase::kNtsmc);
  // S1 = n (q~ - q~^2/2 + ...) against S2 = q~: a relative 1e-4 apart
  // at q~ = 2e-4, so the saturations agree to ~1e-5; 1e-3 as in the test
  // of eps / n. With the TVSMC layer ending at ntsmc_eps instead (the
  // paper's equal layers) they differ by 0.14.
  EXPECT_NEAR(before.sat_s[0], after.sat_s[0], 1e-3f);
  EXPECT_NEAR(before.sat_s[1], after.sat_s[1], 1e-3f);
}

}  // namespace
}  // namespace ftsmc::law
