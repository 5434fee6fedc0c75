#include "ftsmc/law.hpp"

#include <cmath>

namespace ftsmc {
namespace law {

const char* to_string(ParamStatus s) {
  switch (s) {
    case ParamStatus::kOk: return "ok";
    case ParamStatus::kNonFinite: return "a parameter is not finite";
    case ParamStatus::kNNotAboveOne: return "n must be > 1 (Theorem 1)";
    case ParamStatus::kNNotAboveTwo: return "n must be > 2 (Remark 4, Theorem 7: non-singular, continuous torque)";
    case ParamStatus::kTNotPositive: return "T must be > 0";
    case ParamStatus::kTNotBeforeTf: return "T must be < tf";
    case ParamStatus::kBetaP1NotPositiveOdd: return "beta p1 must be a positive odd integer";
    case ParamStatus::kBetaP2NotPositiveOdd: return "beta p2 must be a positive odd integer";
    case ParamStatus::kBetaNotBetweenOneAndTwo: return "beta = p1/p2 must satisfy p2 < p1 < 2 p2";
    case ParamStatus::kKNotPositive: return "K must be > 0";
    case ParamStatus::kEpsNotPositive: return "eps must be > 0";
    case ParamStatus::kVNotPositive: return "v must be > 0";
    case ParamStatus::kNominalModelInvalid: return "nominal model needs masses and lengths > 0 and g >= 0";
    case ParamStatus::kTauMinInvalid: return "tau_min must satisfy 0 < tau_min < tf - T";
    case ParamStatus::kErrorLimitInvalid: return "max_abs_error_rad must be in (0, 20]";
    case ParamStatus::kVelocityLimitInvalid: return "max_abs_velocity_radps must be > 0";
    case ParamStatus::kLayerDtInvalid: return "layer_dt must satisfy 0 <= layer_dt <= 1 s";
    case ParamStatus::kNtsmcLayerInvalid: return "ntsmc_layer must be 'paper' or 'bumpless'";
    case ParamStatus::kTfTooLarge: return "tf must be <= 1000 s (float time resolution)";
  }
  return "unknown";
}

const char* to_string(Phase p) {
  switch (p) {
    case Phase::kDisarmed: return "disarmed";
    case Phase::kTvsmcReaching: return "tvsmc_reaching";
    case Phase::kTvsmc: return "tvsmc";
    case Phase::kNtsmc: return "ntsmc";
  }
  return "unknown";
}

const char* to_string(Fault f) {
  switch (f) {
    case Fault::kNone: return "none";
    case Fault::kInvalidParams: return "invalid_params";
    case Fault::kNotArmed: return "not_armed";
    case Fault::kNonFiniteTime: return "non_finite_time";
    case Fault::kTimeBeforeArming: return "time_before_arming";
    case Fault::kNonFiniteMeasurement: return "non_finite_measurement";
    case Fault::kNonFiniteReference: return "non_finite_reference";
    case Fault::kErrorOutOfRange: return "error_out_of_range";
    case Fault::kVelocityOutOfRange: return "velocity_out_of_range";
    case Fault::kNonFiniteTorque: return "non_finite_torque";
  }
  return "unknown";
}

namespace {

bool ref_is_finite(const RefSample& r) {
  return is_finite(r.q_rad) && is_finite(r.dq_radps) &&
         is_finite(r.ddq_radps2);
}

// Checks shared by arm() and step(); fills the errors on success.
Fault check_inputs(const Params& p, const Measurement& m, const RefSample& ref, Vec2& e,
                   Vec2& de) {
  if (!is_finite(m.q_rad) || !is_finite(m.dq_radps)) {
    return Fault::kNonFiniteMeasurement;
  }
  if (!ref_is_finite(ref)) return Fault::kNonFiniteReference;
  if (max_abs(m.dq_radps) > p.max_abs_velocity_radps) return Fault::kVelocityOutOfRange;
  e = m.q_rad - ref.q_rad;
  de = m.dq_radps - ref.dq_radps;
  // A finite q minus a finite q_d can still overflow to Inf; the comparison
  // below is false for Inf, so test the good case.
  if (!(max_abs(e) <= p.max_abs_error_rad) || !is_finite(de)) {
    return Fault::kErrorOutOfRange;
  }
  return Fault::kNone;
}

// n (1 - e^{-q~}) element-wise; |q~| <= 20 so e^{-q~} <= 4.9e8 is finite.
Vec2 exp_term(float n, const Vec2& e) {
  return {n * (1.0f - std::exp(-e[0])), n * (1.0f - std::exp(-e[1]))};
}

Vec2 sat(const Vec2& s, float eps) {
  return {s[0] / (abs_f(s[0]) + eps), s[1] / (abs_f(s[1]) + eps)};
}

}  // namespace

Vec2 alpha(const Params& p, const State& s, float t_s) {
  if (t_s > p.T_s) return {};
  return hadamard(s.A, Vec2{t_s * t_s, t_s * t_s}) + s.B * t_s + s.D;
}

Vec2 alpha_dot(const Params& p, const State& s, float t_s) {
  if (t_s > p.T_s) return {};
  return s.A * (2.0f * t_s) + s.B;
}

Phase phase_at(const Params& p, float t_s) {
  if (t_s <= p.T_s) return Phase::kTvsmcReaching;
  if (t_s <= p.tf_s) return Phase::kTvsmc;
  return Phase::kNtsmc;
}

Fault arm(const Params& p, State& s, const Measurement& m, const RefSample& ref0) {
  s = State{};
  if (validate(p) != ParamStatus::kOk) return Fault::kInvalidParams;
  Vec2 e, de;
  const Fault f = check_inputs(p, m, ref0, e, de);
  if (f != Fault::kNone) return f;
  // sigma(0) = tf dq~(0) + n (1 - e^{-q~(0)})  (6) at t = 0.
  const Vec2 sigma0 = de * p.tf_s + exp_term(p.n, e);
  const float inv_T2 = 1.0f / (p.T_s * p.T_s);
  s.D = -sigma0;
  s.A = s.D * inv_T2;
  s.B = s.A * (-2.0f * p.T_s);
  s.armed = true;
  return Fault::kNone;
}

Command step(const Params& p, const State& s, float t_s, const Measurement& m,
             const RefSample& ref) {
  // One Command, returned from every path: the compiler builds it in the
  // caller's slot (NRVO), which keeps this frame small (the stack budget in
  // toolchain/budgets.txt is 256 B for the whole step).
  Command c;
  if (validate(p) != ParamStatus::kOk) {
    c.fault = Fault::kInvalidParams;
    return c;
  }
  if (!s.armed) {
    c.fault = Fault::kNotArmed;
    return c;
  }
  if (!is_finite(t_s)) {
    c.fault = Fault::kNonFiniteTime;
    return c;
  }
  if (t_s < 0.0f) {
    c.fault = Fault::kTimeBeforeArming;
    return c;
  }
  c.phase = phase_at(p, t_s);
  c.fault = check_inputs(p, m, ref, c.error_rad, c.derror_radps);
  if (c.fault != Fault::kNone) {
    c.error_rad = {};
    c.derror_radps = {};
    return c;
  }
  const Vec2& e = c.error_rad;
  const Vec2& de = c.derror_radps;

  Vec2 accel;  // the bracket multiplied by M0, before the switching term
  if (c.phase != Phase::kNtsmc) {
    // (31) S1 = (tf - t) dq~ + n (1 - e^{-q~}) + alpha(t).
    // (32) M0/(tf - t) E, E = dq~ + (tf - t) qdd_d - n dq~ e^{-q~} - alpha',
    // written as M0 [qdd_d + (dq~ (1 - n e^{-q~}) - alpha') / tau] so that the
    // guard tau = max(tf - t, tau_min) touches only the singular part (the
    // reference acceleration is not scaled by it). paper-notes 3: the
    // printed qdd~_d is the reference acceleration qdd_d.
    const float tf_minus_t = p.tf_s - t_s;
    c.tau_s = tf_minus_t > p.tau_min_s ? tf_minus_t : p.tau_min_s;
    const float inv_tau = 1.0f / c.tau_s;
    const Vec2 a = alpha(p, s, t_s);
    const Vec2 ad = alpha_dot(p, s, t_s);
    for (int i = 0; i < 2; ++i) {
      // |q~| <= max_abs_error_rad <= 20, so e^{-q~} <= 4.9e8: finite.
      const float exp_neg = std::exp(-e[i]);
      c.s[i] = de[i] * tf_minus_t + p.n * (1.0f - exp_neg) + a[i];
      accel[i] = ref.ddq_radps2[i] + (de[i] * (1.0f - p.n * exp_neg) - ad[i]) * inv_tau;
    }
    const float sampled = p.layer_dt_s * tf_minus_t * p.v;
    c.eps = sampled > p.eps ? sampled : p.eps;
  } else {
    // (22) S2 = q~ + K |dq~|^beta sgn(dq~); (24) F = qdd_d - dq~/(K beta |dq~|^(beta-1)),
    // written as sgn(dq~) |dq~|^(2-beta) / (K beta), finite at dq~ = 0
    // (paper-notes 11).
    const float beta = static_cast<float>(p.beta_p1) / static_cast<float>(p.beta_p2);
    // 2 - beta = (2 p2 - p1) / p2 in one rounding: 2.0f - 1.6666666f is
    // 0.33333337, 4e-8 off 1/3, and an exponent error d costs d |ln a| of
    // relative accuracy (9e-7 at a = 1e-10). |2 p2 - p1| < p2: no overflow.
    const float two_minus_beta =
        static_cast<float>(2 * p.beta_p2 - p.beta_p1) / static_cast<float>(p.beta_p2);
    const float inv_k_beta = 1.0f / (p.K * beta);
    for (int i = 0; i < 2; ++i) {
      const float a = abs_f(de[i]);
      const float sg = sign_f(de[i]);
      // One powf for both powers: a^beta * a^(2-beta) = a^2, so
      // a^beta = a^2 / a^(2-beta) for a > 0. powf is ~470 of the ~2100
      // instructions of an NTSMC step on Cortex-M4F (toolchain/bench-insns.sh).
      // a^2 underflows to 0 below 1e-19 rad/s, where K a^beta < 1e-30 anyway.
      const float a_2mb = a > 0.0f ? std::pow(a, two_minus_beta) : 0.0f;
      const float a_b = a > 0.0f ? (a * a) / a_2mb : 0.0f;
      c.s[i] = e[i] + p.K * a_b * sg;
      accel[i] = ref.ddq_radps2[i] - sg * a_2mb * inv_k_beta;
    }
    c.eps = p.ntsmc_layer == NtsmcLayer::kScaledByOneOverN ? p.eps / p.n : p.eps;
  }
  c.sat_s = sat(c.s, c.eps);
  // M0 (accel - v sat(S)) + C0 dq + G0, the terms one at a time rather than
  // through terms(): one DynamicsTerms less on the deepest stack path.
  c.torque_Nm = inertia(p.nominal, m.q_rad) * (accel - c.sat_s * p.v) +
                coriolis(p.nominal, m.q_rad, m.dq_radps) * m.dq_radps + gravity(p.nominal, m.q_rad);
  if (!is_finite(c.torque_Nm) || !is_finite(c.s)) {
    c.fault = Fault::kNonFiniteTorque;
    c.torque_Nm = {};
    c.s = {};
    c.sat_s = {};
  }
  return c;
}

}  // namespace law
}  // namespace ftsmc
