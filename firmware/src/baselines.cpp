#include "ftsmc/baselines.hpp"

#include "ftsmc/fastmath.hpp"

#include <cmath>
#include <cstring>

namespace ftsmc {
namespace baselines {

const char* to_string(Kind k) {
  switch (k) {
    case Kind::kFtsmc: return "ftsmc";
    case Kind::kCtcPd: return "ctc-pd";
    case Kind::kBlSmc: return "bl-smc";
    case Kind::kNtsmc: return "ntsmc";
  }
  return "unknown";
}

bool kind_from_string(const char* s, Kind& out) {
  if (s == nullptr) return false;
  const Kind all[] = {Kind::kFtsmc, Kind::kCtcPd, Kind::kBlSmc, Kind::kNtsmc};
  for (const Kind k : all) {
    if (std::strcmp(s, to_string(k)) == 0) {
      out = k;
      return true;
    }
  }
  return false;
}

const char* to_string(ParamStatus s) {
  switch (s) {
    case ParamStatus::kOk: return "ok";
    case ParamStatus::kNonFinite: return "a parameter is not finite";
    case ParamStatus::kNominalModelInvalid: return "nominal model needs masses and lengths > 0 and g >= 0";
    case ParamStatus::kErrorLimitInvalid: return "max_abs_error_rad must be in (0, 20]";
    case ParamStatus::kVelocityLimitInvalid: return "max_abs_velocity_radps must be > 0";
    case ParamStatus::kWnNotPositive: return "CTC-PD wn must be > 0";
    case ParamStatus::kZetaNotPositive: return "CTC-PD zeta must be > 0";
    case ParamStatus::kLambdaNotPositive: return "BL-SMC lambda must be > 0";
    case ParamStatus::kKNotPositive: return "BL-SMC k must be > 0";
    case ParamStatus::kPhiNotPositive: return "BL-SMC phi must be > 0";
    case ParamStatus::kBetaP1NotPositiveOdd: return "NTSMC beta p1 must be a positive odd integer";
    case ParamStatus::kBetaP2NotPositiveOdd: return "NTSMC beta p2 must be a positive odd integer";
    case ParamStatus::kBetaNotBetweenOneAndTwo: return "NTSMC beta = p1/p2 must satisfy p2 < p1 < 2 p2";
    case ParamStatus::kNtsmcKNotPositive: return "NTSMC K must be > 0";
    case ParamStatus::kEpsNotPositive: return "NTSMC eps must be > 0";
    case ParamStatus::kVNotPositive: return "NTSMC v must be > 0";
  }
  return "unknown";
}

namespace {

// The input checks of law::step, in the same order and with the same codes.
law::Fault check_inputs(const Limits& l, const law::Measurement& m, const RefSample& ref, Vec2& e,
                        Vec2& de) {
  if (!is_finite(m.q_rad) || !is_finite(m.dq_radps)) return law::Fault::kNonFiniteMeasurement;
  if (!is_finite(ref.q_rad) || !is_finite(ref.dq_radps) || !is_finite(ref.ddq_radps2)) {
    return law::Fault::kNonFiniteReference;
  }
  if (max_abs(m.dq_radps) > l.max_abs_velocity_radps) return law::Fault::kVelocityOutOfRange;
  e = m.q_rad - ref.q_rad;
  de = m.dq_radps - ref.dq_radps;
  // Inf - Inf cannot occur (inputs finite) but a difference can overflow:
  // test the good case so that Inf and NaN both fail.
  if (!(max_abs(e) <= l.max_abs_error_rad) || !is_finite(de)) return law::Fault::kErrorOutOfRange;
  return law::Fault::kNone;
}

// Starts a Command: checks the inputs; on a fault the Command is the
// zero-torque fault answer and the caller returns it.
law::Command begin(bool params_ok, const Limits& l, const law::Measurement& m,
                   const RefSample& ref) {
  law::Command c;
  if (!params_ok) {
    c.fault = law::Fault::kInvalidParams;
    return c;
  }
  c.fault = check_inputs(l, m, ref, c.error_rad, c.derror_radps);
  if (c.fault != law::Fault::kNone) {
    c.error_rad = {};
    c.derror_radps = {};
    return c;
  }
  c.phase = law::Phase::kNtsmc;
  return c;
}

// u = M0 accel + C0 dq + G0, with the final non-finite guard of law::step.
void finish(law::Command& c, const TwoLinkParams& nominal, const law::Measurement& m,
            const Vec2& accel) {
  // The law's nominal-model torque (law.hpp): the same M0, C0, G0 bits as ftsmc.
  c.torque_Nm = law::nominal_torque(law::nominal_constants(nominal), m.q_rad, m.dq_radps, accel);
  if (!is_finite(c.torque_Nm) || !is_finite(c.s) || !is_finite(c.sat_s)) {
    c.fault = law::Fault::kNonFiniteTorque;
    c.phase = law::Phase::kDisarmed;
    c.torque_Nm = {};
    c.s = {};
    c.sat_s = {};
  }
}

float clamp_unit(float x) { return x > 1.0f ? 1.0f : (x < -1.0f ? -1.0f : x); }

}  // namespace

law::Command step(const CtcPdParams& p, const law::Measurement& m, const RefSample& ref) {
  law::Command c = begin(validate(p) == ParamStatus::kOk, p.limits, m, ref);
  if (c.fault != law::Fault::kNone) return c;
  const float kp = p.wn_radps * p.wn_radps;
  const float kd = 2.0f * p.zeta * p.wn_radps;
  Vec2 accel;
  for (int i = 0; i < 2; ++i) {
    accel[i] = ref.ddq_radps2[i] - kd * c.derror_radps[i] - kp * c.error_rad[i];
    // A sliding-variable-like diagnostic: dq~ + (kp/kd) q~ (0 on the
    // first-order part of the designed response).
    c.s[i] = c.derror_radps[i] + (kp / kd) * c.error_rad[i];
  }
  finish(c, p.nominal, m, accel);
  return c;
}

law::Command step(const BlSmcParams& p, const law::Measurement& m, const RefSample& ref) {
  law::Command c = begin(validate(p) == ParamStatus::kOk, p.limits, m, ref);
  if (c.fault != law::Fault::kNone) return c;
  c.eps = p.phi_radps;
  const float inv_phi = 1.0f / p.phi_radps;
  Vec2 accel;
  for (int i = 0; i < 2; ++i) {
    c.s[i] = c.derror_radps[i] + p.lambda_radps * c.error_rad[i];
    c.sat_s[i] = clamp_unit(c.s[i] * inv_phi);
    accel[i] = ref.ddq_radps2[i] - p.lambda_radps * c.derror_radps[i] - p.k_radps2 * c.sat_s[i];
  }
  finish(c, p.nominal, m, accel);
  return c;
}

law::Command step(const NtsmcParams& p, const law::Measurement& m, const RefSample& ref) {
  law::Command c = begin(validate(p) == ParamStatus::kOk, p.limits, m, ref);
  if (c.fault != law::Fault::kNone) return c;
  c.eps = p.eps;
  // The arithmetic of law::step's NTSMC branch, operation for operation, so
  // that the two agree bit for bit (BaselinesTest.NtsmcMatchesThePaperLawAfterTf).
  const float beta = static_cast<float>(p.beta_p1) / static_cast<float>(p.beta_p2);
  // 2 - beta = (2 p2 - p1) / p2 as the law's exact rational exponent.
  const RatioExponent two_minus_beta = make_ratio_exponent(p.beta_p2 - (p.beta_p1 - p.beta_p2), p.beta_p2);
  const float inv_k_beta = 1.0f / (p.K * beta);
  Vec2 accel;
  for (int i = 0; i < 2; ++i) {
    const float a = abs_f(c.derror_radps[i]);
    const float sg = sign_f(c.derror_radps[i]);
    const float a_2mb = a > 0.0f ? pow_ratio(a, two_minus_beta) : 0.0f;
    const float a_b = a > 0.0f ? (a * a) / a_2mb : 0.0f;
    c.s[i] = c.error_rad[i] + p.K * a_b * sg;
    accel[i] = ref.ddq_radps2[i] - sg * a_2mb * inv_k_beta;
  }
  c.sat_s = {c.s[0] / (abs_f(c.s[0]) + p.eps), c.s[1] / (abs_f(c.s[1]) + p.eps)};
  finish(c, p.nominal, m, accel - c.sat_s * p.v);
  return c;
}

}  // namespace baselines
}  // namespace ftsmc
