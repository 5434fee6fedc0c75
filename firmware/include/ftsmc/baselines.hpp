// Baseline tracking laws to compare the paper's law against (docs/study.md),
// under the firmware's rules: float only, no heap, validated parameters with
// a numbered status, the same law::Measurement / RefSample in and
// law::Command out, and the same fault behaviour as law::step (any fault:
// zero torque and a law::Fault code; never a non-finite torque).
//
// All three use the same nominal model M0, C0, G0 as the paper's law and
// have no time schedule (no tf): they are pure functions of the measurement
// and the reference sample, so there is no arm() and no State.
//
//   CTC-PD  computed torque with PD on the nominal model:
//             u = M0 (qdd_d - kd dq~ - kp q~) + C0 dq + G0,
//             kp = wn^2, kd = 2 zeta wn. On the exact model in continuous
//             time the error obeys q~'' + 2 zeta wn q~' + wn^2 q~ = 0.
//   BL-SMC  conventional sliding mode with a linear surface and a boundary
//           layer:  s = dq~ + lambda q~,
//             u = M0 (qdd_d - lambda dq~ - k sat(s / phi)) + C0 dq + G0,
//             sat(x) = clamp(x, -1, 1). Outside the layer s decays at k
//             while k > ||M0^-1 d||; inside it the loop is linear with
//             gain k / phi.
//   NTSMC   the paper's (22)/(24) from t = 0 (no TVSMC phase):
//             S2 = q~ + K |dq~|^beta sgn(dq~),
//             u = M0 (qdd_d - sgn(dq~) |dq~|^(2-beta) / (K beta) - v sat(S2))
//                 + C0 dq + G0,  sat(S) = S / (|S| + eps).
//           Same formulas as law::step for t > tf (a unit test checks that
//           the two agree value for value).
//
// Element-wise throughout, as the paper's law (as the paper's proofs use it: docs/paper-reproduction.md, section 1). Default gains
// and how they were chosen: docs/study.md, section "Baselines and tuning".
#pragma once

#include <cstdint>

#include "ftsmc/law.hpp"

namespace ftsmc {
namespace baselines {

// Which controller a loop runs. Numbered, never renumbered (logged in the
// study's CSV as the name from to_string()).
enum class Kind : uint8_t {
  kFtsmc = 0,   // the paper's TVSMC + NTSMC (law::step)
  kCtcPd = 1,
  kBlSmc = 2,
  kNtsmc = 3,
};

const char* to_string(Kind k);  // "ftsmc", "ctc-pd", "bl-smc", "ntsmc"
// Parses the name; false (and `out` untouched) for an unknown name.
bool kind_from_string(const char* s, Kind& out);

// Guards shared by the baselines, with the paper's law's defaults and
// limits (law::Params): errors beyond max_abs_error_rad and speeds beyond
// max_abs_velocity_radps are faults, not commands.
struct Limits {
  float max_abs_error_rad = 10.0f;
  float max_abs_velocity_radps = 100.0f;
};

struct CtcPdParams {
  // Natural frequency and damping of the designed error dynamics:
  // critically damped, wn = 32 rad/s, the study's pick among 2-128 rad/s
  // (docs/study.md, section 1: the best share of converged runs over
  // +-50 % mass error with a 50 N m actuator). Lower wn leaves the gravity
  // mismatch as a steady error (~g/wn^2); higher saturates the actuator
  // and loses margin to delay (2 samples at 500 Hz: wn x 4 ms = 7.3 deg of phase).
  float wn_radps = 32.0f;
  float zeta = 1.0f;
  TwoLinkParams nominal = kPaperNominalModel;
  Limits limits;
};

struct BlSmcParams {
  // The study's picks (docs/study.md, section 1): lambda x phi over
  // {2, 4, 8, 16} x {0.05, 0.2, 0.8}, k = the designed v for +-50 % mass
  // error and |u_d| <= (0.6, 0.4) N m (ftsmc-study design, margin 1.2).
  float lambda_radps = 16.0f;  // surface slope: q~ decays as e^{-lambda t} on s = 0
  float k_radps2 = 38.5f;      // switching gain; like the paper's v, > ||M0^-1 d||
  float phi_radps = 0.2f;      // boundary layer of s [rad/s]
  TwoLinkParams nominal = kPaperNominalModel;
  Limits limits;
};

struct NtsmcParams {
  // beta as the paper's; K x eps picked by the study over
  // {0.03, 0.1, 0.3} x {0.003, 0.01, 0.03, 0.1} (the paper's K = 10 takes
  // ~13 s from its 2 rad initial error: on S2 = 0, |dq~| = (|q~|/K)^(1/beta));
  // v = the designed v, as BL-SMC's k.
  int32_t beta_p1 = 5;  // beta = p1/p2, both positive odd, p2 < p1 < 2 p2
  int32_t beta_p2 = 3;
  float K = 0.03f;
  float eps = 3e-3f;
  float v = 38.5f;
  TwoLinkParams nominal = kPaperNominalModel;
  Limits limits;
};

// Why a parameter set is rejected; validate() reports the first failed
// check in this order. Numbered, never renumbered.
enum class ParamStatus : uint8_t {
  kOk = 0,
  kNonFinite = 1,               // some float parameter is NaN or Inf
  kNominalModelInvalid = 2,     // masses, lengths > 0, g >= 0
  kErrorLimitInvalid = 3,       // 0 < max_abs_error_rad <= law::kMaxErrorLimit_rad
  kVelocityLimitInvalid = 4,    // max_abs_velocity_radps > 0
  kWnNotPositive = 5,           // CTC-PD: wn > 0
  kZetaNotPositive = 6,         // CTC-PD: zeta > 0
  kLambdaNotPositive = 7,       // BL-SMC: lambda > 0
  kKNotPositive = 8,            // BL-SMC: k > 0
  kPhiNotPositive = 9,          // BL-SMC: phi > 0
  kBetaP1NotPositiveOdd = 10,   // NTSMC: p1 positive odd
  kBetaP2NotPositiveOdd = 11,   // NTSMC: p2 positive odd
  kBetaNotBetweenOneAndTwo = 12,// NTSMC: p2 < p1 < 2 p2
  kNtsmcKNotPositive = 13,      // NTSMC: K > 0
  kEpsNotPositive = 14,         // NTSMC: eps > 0
  kVNotPositive = 15,           // NTSMC: v > 0
};

const char* to_string(ParamStatus s);

constexpr ParamStatus validate_common(const TwoLinkParams& nominal, const Limits& l) {
  if (!model_is_valid(nominal)) return ParamStatus::kNominalModelInvalid;
  if (!(l.max_abs_error_rad > 0.0f && l.max_abs_error_rad <= law::kMaxErrorLimit_rad)) {
    return ParamStatus::kErrorLimitInvalid;
  }
  if (!(l.max_abs_velocity_radps > 0.0f)) return ParamStatus::kVelocityLimitInvalid;
  return ParamStatus::kOk;
}

constexpr bool limits_finite(const Limits& l) {
  return is_finite(l.max_abs_error_rad) && is_finite(l.max_abs_velocity_radps);
}

constexpr ParamStatus validate(const CtcPdParams& p) {
  if (!is_finite(p.wn_radps) || !is_finite(p.zeta) || !model_is_finite(p.nominal) ||
      !limits_finite(p.limits)) {
    return ParamStatus::kNonFinite;
  }
  const ParamStatus c = validate_common(p.nominal, p.limits);
  if (c != ParamStatus::kOk) return c;
  if (!(p.wn_radps > 0.0f)) return ParamStatus::kWnNotPositive;
  if (!(p.zeta > 0.0f)) return ParamStatus::kZetaNotPositive;
  return ParamStatus::kOk;
}

constexpr ParamStatus validate(const BlSmcParams& p) {
  if (!is_finite(p.lambda_radps) || !is_finite(p.k_radps2) || !is_finite(p.phi_radps) ||
      !model_is_finite(p.nominal) || !limits_finite(p.limits)) {
    return ParamStatus::kNonFinite;
  }
  const ParamStatus c = validate_common(p.nominal, p.limits);
  if (c != ParamStatus::kOk) return c;
  if (!(p.lambda_radps > 0.0f)) return ParamStatus::kLambdaNotPositive;
  if (!(p.k_radps2 > 0.0f)) return ParamStatus::kKNotPositive;
  if (!(p.phi_radps > 0.0f)) return ParamStatus::kPhiNotPositive;
  return ParamStatus::kOk;
}

constexpr ParamStatus validate(const NtsmcParams& p) {
  if (!is_finite(p.K) || !is_finite(p.eps) || !is_finite(p.v) || !model_is_finite(p.nominal) ||
      !limits_finite(p.limits)) {
    return ParamStatus::kNonFinite;
  }
  const ParamStatus c = validate_common(p.nominal, p.limits);
  if (c != ParamStatus::kOk) return c;
  if (!law::is_positive_odd(p.beta_p1)) return ParamStatus::kBetaP1NotPositiveOdd;
  if (!law::is_positive_odd(p.beta_p2)) return ParamStatus::kBetaP2NotPositiveOdd;
  // As law::validate: in 64 bits, and beta must stay inside (1, 2) as a float.
  if (!(p.beta_p2 < p.beta_p1 && int64_t{p.beta_p1} < 2 * int64_t{p.beta_p2}) ||
      !(static_cast<float>(p.beta_p1) / static_cast<float>(p.beta_p2) < 2.0f) ||
      !(static_cast<float>(p.beta_p1) / static_cast<float>(p.beta_p2) > 1.0f)) {
    return ParamStatus::kBetaNotBetweenOneAndTwo;
  }
  if (!(p.K > 0.0f)) return ParamStatus::kNtsmcKNotPositive;
  if (!(p.eps > 0.0f)) return ParamStatus::kEpsNotPositive;
  if (!(p.v > 0.0f)) return ParamStatus::kVNotPositive;
  return ParamStatus::kOk;
}

constexpr CtcPdParams kDefaultCtcPd{};
constexpr BlSmcParams kDefaultBlSmc{};
constexpr NtsmcParams kDefaultNtsmc{};
static_assert(validate(kDefaultCtcPd) == ParamStatus::kOk, "default CTC-PD gains are valid");
static_assert(validate(kDefaultBlSmc) == ParamStatus::kOk, "default BL-SMC gains are valid");
static_assert(validate(kDefaultNtsmc) == ParamStatus::kOk, "default NTSMC gains are valid");

// One control step. The Command's diagnostics: s and sat_s are the sliding
// variable and its saturation (CTC-PD: s = dq~ + (kp/kd) q~, sat_s = 0),
// error_rad / derror_radps the tracking errors, eps the layer (BL-SMC: phi,
// NTSMC: eps, CTC-PD: 0), tau_s = 0, phase = law::Phase::kNtsmc (a steady
// tracking law: no time schedule) or kDisarmed on a fault. Any fault gives
// zero torque: kInvalidParams, kNonFiniteMeasurement, kNonFiniteReference,
// kVelocityOutOfRange, kErrorOutOfRange, kNonFiniteTorque (the codes of
// law::Fault).
law::Command step(const CtcPdParams& p, const law::Measurement& m, const RefSample& ref);
law::Command step(const BlSmcParams& p, const law::Measurement& m, const RefSample& ref);
law::Command step(const NtsmcParams& p, const law::Measurement& m, const RefSample& ref);

}  // namespace baselines
}  // namespace ftsmc
