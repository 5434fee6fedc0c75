// The baselines of the study (firmware/include/ftsmc/baselines.hpp): each
// converges on the nominal undisturbed plant; CTC-PD's error follows its
// linear design on the exact model; NTSMC alone is the paper's law's NTSMC
// phase; parameters are validated with numbered codes; any fault gives zero
// torque and a fault code, never a NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "closed_loop.hpp"
#include "ftsmc/baselines.hpp"
#include "rng.hpp"

namespace ftsmc {
namespace {

using baselines::Kind;

// The loop takes NTSMC's K, eps and v from the law's parameters (the shared
// flags); give it the baseline's defaults.
sim::Config with_kind(Kind k) {
  sim::Config c;
  c.controller = k;
  if (k == Kind::kNtsmc) {
    c.law.K = baselines::kDefaultNtsmc.K;
    c.law.eps = baselines::kDefaultNtsmc.eps;
    c.law.v = baselines::kDefaultNtsmc.v;
  }
  return c;
}

sim::Config exact_undisturbed(Kind k) {
  sim::Config c = with_kind(k);
  c.law.nominal = kPaperTrueModel;  // the controller's model is the plant
  c.plant.disturbance = false;
  return c;
}

double max_err_after(const sim::Config& c, double t0, law::Fault* fault = nullptr) {
  double m = 0.0;
  const sim::Summary s = sim::run(c, [&](const sim::Sample& x) {
    if (x.t_s < t0) return;
    for (int i = 0; i < 2; ++i) m = std::max(m, std::fabs(x.q_rad[i] - static_cast<double>(x.qd_rad[i])));
  });
  if (fault) *fault = s.first_fault;
  return m;
}

// From the paper's initial state (errors 2.15 and 1.81 rad) each baseline,
// with its default gains, must bring the error under 1e-3 rad by t = 4 s
// and keep it there. Why these bounds: CTC-PD (wn = 32, critically damped)
// has |e(t)| <= (|e0| + (|de0| + wn |e0|) t) e^{-wn t}, 1e-52 rad at 4 s;
// BL-SMC reaches s = 0 within |s0|/k ~ 1 s and then e decays as
// e^{-lambda (t - 1)} = e^{-48}; NTSMC alone (K = 0.03) reaches S2 = 0 and
// then |dq~| = (|q~|/K)^(1/beta), zero in about 0.4 s from 2 rad
// (K^(1/beta) |q~0|^(1 - 1/beta) / (1 - 1/beta)); with d = 0 its layer
// leaves no error. A baseline with a sign error or a wrong model term diverges,
// faults, or keeps a steady error (gravity mismatch: g/kp ~ 0.1 rad).
TEST(BaselinesTest, EachBaselineConvergesOnTheNominalUndisturbedPlant) {
  for (Kind k : {Kind::kCtcPd, Kind::kBlSmc, Kind::kNtsmc}) {
    sim::Config c = exact_undisturbed(k);
    law::Fault f = law::Fault::kNone;
    const double e = max_err_after(c, 4.0, &f);
    EXPECT_EQ(f, law::Fault::kNone) << baselines::to_string(k);
    EXPECT_LT(e, 1e-3) << baselines::to_string(k);
  }
}

// Without the model error the baselines' good convergence must not be an
// accident of the exact model: with the paper's mass error and u_d they
// still keep a bounded error (a loop that blows up faults here).
TEST(BaselinesTest, BaselinesStayBoundedWithThePapersMassError) {
  for (Kind k : {Kind::kCtcPd, Kind::kBlSmc, Kind::kNtsmc}) {
    const sim::Config c = with_kind(k);
    law::Fault f = law::Fault::kNone;
    const double e = max_err_after(c, 5.0, &f);
    EXPECT_EQ(f, law::Fault::kNone) << baselines::to_string(k);
    EXPECT_LT(e, 0.5) << baselines::to_string(k);
  }
}

// On the exact model in continuous time CTC-PD gives e'' + 2 zeta wn e' +
// wn^2 e = 0 per joint; the sampled loop must follow the analytic response
// up to the zero-order hold's error, which is first order in dt. So: at
// 10 kHz the largest deviation over 2 s is below 2e-3 of the initial error
// (the held torque lags by dt/2; measured 1.2e-3 at zeta = 0.5), and at
// 20 kHz it halves (ratio 1.6-2.4): what is left is the
// sampling, not the design. A wrong kd (zeta wn instead of 2 zeta wn) or kp
// changes the response by order one (> 0.1 rad) and does not shrink with dt.
double ctc_deviation(float zeta, double rate_hz, double& e0_max) {
  sim::Config c = exact_undisturbed(Kind::kCtcPd);
  c.rate_hz = rate_hz;
  c.duration_s = 2.0;
  c.plant.substeps = 2;  // RK4 at 25-50 us: its error is far below the ZOH's
  c.ctc.wn_radps = 8.0f;
  c.ctc.zeta = zeta;
  const double wn = 8.0, z = zeta;
  double e0[2] = {0, 0}, de0[2] = {0, 0};
  bool first = true;
  double worst = 0.0;
  e0_max = 0.0;
  sim::run(c, [&](const sim::Sample& x) {
    for (int i = 0; i < 2; ++i) {
      const double e = x.q_rad[i] - static_cast<double>(x.qd_rad[i]);
      const double de = x.dq_radps[i] - static_cast<double>(x.dqd_radps[i]);
      if (first) {
        e0[i] = e;
        de0[i] = de;
        e0_max = std::max(e0_max, std::fabs(e));
      }
      const double t = x.t_s;
      double ea;
      if (z == 1.0) {
        ea = (e0[i] + (de0[i] + wn * e0[i]) * t) * std::exp(-wn * t);
      } else {
        const double wd = wn * std::sqrt(1.0 - z * z);
        ea = std::exp(-z * wn * t) *
             (e0[i] * std::cos(wd * t) + (de0[i] + z * wn * e0[i]) / wd * std::sin(wd * t));
      }
      worst = std::max(worst, std::fabs(e - ea));
    }
    first = false;
  });
  return worst;
}

TEST(BaselinesTest, CtcPdErrorFollowsItsLinearSecondOrderDesign) {
  for (float zeta : {1.0f, 0.5f}) {
    double e0 = 0.0;
    const double d10 = ctc_deviation(zeta, 10000.0, e0);
    const double d20 = ctc_deviation(zeta, 20000.0, e0);
    EXPECT_LT(d10, 2e-3 * e0) << "zeta " << zeta;
    EXPECT_GT(d10 / d20, 1.6) << "zeta " << zeta;
    EXPECT_LT(d10 / d20, 2.4) << "zeta " << zeta;
  }
}

// The NTSMC baseline is the paper's law's NTSMC phase: for the same
// inputs, law::step after tf (paper layer: eps) and baselines::step give
// the same torque and S2, bit for bit.
TEST(BaselinesTest, NtsmcMatchesThePapersLawAfterTf) {
  law::Params p = law::kPaperParams;
  p.v = 19.5f;
  p.eps = 0.01f;
  p.K = 0.7f;
  baselines::NtsmcParams b;
  b.K = p.K;
  b.eps = p.eps;
  b.v = p.v;
  b.nominal = p.nominal;
  law::State st;
  const PaperReference ref;
  ASSERT_EQ(law::arm(p, st, {{1.2f, 0.8f}, {0.3f, -0.3f}}, ref.sample(0.0f)), law::Fault::kNone);
  sim::Rng rng(5);
  for (int k = 0; k < 2000; ++k) {
    const float t = 5.5f + static_cast<float>(k) * 1e-3f;
    const RefSample r = ref.sample(t);
    const float scale = k % 3 == 0 ? 1e-4f : 0.3f;
    law::Measurement m{{r.q_rad[0] + scale * static_cast<float>(rng.normal()),
                        r.q_rad[1] + scale * static_cast<float>(rng.normal())},
                       {r.dq_radps[0] + scale * static_cast<float>(rng.normal()),
                        k % 7 == 0 ? r.dq_radps[1] : r.dq_radps[1] + scale * static_cast<float>(rng.normal())}};
    const law::Command a = law::step(p, st, t, m, r);
    const law::Command c = baselines::step(b, m, r);
    ASSERT_EQ(a.phase, law::Phase::kNtsmc);
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(a.torque_Nm[i], c.torque_Nm[i]) << k;
      ASSERT_EQ(a.s[i], c.s[i]) << k;
    }
  }
}

TEST(BaselinesTest, ParamStatusNumbersAreStable) {
  using S = baselines::ParamStatus;
  EXPECT_EQ(static_cast<int>(S::kNonFinite), 1);
  EXPECT_EQ(static_cast<int>(S::kWnNotPositive), 5);
  EXPECT_EQ(static_cast<int>(S::kPhiNotPositive), 9);
  EXPECT_EQ(static_cast<int>(S::kVNotPositive), 15);
  EXPECT_EQ(static_cast<int>(Kind::kNtsmc), 3);
}

TEST(BaselinesTest, ValidationNamesEachViolatedCondition) {
  using S = baselines::ParamStatus;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto ctc = [](auto f) { baselines::CtcPdParams p; f(p); return baselines::validate(p); };
  auto bl = [](auto f) { baselines::BlSmcParams p; f(p); return baselines::validate(p); };
  auto nt = [](auto f) { baselines::NtsmcParams p; f(p); return baselines::validate(p); };
  EXPECT_EQ(ctc([&](auto& p) { p.wn_radps = nan; }), S::kNonFinite);
  EXPECT_EQ(ctc([](auto& p) { p.wn_radps = 0.0f; }), S::kWnNotPositive);
  EXPECT_EQ(ctc([](auto& p) { p.zeta = -1.0f; }), S::kZetaNotPositive);
  EXPECT_EQ(ctc([](auto& p) { p.nominal.m1_kg = 0.0f; }), S::kNominalModelInvalid);
  EXPECT_EQ(ctc([](auto& p) { p.limits.max_abs_error_rad = 21.0f; }), S::kErrorLimitInvalid);
  EXPECT_EQ(ctc([](auto& p) { p.limits.max_abs_velocity_radps = 0.0f; }), S::kVelocityLimitInvalid);
  EXPECT_EQ(bl([&](auto& p) { p.phi_radps = std::numeric_limits<float>::infinity(); }), S::kNonFinite);
  EXPECT_EQ(bl([](auto& p) { p.lambda_radps = 0.0f; }), S::kLambdaNotPositive);
  EXPECT_EQ(bl([](auto& p) { p.k_radps2 = 0.0f; }), S::kKNotPositive);
  EXPECT_EQ(bl([](auto& p) { p.phi_radps = 0.0f; }), S::kPhiNotPositive);
  EXPECT_EQ(nt([](auto& p) { p.beta_p1 = 4; }), S::kBetaP1NotPositiveOdd);
  EXPECT_EQ(nt([](auto& p) { p.beta_p2 = -3; }), S::kBetaP2NotPositiveOdd);
  EXPECT_EQ(nt([](auto& p) { p.beta_p1 = 7; }), S::kBetaNotBetweenOneAndTwo);
  EXPECT_EQ(nt([](auto& p) { p.K = 0.0f; }), S::kNtsmcKNotPositive);
  EXPECT_EQ(nt([](auto& p) { p.eps = 0.0f; }), S::kEpsNotPositive);
  EXPECT_EQ(nt([](auto& p) { p.v = -1.0f; }), S::kVNotPositive);
  EXPECT_EQ(nt([&](auto& p) { p.nominal.g_mps2 = nan; }), S::kNonFinite);
}

// Every fault path of every baseline: zero torque, the law's fault code.
template <class P>
void expect_faults(const P& good) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const PaperReference ref;
  const RefSample r = ref.sample(1.0f);
  const law::Measurement ok{{r.q_rad[0] + 0.1f, r.q_rad[1]}, {0.0f, 0.0f}};
  auto check = [&](const P& p, const law::Measurement& m, const RefSample& rr, law::Fault want) {
    const law::Command c = baselines::step(p, m, rr);
    EXPECT_EQ(c.fault, want);
    EXPECT_EQ(c.torque_Nm[0], 0.0f);
    EXPECT_EQ(c.torque_Nm[1], 0.0f);
    EXPECT_EQ(c.phase, law::Phase::kDisarmed);
  };
  const law::Command c = baselines::step(good, ok, r);
  ASSERT_EQ(c.fault, law::Fault::kNone);
  ASSERT_NE(c.torque_Nm[0], 0.0f);
  law::Measurement m = ok;
  m.q_rad[1] = nan;
  check(good, m, r, law::Fault::kNonFiniteMeasurement);
  m = ok;
  m.dq_radps[0] = inf;
  check(good, m, r, law::Fault::kNonFiniteMeasurement);
  RefSample rr = r;
  rr.ddq_radps2[1] = nan;
  check(good, ok, rr, law::Fault::kNonFiniteReference);
  m = ok;
  m.dq_radps[1] = 101.0f;
  check(good, m, r, law::Fault::kVelocityOutOfRange);
  m = ok;
  m.q_rad[0] = r.q_rad[0] + 10.5f;
  check(good, m, r, law::Fault::kErrorOutOfRange);
  m = ok;
  m.q_rad[0] = 3e38f;  // finite, far out of range
  check(good, m, r, law::Fault::kErrorOutOfRange);
  P bad = good;
  bad.nominal.m2_kg = -1.0f;
  check(bad, ok, r, law::Fault::kInvalidParams);
}

TEST(BaselinesTest, AnyFaultGivesZeroTorqueAndItsCode) {
  expect_faults(baselines::kDefaultCtcPd);
  expect_faults(baselines::kDefaultBlSmc);
  expect_faults(baselines::kDefaultNtsmc);
}

// Valid but absurd gains overflow the torque: the final guard must catch
// it (kNonFiniteTorque, zero torque), not pass an Inf to the drive.
TEST(BaselinesTest, OverflowingTorqueIsAFaultNotAnInf) {
  const PaperReference ref;
  const RefSample r = ref.sample(1.0f);
  const law::Measurement m{{r.q_rad[0] + 0.1f, r.q_rad[1]}, {0.5f, 0.0f}};
  baselines::CtcPdParams c;
  c.wn_radps = 1e20f;  // wn^2 = Inf in float
  baselines::BlSmcParams b;
  b.k_radps2 = 3e38f;
  b.lambda_radps = 3e38f;
  baselines::NtsmcParams n;
  n.v = 3e38f;
  for (const law::Command& x : {baselines::step(c, m, r), baselines::step(b, m, r), baselines::step(n, m, r)}) {
    EXPECT_EQ(x.fault, law::Fault::kNonFiniteTorque);
    EXPECT_EQ(x.torque_Nm[0], 0.0f);
    EXPECT_EQ(x.torque_Nm[1], 0.0f);
  }
}

TEST(BaselinesTest, KindNamesRoundTrip) {
  for (Kind k : {Kind::kFtsmc, Kind::kCtcPd, Kind::kBlSmc, Kind::kNtsmc}) {
    Kind out = Kind::kFtsmc;
    ASSERT_TRUE(baselines::kind_from_string(baselines::to_string(k), out));
    EXPECT_EQ(out, k);
  }
  Kind out = Kind::kBlSmc;
  EXPECT_FALSE(baselines::kind_from_string("pid", out));
  EXPECT_EQ(out, Kind::kBlSmc);
}

}  // namespace
}  // namespace ftsmc
