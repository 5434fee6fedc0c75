// Randomized inputs, including NaN, Inf, denormals and huge values, never
// produce a non-finite torque, and the torque is zero exactly when a fault
// is reported. 2 million steps with a fixed seed (reproducible).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "ftsmc/law.hpp"

namespace ftsmc::law {
namespace {

class Source {
 public:
  explicit Source(uint32_t seed) : rng_(seed) {}

  // A float that is, by turns, ordinary, near the law's limits, special, or
  // an arbitrary bit pattern.
  float any() {
    switch (pick_(rng_)) {
      case 0: return std::uniform_real_distribution<float>(-3.0f, 3.0f)(rng_);
      case 1: return std::uniform_real_distribution<float>(-25.0f, 25.0f)(rng_);
      case 2: return std::uniform_real_distribution<float>(-200.0f, 200.0f)(rng_);
      case 3: return std::numeric_limits<float>::quiet_NaN();
      case 4: return (rng_() & 1) ? std::numeric_limits<float>::infinity()
                                  : -std::numeric_limits<float>::infinity();
      case 5: return (rng_() & 1) ? std::numeric_limits<float>::denorm_min() : -0.0f;
      case 6: return (rng_() & 1) ? 3.4e38f : -3.4e38f;
      default: {
        const uint32_t bits = rng_();
        float f;
        std::memcpy(&f, &bits, sizeof f);
        return f;
      }
    }
  }
  // Mostly ordinary values, sometimes anything.
  float mostly(float lo, float hi) {
    if (pick_(rng_) < 6) return std::uniform_real_distribution<float>(lo, hi)(rng_);
    return any();
  }

 private:
  std::mt19937 rng_;
  std::uniform_int_distribution<int> pick_{0, 7};
};

// The fault step() must report: the first failed check in law.hpp's
// documented order, written out here independently of law.cpp (whose fast
// path tests all conditions at once and classifies only on failure).
Fault expected_fault(const Params& p, const Params& armed_with, const State& s, float t,
                     const Measurement& m, const RefSample& r) {
  if (validate(p) != ParamStatus::kOk) return Fault::kInvalidParams;
  if (!s.armed) return Fault::kNotArmed;
  if (!same_params(p, armed_with)) return Fault::kParamsChangedSinceArming;
  if (!std::isfinite(t)) return Fault::kNonFiniteTime;
  if (t < 0.0f) return Fault::kTimeBeforeArming;
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(m.q_rad[i]) || !std::isfinite(m.dq_radps[i])) {
      return Fault::kNonFiniteMeasurement;
    }
  }
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(r.q_rad[i]) || !std::isfinite(r.dq_radps[i]) ||
        !std::isfinite(r.ddq_radps2[i])) {
      return Fault::kNonFiniteReference;
    }
  }
  for (int i = 0; i < 2; ++i) {
    if (std::fabs(m.dq_radps[i]) > p.max_abs_velocity_radps) return Fault::kVelocityOutOfRange;
  }
  for (int i = 0; i < 2; ++i) {
    const float e = m.q_rad[i] - r.q_rad[i];
    const float de = m.dq_radps[i] - r.dq_radps[i];
    if (!(std::fabs(e) <= p.max_abs_error_rad) || !std::isfinite(de)) {
      return Fault::kErrorOutOfRange;
    }
  }
  return Fault::kNone;
}

TEST(LawRobustnessTest, NoInputEverGivesANonFiniteTorque) {
  Source src(20261214);
  Params p;
  p.v = 19.5f;
  State armed_state;
  ASSERT_EQ(arm(p, armed_state, {{1.22f, 0.87f}, {0.35f, -0.35f}}, PaperReference().sample(0.0f)),
            Fault::kNone);
  uint64_t faults = 0, ok = 0;
  for (int k = 0; k < 2000000; ++k) {
    const float t = src.mostly(0.0f, 12.0f);
    const Measurement m{{src.mostly(-3.0f, 3.0f), src.mostly(-3.0f, 3.0f)},
                        {src.mostly(-5.0f, 5.0f), src.mostly(-5.0f, 5.0f)}};
    RefSample r = PaperReference().sample(is_finite(t) ? t : 0.0f);
    if (k % 7 == 0) r.ddq_radps2[k % 2] = src.any();
    if (k % 11 == 0) r.q_rad[k % 2] = src.any();
    // Now and then a Params other than the armed one: valid (v changed) or
    // not (n <= 2).
    Params q = p;
    if (k % 13 == 0) q.v = 19.0f;
    if (k % 17 == 0) q.n = 2.0f;
    const Command c = step(q, armed_state, t, m, r);
    ASSERT_TRUE(is_finite(c.torque_Nm)) << "k = " << k;
    // The reported fault is the first failed check (kNonFiniteTorque only
    // when every input check passed).
    const Fault want = expected_fault(q, p, armed_state, t, m, r);
    if (want == Fault::kNone) {
      ASSERT_TRUE(c.fault == Fault::kNone || c.fault == Fault::kNonFiniteTorque)
          << "k = " << k << ": " << to_string(c.fault);
    } else {
      ASSERT_EQ(c.fault, want) << "k = " << k << ": " << to_string(c.fault) << " instead of "
                               << to_string(want);
    }
    ASSERT_TRUE(is_finite(c.s)) << "k = " << k;
    if (c.fault != Fault::kNone) {
      ASSERT_EQ(c.torque_Nm[0], 0.0f);
      ASSERT_EQ(c.torque_Nm[1], 0.0f);
      ++faults;
    } else {
      ++ok;
    }
    // Arming on garbage either works or leaves the state disarmed.
    if (k % 1000 == 0) {
      State s2;
      const Fault f = arm(p, s2, m, r);
      ASSERT_EQ(s2.armed, f == Fault::kNone);
      if (s2.armed) {
        ASSERT_TRUE(is_finite(s2.A) && is_finite(s2.B) && is_finite(s2.D));
      }
    }
  }
  // Both outcomes were exercised in bulk.
  EXPECT_GT(faults, 100000u);
  EXPECT_GT(ok, 100000u);
}

TEST(LawRobustnessTest, RandomParameterSetsAreEitherRejectedOrGiveFiniteTorque) {
  Source src(7);
  const PaperReference ref;
  int valid = 0;
  for (int k = 0; k < 200000; ++k) {
    Params p;
    p.n = src.mostly(2.0f, 6.0f);
    p.T_s = src.mostly(0.1f, 3.0f);
    p.tf_s = src.mostly(2.0f, 8.0f);
    p.K = src.mostly(0.1f, 20.0f);
    p.eps = src.mostly(1e-4f, 0.1f);
    p.v = src.mostly(0.1f, 50.0f);
    p.tau_min_s = src.mostly(1e-3f, 0.1f);
    p.layer_dt_s = src.mostly(0.0f, 0.01f);
    p.nominal.m1_kg = src.mostly(0.1f, 2.0f);
    p.beta_p1 = static_cast<int32_t>(src.mostly(1.0f, 9.0f));
    p.beta_p2 = (k % 3 == 0) ? 5 : 3;
    State s;
    const Fault f = arm(p, s, {{1.2f, 0.9f}, {0.3f, -0.3f}}, ref.sample(0.0f));
    if (validate(p) != ParamStatus::kOk) {
      ASSERT_EQ(f, Fault::kInvalidParams);
      continue;
    }
    ++valid;
    ASSERT_EQ(f, Fault::kNone);
    for (float t : {0.0f, 0.5f * p.T_s, p.T_s, 0.5f * (p.T_s + p.tf_s), p.tf_s - 1e-4f, p.tf_s,
                    p.tf_s + 1e-3f, p.tf_s + 3.0f}) {
      const RefSample r = ref.sample(t);
      const Command c = step(p, s, t, {r.q_rad + Vec2{0.01f, -0.02f}, r.dq_radps + Vec2{0.1f, 0.0f}}, r);
      ASSERT_TRUE(is_finite(c.torque_Nm));
      ASSERT_TRUE(c.fault == Fault::kNone || c.fault == Fault::kNonFiniteTorque)
          << to_string(c.fault) << " at t = " << t << ", n = " << p.n << ", T = " << p.T_s
          << ", tf = " << p.tf_s;
    }
  }
  EXPECT_GT(valid, 1000);
}

}  // namespace
}  // namespace ftsmc::law
