// The law step and its validation, with the nominal dynamics inlined into
// it. Over 300 lines on purpose: the step's cost budget (docs/mcu.md) is met
// by keeping its helpers in this one translation unit, where the compiler
// inlines them and shares the sines and cosines.
#include "ftsmc/law.hpp"

#include <cstring>
#include <limits>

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
    case ParamStatus::kDelayPeriodsInvalid: return "delay compensation must be 0, 1 or 2 periods";
    case ParamStatus::kPeriodInvalid: return "period must be finite in [0, 0.1] s, and > 0 with delay compensation";
    case ParamStatus::kNtsmcEpsInvalid: return "ntsmc_eps must be finite and >= 0 (0: from eps and ntsmc_layer)";
    case ParamStatus::kDisturbanceGainInvalid:
      return "disturbance_gain must be finite in [0, 1], and 0 without delay compensation";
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
    case Fault::kParamsChangedSinceArming: return "params_changed_since_arming";
    case Fault::kPredictedStateOutOfRange: return "predicted_state_out_of_range";
  }
  return "unknown";
}

namespace {

bool ref_is_finite(const RefSample& r) {
  return is_finite(r.q_rad) && is_finite(r.dq_radps) &&
         is_finite(r.ddq_radps2);
}

// Checks shared by arm() and step() (in step() only on its cold path, to
// name the fault); fills the errors on success.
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

// step()'s fault checks in their documented order: the first that fails,
// or kNone. Only reached when the fast test in step() fails.
__attribute__((always_inline)) inline Fault classify(const Params& p, const State& s, float t_s, const Measurement& m,
               const RefSample& ref) {
  if (!s.armed) return validate(p) != ParamStatus::kOk ? Fault::kInvalidParams : Fault::kNotArmed;
  if (!same_params(p, s.params)) {
    return validate(p) != ParamStatus::kOk ? Fault::kInvalidParams
                                           : Fault::kParamsChangedSinceArming;
  }
  if (!is_finite(t_s)) return Fault::kNonFiniteTime;
  if (t_s < 0.0f) return Fault::kTimeBeforeArming;
  Vec2 e, de;
  return check_inputs(p, m, ref, e, de);
}

// The Command of a fault: zero torque and diagnostics; the input faults
// report the phase of (a finite, non-negative) t.
Command fault_command(const Params& p, float t_s, Fault f) {
  Command c;
  c.fault = f;
  if (f == Fault::kNonFiniteMeasurement || f == Fault::kNonFiniteReference ||
      f == Fault::kErrorOutOfRange || f == Fault::kVelocityOutOfRange ||
      f == Fault::kPredictedStateOutOfRange) {
    c.phase = phase_at(p, t_s);
  }
  return c;
}

uint32_t bits_of(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

// 2 |x|, as bits: the bit pattern with the sign shifted out. For
// non-negative floats the IEEE order is the unsigned order of their bits,
// and NaN lies above +Inf, so for a positive finite limit
//   abs_bits(x) <= abs_bits(limit)  <=>  abs_f(x) <= limit
// for every x (false for NaN, as the float comparison): the same test in
// integer instructions (the M4F's float compare costs vcmp, vmrs and an IT
// block for the absolute value).
inline uint32_t abs_bits(float x) { return bits_of(x) << 1u; }
// abs_bits(FLT_MAX): abs_bits(x) <= kFiniteAbsBits <=> x finite.
constexpr uint32_t kFiniteAbsBits = 0xFEFFFFFEu;

// The bits in which a and b differ (0 when equal).
uint32_t diff(float a, float b) { return bits_of(a) ^ bits_of(b); }
uint32_t diff(int32_t a, int32_t b) { return static_cast<uint32_t>(a ^ b); }
// n (1 - e^{-q~}) element-wise; |q~| <= 20 so e^{-q~} <= 4.9e8 is finite.
Vec2 exp_term(float n, const Vec2& e) {
  return {n * (1.0f - exp_f(-e[0])), n * (1.0f - exp_f(-e[1]))};
}

Vec2 sat(const Vec2& s, float eps) {
  return {s[0] / (abs_f(s[0]) + eps), s[1] / (abs_f(s[1]) + eps)};
}

}  // namespace

NominalConstants nominal_constants(const TwoLinkParams& p) {
  // The products of model.cpp, in its order of operations.
  NominalConstants k;
  k.m22 = p.m2_kg * p.l2_m * p.l2_m;
  k.m2l1l2 = p.m2_kg * p.l1_m * p.l2_m;
  k.m11_0 = (p.m1_kg + p.m2_kg) * p.l1_m * p.l1_m + k.m22;
  k.m11_c2 = 2.0f * k.m2l1l2;
  k.g1 = (p.m1_kg + p.m2_kg) * p.l1_m;
  k.g2 = p.m2_kg * p.l2_m;
  k.g = p.g_mps2;
  return k;
}

namespace {

// model.hpp's inertia(), coriolis() * dq and gravity() from the constants,
// with sin_cos(theta) and sin_cos(phi) computed once each (model.cpp takes
// four sin_cos calls, the costliest part of the step on an M4F) and
// cos(theta + phi) = cos theta cos phi - sin theta sin phi.
__attribute__((always_inline)) inline DynamicsTerms dynamics_trig(const NominalConstants& k,
                                                               const SinCos& t1, const SinCos& t2,
                                                               const Vec2& dq) {
  const float m12 = k.m22 + k.m2l1l2 * t2.cos;
  const float h = k.m2l1l2 * t2.sin;
  const float c12 = t1.cos * t2.cos - t1.sin * t2.sin;
  const float g2 = k.g2 * c12 * k.g;
  return {Mat2{k.m11_0 + k.m11_c2 * t2.cos, m12, m12, k.m22},
          Vec2{-h * dq[1] * dq[0] + -h * (dq[0] + dq[1]) * dq[1], h * dq[0] * dq[0]},
          Vec2{k.g1 * t1.cos * k.g + g2, g2}};
}

__attribute__((always_inline)) inline DynamicsTerms dynamics(const NominalConstants& k, const Vec2& q,
                                                          const Vec2& dq) {
  return dynamics_trig(k, sin_cos(q[0]), sin_cos(q[1]), dq);
}

// nominal_torque() from the sines and cosines of theta and phi.
__attribute__((noinline)) Vec2 nominal_torque_trig(const NominalConstants& k, const SinCos& t1,
                                                   const SinCos& t2, const Vec2& dq, const Vec2& b) {
  const DynamicsTerms d = dynamics_trig(k, t1, t2, dq);
  return d.M * b + d.Cdq + d.G;
}

// (sin, cos) of x + d from those of x: sin d and cos d by their series to
// the fifth and fourth order (truncation d^7/5040 and d^6/720: below float
// rounding for |d| < 0.1 rad).
inline SinCos rotate(const SinCos& a, float d) {
  const float d2 = d * d;
  const float sd = d * (1.0f - d2 * (1.0f / 6.0f) * (1.0f - d2 * (1.0f / 20.0f)));
  const float cd = 1.0f - d2 * 0.5f * (1.0f - d2 * (1.0f / 12.0f));
  return {a.sin * cd + a.cos * sd, a.cos * cd - a.sin * sd};
}

// A state predicted in place: angles, velocities and the angles' sines and
// cosines.
struct Predicted {
  Vec2 q;
  Vec2 dq;
  SinCos t1;
  SinCos t2;
};

// predict()'s integration, in place on x, over periods = 1 or 2 periods of
// h with the torques u_Nm[0..periods-1] held one period each. Out of line,
// with x by one pointer: its DynamicsTerms live in this frame, not in
// step()'s, and the call passes no argument on the stack (the control
// cycle's stack budget, 512 B, includes step()'s frame).
//
// M0, C0 dq and G0 are evaluated once, at the measured state; the
// acceleration of period j is a_j = M0^-1 (u_j - C0 dq - G0), constant over
// that period, so (exact for piecewise constant accelerations)
//   dq += h (a_0 + ... + a_{D-1}),
//   q  += D h dq + h^2/2 sum_j (2 (D - j) - 1) a_j,
// one 2x2 solve per sum (M0^-1 is linear). For D = 1: q += h dq + h^2/2 a_0,
// dq += h a_0.
//
// The disturbance estimate enters as excess = -d (State::dist_excess_radps2)
// subtracted from every period's acceleration (sum_j (2 (D - j) - 1) = D^2,
// sum_j 1 = D): x - (+0) is x for every x, -0 included, so with the
// estimate off (excess = +0) the prediction keeps every bit. *dq_next
// receives the one-period prediction dq + h (a_0 + d) that the next
// sample's measurement is compared with.
__attribute__((always_inline)) inline void predict_in_place(const NominalConstants& k, const Vec2* u_Nm, int32_t periods,
                                                float h, Predicted& x, const Vec2& excess, Vec2& dq_next) {
  const DynamicsTerms d = dynamics_trig(k, x.t1, x.t2, x.dq);
  // b_w = sum_j (2 (D - j) - 1) b_j and b_s = sum_j b_j, b_j = u_j - C0 dq - G0.
  float bw0 = u_Nm[0][0] - d.Cdq[0] - d.G[0];
  float bw1 = u_Nm[0][1] - d.Cdq[1] - d.G[1];
  float bs0 = bw0;
  float bs1 = bw1;
  if (periods == 2) {
    const float c0 = u_Nm[1][0] - d.Cdq[0] - d.G[0];
    const float c1 = u_Nm[1][1] - d.Cdq[1] - d.G[1];
    bs0 = bw0 + c0;
    bs1 = bw1 + c1;
    bw0 = 3.0f * bw0 + c0;
    bw1 = 3.0f * bw1 + c1;
  }
  // M0 is symmetric positive definite: det > 0 for valid masses and lengths.
  const float inv_det = 1.0f / (d.M.a00 * d.M.a11 - d.M.a01 * d.M.a10);
  const float qw0_ = (d.M.a11 * bw0 - d.M.a01 * bw1) * inv_det;
  const float qw1_ = (d.M.a00 * bw1 - d.M.a10 * bw0) * inv_det;
  float qw0 = qw0_;
  float qw1 = qw1_;
  float qs0 = qw0_;
  float qs1 = qw1_;
  if (periods == 2) {
    qs0 = (d.M.a11 * bs0 - d.M.a01 * bs1) * inv_det;
    qs1 = (d.M.a00 * bs1 - d.M.a10 * bs0) * inv_det;
  }
  const float dd = static_cast<float>(periods);  // exact: 1 or 2
  qw0 -= dd * dd * excess[0];
  qw1 -= dd * dd * excess[1];
  qs0 -= dd * excess[0];
  qs1 -= dd * excess[1];
  // a_0 + d: for D = 2, qw - qs = 2 (a_0 + d); for D = 1 it is qs.
  const float a00 = periods == 2 ? 0.5f * (qw0 - qs0) : qs0;
  const float a01 = periods == 2 ? 0.5f * (qw1 - qs1) : qs1;
  dq_next[0] = x.dq[0] + h * a00;
  dq_next[1] = x.dq[1] + h * a01;
  const float dh = static_cast<float>(periods) * h;  // exact: h for D = 1, 2 h for D = 2
  const float half_h2 = 0.5f * h * h;
  const float dl0 = dh * x.dq[0] + half_h2 * qw0;
  const float dl1 = dh * x.dq[1] + half_h2 * qw1;
  x.q[0] += dl0;
  x.q[1] += dl1;
  x.dq[0] += h * qs0;
  x.dq[1] += h * qs1;
  x.t1 = rotate(x.t1, dl0);
  x.t2 = rotate(x.t2, dl1);
}

// |x| clamped to lim (positive, finite), the sign kept; NaN becomes +-lim.
// In bits (abs_bits()): no float compare on the step's path.
inline float clamp_abs(float x, float lim) {
  if (abs_bits(x) <= abs_bits(lim)) return x;
  const uint32_t b = (bits_of(x) & 0x80000000u) | bits_of(lim);
  float out;
  std::memcpy(&out, &b, sizeof out);
  return out;
}

// The disturbance estimate for this sample, as its excess -d: the stored
// one moved by disturbance_gain / h times the last one-period prediction's
// excess over the measurement (dist_gain_next_per_s: 0 when that step
// made no prediction the torque followed), clamped element-wise to
// +-dist_max. With disturbance_gain = 0 it stays +0: +0 + (+-0) = +0.
__attribute__((always_inline)) inline Vec2 updated_excess(const State& s, const Measurement& m) {
  return {clamp_abs(s.dist_excess_radps2[0] + s.dist_gain_next_per_s * (s.dq_next_radps[0] - m.dq_radps[0]),
                    s.dist_max_radps2),
          clamp_abs(s.dist_excess_radps2[1] + s.dist_gain_next_per_s * (s.dq_next_radps[1] - m.dq_radps[1]),
                    s.dist_max_radps2)};
}

// M0(q) b + C0(q, dq) dq + G0(q): the torque for the bracket b, with the
// same operations as dynamics() (and bit-identical to it). Kept out of line
// so that the DynamicsTerms temporaries live in this small frame, not in
// step()'s (the control cycle's stack budget, 512 B, includes step()).
}  // namespace

__attribute__((noinline)) Vec2 nominal_torque(const NominalConstants& k, const Vec2& q,
                                              const Vec2& dq, const Vec2& b) {
  const DynamicsTerms d = dynamics(k, q, dq);
  return d.M * b + d.Cdq + d.G;
}

Measurement predict(const Params& p, const State& s, const Measurement& m) {
  Measurement out = m;
  if (p.delay_periods <= 0) return out;
  Predicted x{m.q_rad, m.dq_radps, sin_cos(m.q_rad[0]), sin_cos(m.q_rad[1])};
  const int32_t d = p.delay_periods < kMaxDelayPeriods ? p.delay_periods : kMaxDelayPeriods;
  const Vec2 excess = updated_excess(s, m);
  Vec2 dq_next;
  predict_in_place(s.nominal, &s.u_hist_Nm[kMaxDelayPeriods - d], d, p.period_s, x, excess, dq_next);
  out.q_rad = x.q;
  out.dq_radps = x.dq;
  return out;
}

namespace {
// A 32-bit digest of every field's bits, for step()'s fast path: each
// field's word is rotated by its own amount and XORed in (h = ror(h, 5) ^ w,
// one eor with a shifted operand per field on the M4F, against two loads
// and two operations per field for the comparison with the latched copy).
// XOR of bijections of the fields: a change of any one field (any bit of
// it) changes the digest, so one changed parameter is always caught; two
// fields changed at once escape it only if their rotated changes cancel
// exactly. The fault itself is still named by same_params() (classify()).
__attribute__((always_inline)) inline uint32_t params_digest(const Params& p) {
  uint32_t h = 0u;
  const auto mix = [&h](uint32_t w) { h = ((h << 27u) | (h >> 5u)) ^ w; };
  mix(bits_of(p.n));
  mix(bits_of(p.T_s));
  mix(bits_of(p.tf_s));
  mix(static_cast<uint32_t>(p.beta_p1));
  mix(static_cast<uint32_t>(p.beta_p2));
  mix(bits_of(p.K));
  mix(bits_of(p.eps));
  mix(bits_of(p.v));
  mix(static_cast<uint32_t>(p.ntsmc_layer));
  mix(bits_of(p.layer_dt_s));
  mix(bits_of(p.ntsmc_eps));
  mix(static_cast<uint32_t>(p.delay_periods));
  mix(bits_of(p.period_s));
  mix(bits_of(p.disturbance_gain));
  mix(bits_of(p.nominal.m1_kg));
  mix(bits_of(p.nominal.m2_kg));
  mix(bits_of(p.nominal.l1_m));
  mix(bits_of(p.nominal.l2_m));
  mix(bits_of(p.nominal.g_mps2));
  mix(bits_of(p.tau_min_s));
  mix(bits_of(p.max_abs_error_rad));
  mix(bits_of(p.max_abs_velocity_radps));
  return h;
}
}  // namespace

uint32_t params_digest_of(const Params& p) { return params_digest(p); }

bool same_params(const Params& a, const Params& b) {
  const uint32_t d =
      diff(a.n, b.n) | diff(a.T_s, b.T_s) | diff(a.tf_s, b.tf_s) | diff(a.beta_p1, b.beta_p1) |
      diff(a.beta_p2, b.beta_p2) | diff(a.K, b.K) | diff(a.eps, b.eps) | diff(a.v, b.v) |
      (static_cast<uint32_t>(a.ntsmc_layer) ^ static_cast<uint32_t>(b.ntsmc_layer)) |
      diff(a.layer_dt_s, b.layer_dt_s) | diff(a.nominal.m1_kg, b.nominal.m1_kg) |
      diff(a.nominal.m2_kg, b.nominal.m2_kg) | diff(a.nominal.l1_m, b.nominal.l1_m) |
      diff(a.nominal.l2_m, b.nominal.l2_m) | diff(a.nominal.g_mps2, b.nominal.g_mps2) |
      diff(a.tau_min_s, b.tau_min_s) | diff(a.max_abs_error_rad, b.max_abs_error_rad) |
      diff(a.max_abs_velocity_radps, b.max_abs_velocity_radps) | diff(a.ntsmc_eps, b.ntsmc_eps) |
      diff(a.delay_periods, b.delay_periods) | diff(a.period_s, b.period_s) |
      diff(a.disturbance_gain, b.disturbance_gain);
  return d == 0u;
}

DynamicsTerms nominal_terms(const State& s, const Vec2& q_rad, const Vec2& dq_radps) {
  return dynamics(s.nominal, q_rad, dq_radps);
}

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
  s.params = p;
  s.params_digest = params_digest(p);
  s.nominal = nominal_constants(p.nominal);
  s.beta = static_cast<float>(p.beta_p1) / static_cast<float>(p.beta_p2);
  s.inv_k_beta = 1.0f / (p.K * s.beta);
  s.ntsmc_eps = p.ntsmc_layer == NtsmcLayer::kScaledByOneOverN ? p.eps / p.n : p.eps;
  if (p.ntsmc_eps > 0.0f) {
    s.ntsmc_eps = p.ntsmc_eps;
    s.tvsmc_eps_moves = true;
    s.tvsmc_eps_tf = p.ntsmc_layer == NtsmcLayer::kScaledByOneOverN ? p.n * p.ntsmc_eps : p.ntsmc_eps;
    s.tvsmc_eps_slope = (p.eps - s.tvsmc_eps_tf) / (p.tf_s - p.T_s);
  }
  // 2 - beta = (2 p2 - p1) / p2 exactly; p2 - (p1 - p2) does not overflow
  // (p2 < p1 < 2 p2, validated) and is a positive odd integer below p2.
  s.two_minus_beta = make_ratio_exponent(p.beta_p2 - (p.beta_p1 - p.beta_p2), p.beta_p2);
  // ||M0^-1|| <= trace_max / det_min over the elbow angle (kDisturbanceTorque_Nm):
  // det = (m11_0 - m22) m22 - m2l1l2^2 cos^2 phi, trace = m11_0 + m22 + m11_c2 cos phi.
  const NominalConstants& k = s.nominal;
  const float det_min = (k.m11_0 - k.m22) * k.m22 - k.m2l1l2 * k.m2l1l2;
  const float trace_max = k.m11_0 + k.m22 + k.m11_c2;
  s.dist_max_radps2 = kDisturbanceTorque_Nm * trace_max / det_min;
  // disturbance_gain > 0 only with a delay, so period_s > 0 (validated).
  s.dist_gain_per_s = p.disturbance_gain > 0.0f ? p.disturbance_gain / p.period_s : 0.0f;
  s.armed = true;
  return Fault::kNone;
}

namespace {
// Both step() overloads: inlined into each, so the recording one is not a
// wrapper frame around the other (the control cycle calls it; its stack
// budget, 512 B, includes step()'s frame and its deepest callee).
// rec: the State& overload's State (the same object as s), where the
// disturbance estimate and the one-period prediction are recorded;
// nullptr for the const overload, which computes the same Command.
__attribute__((always_inline)) inline Command step_body(const Params& p, const State& s, float t_s_measured,
                                                        const Measurement& m, const RefSample& ref_measured,
                                                        State* rec) {
  Vec2 e = m.q_rad - ref_measured.q_rad;
  Vec2 de = m.dq_radps - ref_measured.dq_radps;
  // Every fault condition of classify() in one pass, on the external inputs
  // only (the parameters were validated by arm(); same_params() ties p to
  // them). |dq| <= v_max implies dq finite; |q - q_d| <= e_max implies q
  // and q_d finite; dq finite and dq - dq_d finite imply dq_d finite. When
  // it fails, classify() names the first failed check, as before.
  // The limits are positive and finite (validated): the range tests compare
  // bits (abs_bits()), with the float comparisons' truth values.
  // 0 <= t <= FLT_MAX: the bits of +0 .. FLT_MAX, or -0.
  const uint32_t t_bits = bits_of(t_s_measured);
  const bool ok = s.armed && params_digest(p) == s.params_digest && (t_bits <= 0x7F7FFFFFu || t_bits == 0x80000000u) &&
                  abs_bits(m.dq_radps[0]) <= abs_bits(p.max_abs_velocity_radps) &&
                  abs_bits(m.dq_radps[1]) <= abs_bits(p.max_abs_velocity_radps) &&
                  abs_bits(e[0]) <= abs_bits(p.max_abs_error_rad) &&
                  abs_bits(e[1]) <= abs_bits(p.max_abs_error_rad) && abs_bits(de[0]) <= kFiniteAbsBits &&
                  abs_bits(de[1]) <= kFiniteAbsBits && abs_bits(ref_measured.ddq_radps2[0]) <= kFiniteAbsBits &&
                  abs_bits(ref_measured.ddq_radps2[1]) <= kFiniteAbsBits;
  if (!ok) {
    const Fault f = classify(p, s, t_s_measured, m, ref_measured);
    if (f != Fault::kNone) return fault_command(p, t_s_measured, f);
  }
  // The state, reference and time the torque is computed for: the measured
  // ones, or with delay compensation those at t + delay (predict()).
  Predicted x{m.q_rad, m.dq_radps, sin_cos(m.q_rad[0]), sin_cos(m.q_rad[1])};
  float t_s = t_s_measured;
  const Vec2& ddq_d = ref_measured.ddq_radps2;  // the same at t + h (ahead())
  if (p.delay_periods > 0) {
    const Vec2 excess = updated_excess(s, m);
    Vec2 dq_next;
    predict_in_place(s.nominal, &s.u_hist_Nm[kMaxDelayPeriods - p.delay_periods], p.delay_periods,
                     p.period_s, x, excess, dq_next);
    if (rec != nullptr) {
      rec->dist_excess_radps2 = excess;
      rec->dq_next_radps = dq_next;
    }
    const float h = static_cast<float>(p.delay_periods) * p.period_s;
    t_s = t_s_measured + h;
    for (int i = 0; i < 2; ++i) {
      // ahead(): q_d + h dq_d + h^2/2 qdd_d, dq_d + h qdd_d (no RefSample
      // copy in this frame: the control cycle's stack budget includes it).
      e[i] = x.q[i] - (ref_measured.q_rad[i] + h * ref_measured.dq_radps[i] + 0.5f * h * h * ddq_d[i]);
      de[i] = x.dq[i] - (ref_measured.dq_radps[i] + h * ddq_d[i]);
    }
    // The tests are false for NaN: test the good case.
    if (!(abs_bits(e[0]) <= abs_bits(p.max_abs_error_rad) && abs_bits(e[1]) <= abs_bits(p.max_abs_error_rad) &&
          abs_bits(x.dq[0]) <= abs_bits(p.max_abs_velocity_radps) &&
          abs_bits(x.dq[1]) <= abs_bits(p.max_abs_velocity_radps) && abs_bits(de[0]) <= kFiniteAbsBits &&
          abs_bits(de[1]) <= kFiniteAbsBits)) {
      return fault_command(p, t_s_measured, Fault::kPredictedStateOutOfRange);
    }
  }
  const Phase phase = phase_at(p, t_s);
  Vec2 sv;     // the active sliding variable
  Vec2 accel;  // the bracket multiplied by M0, before the switching term
  float tau_s = 0.0f;
  float eps;
  if (phase != Phase::kNtsmc) {
    // (31) S1 = (tf - t) dq~ + n (1 - e^{-q~}) + alpha(t).
    // (32) M0/(tf - t) E, E = dq~ + (tf - t) qdd_d - n dq~ e^{-q~} - alpha',
    // written as M0 [qdd_d + (dq~ (1 - n e^{-q~}) - alpha') / tau] so that the
    // guard tau = max(tf - t, tau_min) touches only the singular part (the
    // reference acceleration is not scaled by it). The qdd~_d printed in (32)
    // is the reference acceleration qdd_d: only that reading makes S1' = 0
    // on the ideal sliding motion.
    const float tf_minus_t = p.tf_s - t_s;
    tau_s = tf_minus_t > p.tau_min_s ? tf_minus_t : p.tau_min_s;
    const float inv_tau = 1.0f / tau_s;
    const Vec2 a = alpha(p, s, t_s);
    const Vec2 ad = alpha_dot(p, s, t_s);
    for (int i = 0; i < 2; ++i) {
      // |q~| <= max_abs_error_rad <= 20, so e^{-q~} <= 4.9e8: finite.
      const float exp_neg = exp_f(-e[i]);
      sv[i] = de[i] * tf_minus_t + p.n * (1.0f - exp_neg) + a[i];
      accel[i] = ddq_d[i] + (de[i] * (1.0f - p.n * exp_neg) - ad[i]) * inv_tau;
    }
    // The TVSMC layer: eps, or with its own NTSMC layer moving from eps at
    // T to the matching layer at tf; never below the sampling-aware floor.
    const float base = s.tvsmc_eps_moves && phase == Phase::kTvsmc
                           ? s.tvsmc_eps_tf + s.tvsmc_eps_slope * tf_minus_t
                           : p.eps;
    const float sampled = p.layer_dt_s * tf_minus_t * p.v;
    eps = sampled > base ? sampled : base;
  } else {
    // (22) S2 = q~ + K |dq~|^beta sgn(dq~); (24) F = qdd_d - dq~/(K beta |dq~|^(beta-1)),
    // written as sgn(dq~) |dq~|^(2-beta) / (K beta), finite at dq~ = 0
    // (1 < beta < 2, so 2 - beta > 0).
    for (int i = 0; i < 2; ++i) {
      const float a = abs_f(de[i]);
      const float sg = sign_f(de[i]);
      // One power for both: a^beta * a^(2-beta) = a^2, so a^beta =
      // a^2 / a^(2-beta) for a > 0; a^(2-beta) with the exact rational
      // exponent (2 p2 - p1)/p2 (pow_ratio, ftsmc/fastmath.hpp).
      // a^2 underflows to 0 below 1e-19 rad/s, where K a^beta < 1e-30 anyway.
      const float a_2mb = a > 0.0f ? pow_ratio(a, s.two_minus_beta) : 0.0f;
      const float a_b = a > 0.0f ? (a * a) / a_2mb : 0.0f;
      sv[i] = e[i] + p.K * a_b * sg;
      accel[i] = ddq_d[i] - sg * a_2mb * s.inv_k_beta;
    }
    eps = s.ntsmc_eps;
  }
  const Vec2 sat_s = sat(sv, eps);
  // M0 (accel - v sat(S)) + C0 dq + G0.
  const Vec2 torque = nominal_torque_trig(s.nominal, x.t1, x.t2, x.dq, accel - sat_s * p.v);
  // Built in the caller's slot (a prvalue: no copy, no memset of a
  // default-constructed Command).
  // 0 x is +-0 for a finite x and NaN for +-Inf and NaN, and a NaN stays NaN
  // through the sum: one comparison for "torque and S finite" (IEEE
  // semantics: no -ffast-math, as is_finite()).
  const float zero_if_finite = torque[0] * 0.0f + torque[1] * 0.0f + sv[0] * 0.0f + sv[1] * 0.0f;
  if (!(zero_if_finite == 0.0f)) {
    return Command{Vec2{}, Vec2{}, Vec2{}, e, de, tau_s, eps, phase, Fault::kNonFiniteTorque};
  }
  return Command{torque, sv, sat_s, e, de, tau_s, eps, phase, Fault::kNone};
}

}  // namespace

Command step(const Params& p, const State& s, float t_s, const Measurement& m, const RefSample& ref) {
  return step_body(p, s, t_s, m, ref, nullptr);
}

Command step(const Params& p, State& s, float t_s, const Measurement& m, const RefSample& ref) {
  Command c = step_body(p, s, t_s, m, ref, &s);
  s.u_hist_Nm[0] = s.u_hist_Nm[1];
  s.u_hist_Nm[1] = c.torque_Nm;
  // The next sample is compared with this step's prediction only if the
  // torque it assumed is the one sent: after a fault (zero torque, or no
  // prediction at all) the estimate holds for one step.
  s.dist_gain_next_per_s = c.fault == Fault::kNone ? s.dist_gain_per_s : 0.0f;
  return c;
}

}  // namespace law
}  // namespace ftsmc
