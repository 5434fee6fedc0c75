// The finite-time sliding mode law of the paper, (31)/(32):
//   0 <= t <= tf  TVSMC:  S1 = (tf - t) dq~ + n (1 - e^{-q~}) + alpha(t)
//                         u  = M0/(tf - t) E + C0 dq + G0 - v M0 sat(S1)
//   t > tf        NTSMC:  S2 = q~ + K |dq~|^beta sgn(dq~)
//                         u  = M0 F + C0 dq + G0 - v M0 sat(S2)
// with sat(S) = S / (|S| + eps), all vector operations element-wise.
//
// Configuration (Params), state latched at arming (State) and the step are
// separate; step() is a pure function of its arguments. One header over
// 300 lines on purpose: every Params field, its ParamStatus and the
// diagnostics of the Command are documented where a caller reads them.
#pragma once

#include <cstdint>

#include "ftsmc/fastmath.hpp"
#include "ftsmc/math.hpp"
#include "ftsmc/model.hpp"
#include "ftsmc/reference.hpp"

namespace ftsmc {
namespace law {

// Boundary layer of the NTSMC phase. At t = tf, S1 = n (1 - e^{-q~}) ~ n q~
// while S2 = q~ + K|dq~|^beta sgn(dq~) ~ q~: with the same eps in both
// phases sat(S) jumps by a factor of up to n at the switch, and the torque
// with it (3.8 N m in the paper's scenario at v = 20; docs/paper-reproduction.md).
// Scaling the NTSMC layer by 1/n makes sat_eps(S1) and sat_{eps/n}(S2)
// agree to first order at tf: the transfer is bumpless.
enum class NtsmcLayer : uint8_t {
  kSameAsTvsmc = 0,   // the paper: eps in both phases
  kScaledByOneOverN = 1,  // eps / n after tf
};

struct Params {
  float n = 3.0f;      // TVSMC exponent; n > 2 for a torque that is continuous at tf
  float T_s = 1.0f;    // alpha(t) switching time, 0 < T < tf
  float tf_s = 5.0f;   // time at which the error reaches zero
  int32_t beta_p1 = 5; // beta = p1/p2, p1 and p2 positive odd, p2 < p1 < 2 p2
  int32_t beta_p2 = 3;
  float K = 10.0f;     // NTSMC surface gain
  float eps = 1e-3f;   // boundary layer thickness of sat()
  float v = 5.0f;      // switching gain; must exceed ||M0^-1 d||max
  NtsmcLayer ntsmc_layer = NtsmcLayer::kSameAsTvsmc;
  // Sampling-aware boundary layer for the TVSMC phase. Inside the layer the
  // sliding variable obeys dS1/dt = -(tf - t) (v/eps) S1 + ..., so a loop
  // sampled every dt steps S1 by the factor 1 - dt (tf - t) v / eps: above
  // 1 it overshoots and the torque chatters (docs/paper-reproduction.md,
  // section 4, measures it). With layer_dt_s = dt > 0 the TVSMC layer is
  // eps(t) = max(eps, layer_dt_s (tf - t) v), which keeps that factor <= 1
  // and shrinks to eps at tf, so the accuracy at tf is the paper's.
  // 0 = the paper's fixed layer. 0 <= layer_dt_s <= 1 s.
  float layer_dt_s = 0.0f;
  // The NTSMC phase's own boundary layer, so that the accuracy after tf is
  // not tied to the TVSMC layer that robustness before tf needs. 0 = derived
  // from eps by ntsmc_layer (eps or eps / n, as above). > 0: the NTSMC layer
  // is ntsmc_eps, and the TVSMC layer moves linearly over (T, tf] from eps
  // (at T) to the value that keeps the transfer at tf what ntsmc_layer says:
  // n ntsmc_eps for kScaledByOneOverN (bumpless: sat(S1) and sat(S2) agree
  // to first order at tf), ntsmc_eps for kSameAsTvsmc. The sampling-aware
  // floor layer_dt_s (tf - t) v applies on top, and vanishes at tf.
  // 0 <= ntsmc_eps, finite.
  float ntsmc_eps = 0.0f;
  // Delay compensation. On a bus the torque computed from the feedback
  // sampled at period k acts from period k + delay_periods on, and the
  // torques commanded in between act meanwhile: the law knows them (State
  // keeps them). With delay_periods = D > 0 the law predicts the state at
  // t + D period_s from the measured state, those D torques and the
  // nominal model, extrapolates the reference to the same instant, and
  // computes its surfaces, its phase and its torque there (predict()).
  // 0 = no prediction: the law as printed. delay_periods in {0, 1, 2};
  // period_s finite in [0, 0.1] s, and > 0 when delay_periods > 0 (the
  // loop's period: ftsmc-sim and the control task set it from the rate).
  int32_t delay_periods = 0;
  float period_s = 0.0f;
  // Disturbance estimate of the delay compensation: the acceleration the
  // nominal model misses, observed in the last period. The State& step()
  // keeps its one-period prediction of dq for the next sample; one period
  // later dq_measured - dq_predicted = h (w - d), h = period_s, w the
  // acceleration M0 missed over that period and d the estimate the
  // prediction already held. The estimate moves by
  //   d += disturbance_gain (dq_measured - dq_predicted) / h,
  // i.e. d is w low-pass filtered with the pole 1 - disturbance_gain per
  // period (1: the last period's w itself), and predict() adds d to the
  // acceleration of every predicted period. Why a filter: the residual is
  // divided by h, so the wire's velocity resolution and the sensor noise
  // reach d multiplied by 1/h (1000 at 1 kHz); a gain below 1 averages
  // them over about 1/disturbance_gain periods, at the price of lagging a
  // changing w by as many. d is clamped element-wise to State::dist_max_radps2
  // (arm() derives it; see kDisturbanceTorque_Nm) and reset to zero by
  // arm(). 0 = no estimate: the prediction rests on M0 alone.
  // disturbance_gain finite in [0, 1], and 0 without delay compensation.
  float disturbance_gain = 0.0f;
  TwoLinkParams nominal = kPaperNominalModel;

  // Guard for the 1/(tf - t) term (docs/paper-reproduction.md, section 1): the singular part of the
  // TVSMC law divides by max(tf - t, tau_min_s). In exact arithmetic on the
  // surface that part vanishes like (tf - t)^(n-2); a sampled controller
  // inside a boundary layer is never exactly on the surface and the plain
  // gain grows without bound. 10 ms = 10 samples at 1 kHz keeps the
  // velocity-error gain (n - 1)/tau well inside the sampled loop's stability
  // limit (about 2/dt). Must satisfy 0 < tau_min_s < tf - T.
  float tau_min_s = 0.01f;

  // Input plausibility (docs/paper-reproduction.md, section 1): e^{-q~} overflows float for
  // q~ < -88 rad and the torque is useless long before. Larger errors are a
  // fault, not a command. 0 < max_abs_error_rad <= kMaxErrorLimit_rad.
  float max_abs_error_rad = 10.0f;
  // Largest plausible joint speed; faster feedback is a fault.
  float max_abs_velocity_radps = 100.0f;
};

// The law's time is a float: at 1000 s one ulp is 61 us (6 % of a 1 kHz
// sample); at 1e4 s it would be a whole sample. tf beyond this is rejected.
constexpr float kMaxTf_s = 1000.0f;

// e^{20} = 4.9e8: products with it stay far from float overflow (3.4e38).
constexpr float kMaxErrorLimit_rad = 20.0f;

// Delay compensation: at most two periods of delay, periods of at most
// 0.1 s (10 Hz; predict() explains why its integration is only meant for
// short periods).
constexpr int32_t kMaxDelayPeriods = 2;
constexpr float kMaxPeriod_s = 0.1f;

// The clamp of the disturbance estimate. With the true masses within
// [0.5, 1.5] x the nominal ones, M >= M0 / 2 (M is linear in the masses,
// each mass's term positive semi-definite), so M^-1 - M0^-1 lies between
// -M0^-1 / 3 and M0^-1 and the acceleration the model misses for a bracket
// b = u - C dq - G is at most ||M0^-1|| |b|. arm() bounds ||M0^-1|| by
// trace_max / det_min of M0 over the elbow angle and multiplies it by this
// torque: |b| up to the drive's 50 N m limit. For the paper's nominal model
// that is 2.24 / 0.096 x 50 = 1167 rad/s^2; an estimate beyond it is no
// mass error of that range, and is not let through.
constexpr float kDisturbanceTorque_Nm = 50.0f;

// Why a parameter set is rejected, one code per condition of the paper (and
// of the guards above). validate() reports the first failed check in this
// order. The numbers are part of the interface (logged, sent over the bus):
// never renumber.
enum class ParamStatus : uint8_t {
  kOk = 0,
  kNonFinite = 1,              // some float parameter is NaN or Inf
  kNNotAboveOne = 2,           // Theorem 1 needs n > 1
  kNNotAboveTwo = 3,           // Remark 4 / Theorem 7 need n > 2 (non-singular, continuous u)
  kTNotPositive = 4,           // 0 < T
  kTNotBeforeTf = 5,           // T < tf
  kBetaP1NotPositiveOdd = 6,   // p1 positive odd integer
  kBetaP2NotPositiveOdd = 7,   // p2 positive odd integer
  kBetaNotBetweenOneAndTwo = 8,// p2 < p1 < 2 p2, i.e. 1 < beta < 2
  kKNotPositive = 9,           // K > 0
  kEpsNotPositive = 10,        // eps > 0
  kVNotPositive = 11,          // v > 0
  kNominalModelInvalid = 12,   // masses, lengths > 0, g >= 0
  kTauMinInvalid = 13,         // 0 < tau_min < tf - T
  kErrorLimitInvalid = 14,     // 0 < max_abs_error_rad <= kMaxErrorLimit_rad
  kVelocityLimitInvalid = 15,  // max_abs_velocity_radps > 0
  kLayerDtInvalid = 16,        // 0 <= layer_dt_s <= 1
  kNtsmcLayerInvalid = 17,     // ntsmc_layer is not a known NtsmcLayer
  kTfTooLarge = 18,            // tf <= kMaxTf_s (float time resolution)
  kDelayPeriodsInvalid = 19,   // delay_periods not in {0, 1, 2}
  kPeriodInvalid = 20,         // period_s not finite, outside [0, kMaxPeriod_s], or 0 with a delay
  kNtsmcEpsInvalid = 21,       // ntsmc_eps not finite or negative
  kDisturbanceGainInvalid = 22,  // disturbance_gain not finite, outside [0, 1], or > 0 with delay_periods = 0
};

const char* to_string(ParamStatus s);

// The largest finite float (validate() is constexpr: no <limits> call needed).
constexpr float kFloatMaxForValidate = 3.40282347e38f;

constexpr bool is_positive_odd(int32_t x) { return x > 0 && (x % 2) == 1; }

__attribute__((noinline)) constexpr ParamStatus validate(const Params& p) {
  if (!is_finite(p.n) || !is_finite(p.T_s) || !is_finite(p.tf_s) || !is_finite(p.K) ||
      !is_finite(p.eps) || !is_finite(p.v) || !is_finite(p.tau_min_s) ||
      !is_finite(p.max_abs_error_rad) || !is_finite(p.max_abs_velocity_radps) ||
      !is_finite(p.layer_dt_s) || !model_is_finite(p.nominal)) {
    return ParamStatus::kNonFinite;
  }
  if (!(p.n > 1.0f)) return ParamStatus::kNNotAboveOne;
  if (!(p.n > 2.0f)) return ParamStatus::kNNotAboveTwo;
  if (!(p.T_s > 0.0f)) return ParamStatus::kTNotPositive;
  if (!(p.T_s < p.tf_s)) return ParamStatus::kTNotBeforeTf;
  if (!(p.tf_s <= kMaxTf_s)) return ParamStatus::kTfTooLarge;
  if (!is_positive_odd(p.beta_p1)) return ParamStatus::kBetaP1NotPositiveOdd;
  if (!is_positive_odd(p.beta_p2)) return ParamStatus::kBetaP2NotPositiveOdd;
  // p2 < p1 < 2 p2, computed in 64 bits so that no int32 input overflows.
  // The law uses beta as a float: it must stay inside (1, 2) after
  // rounding too (5/3 does; 2147483647/1073741825 rounds to 2.0f).
  if (!(p.beta_p2 < p.beta_p1 && int64_t{p.beta_p1} < 2 * int64_t{p.beta_p2}) ||
      !(static_cast<float>(p.beta_p1) / static_cast<float>(p.beta_p2) < 2.0f) ||
      !(static_cast<float>(p.beta_p1) / static_cast<float>(p.beta_p2) > 1.0f)) {
    return ParamStatus::kBetaNotBetweenOneAndTwo;
  }
  if (!(p.K > 0.0f)) return ParamStatus::kKNotPositive;
  if (!(p.eps > 0.0f)) return ParamStatus::kEpsNotPositive;
  if (!(p.v > 0.0f)) return ParamStatus::kVNotPositive;
  if (!model_is_valid(p.nominal)) return ParamStatus::kNominalModelInvalid;
  if (!(p.tau_min_s > 0.0f && p.tau_min_s < p.tf_s - p.T_s)) return ParamStatus::kTauMinInvalid;
  if (!(p.max_abs_error_rad > 0.0f && p.max_abs_error_rad <= kMaxErrorLimit_rad)) {
    return ParamStatus::kErrorLimitInvalid;
  }
  if (!(p.max_abs_velocity_radps > 0.0f)) return ParamStatus::kVelocityLimitInvalid;
  if (!(p.layer_dt_s >= 0.0f && p.layer_dt_s <= 1.0f)) return ParamStatus::kLayerDtInvalid;
  if (p.ntsmc_layer != NtsmcLayer::kSameAsTvsmc && p.ntsmc_layer != NtsmcLayer::kScaledByOneOverN) {
    return ParamStatus::kNtsmcLayerInvalid;
  }
  // The three parameters of the delay compensation and the NTSMC layer
  // have their own status also when they are not finite (kNonFinite above
  // covers the law as printed).
  if (p.delay_periods < 0 || p.delay_periods > kMaxDelayPeriods) return ParamStatus::kDelayPeriodsInvalid;
  if (!(p.period_s >= 0.0f && p.period_s <= kMaxPeriod_s) || (p.delay_periods > 0 && !(p.period_s > 0.0f))) {
    return ParamStatus::kPeriodInvalid;
  }
  if (!(p.ntsmc_eps >= 0.0f && p.ntsmc_eps <= kFloatMaxForValidate)) return ParamStatus::kNtsmcEpsInvalid;
  if (!(p.disturbance_gain >= 0.0f && p.disturbance_gain <= 1.0f) ||
      (p.delay_periods == 0 && p.disturbance_gain > 0.0f)) {
    return ParamStatus::kDisturbanceGainInvalid;
  }
  return ParamStatus::kOk;
}

// The paper's section 4 parameters as printed (v = 5; see
// docs/paper-reproduction.md for why this v does not meet Theorem 2's bound).
constexpr Params kPaperParams{};
static_assert(validate(kPaperParams) == ParamStatus::kOk, "the paper's parameters are valid");

// The tuning for a bus with one sample of delay and the wire's integer
// units (docs/paper-reproduction.md, section 4): the paper's parameters
// with the v that `ftsmc-sim --pick-v 1.2` picks, the bumpless
// NTSMC layer, eps = 0.01 and the sampling-aware TVSMC layer
// (layer_dt_s = 0.004). ftsmc-controller and the MCU images start from it; the flags
// that reproduce it from kPaperParams come from it too
// (ftsmc-controller --print-defaults).
constexpr Params bus_tuning_of(Params p) {
  p.v = 19.5f;
  p.ntsmc_layer = NtsmcLayer::kScaledByOneOverN;
  p.eps = 0.01f;
  p.layer_dt_s = 0.004f;
  return p;
}
constexpr Params kBusTuning = bus_tuning_of(kPaperParams);
static_assert(validate(kBusTuning) == ParamStatus::kOk, "the bus tuning is valid");

enum class Phase : uint8_t {
  kDisarmed = 0,       // not armed: zero torque
  kTvsmcReaching = 1,  // 0 <= t <= T: TVSMC with alpha(t) active
  kTvsmc = 2,          // T < t <= tf: TVSMC, alpha = 0
  kNtsmc = 3,          // t > tf: NTSMC
};

const char* to_string(Phase p);

// Why a step produced no torque. Numbered, never renumbered.
enum class Fault : uint8_t {
  kNone = 0,
  kInvalidParams = 1,          // validate(params) != kOk
  kNotArmed = 2,               // step() before a successful arm()
  kNonFiniteTime = 3,          // t is NaN or Inf
  kTimeBeforeArming = 4,       // t < 0
  kNonFiniteMeasurement = 5,   // q or dq is NaN or Inf
  kNonFiniteReference = 6,     // q_d, dq_d or ddq_d is NaN or Inf
  kErrorOutOfRange = 7,        // |q - q_d| > max_abs_error_rad
  kVelocityOutOfRange = 8,     // |dq| > max_abs_velocity_radps
  kNonFiniteTorque = 9,        // the computed torque was not finite
  kParamsChangedSinceArming = 10,  // valid params, but not the ones arm() latched: re-arm
  kPredictedStateOutOfRange = 11,  // delay compensation: the predicted |q~| or |dq| beyond the limits above
};

const char* to_string(Fault f);

struct Measurement {
  Vec2 q_rad;
  Vec2 dq_radps;
};

// The nominal model's constant products, computed once by arm() from
// Params::nominal (model.hpp's inertia/coriolis/gravity, same operations
// and order, so the same bits for the same cosines; law_test checks them
// against model.hpp).
struct NominalConstants {
  float m11_0 = 0.0f;   // (m1 + m2) l1^2 + m2 l2^2
  float m11_c2 = 0.0f;  // 2 m2 l1 l2 (times cos phi)
  float m22 = 0.0f;     // m2 l2^2 (also m12 without cos phi)
  float m2l1l2 = 0.0f;  // m2 l1 l2 (m12's cos phi factor, h / sin phi)
  float g1 = 0.0f;      // (m1 + m2) l1 (times cos theta, times g)
  float g2 = 0.0f;      // m2 l2 (times cos(theta + phi), times g)
  float g = 0.0f;
};
NominalConstants nominal_constants(const TwoLinkParams& p);
// M0(q) b + C0(q, dq) dq + G0(q) from the constants: the law's nominal
// model torque for the bracket b (two sin_cos). The baselines use it too,
// so every controller computes its torque through the same model.
Vec2 nominal_torque(const NominalConstants& k, const Vec2& q, const Vec2& dq, const Vec2& b);

// Latched by arm() at t = 0 (docs/paper-reproduction.md, section 1): alpha(t) = A t^2 + B t + D with
// D = -sigma(0), A = D / T^2, B = -2 A T (14), so S1(0) = 0 exactly.
//
// arm() also latches the validated parameters and what step() derives from
// them. step() does not re-validate: it runs only if the digest of its
// Params (params_digest_of(): every field's bits, cheaper on the M4F than
// validate() or a field-by-field comparison) equals the one latched, so
// what it computes with has passed validate() unless two or more fields
// changed so that their contributions to the digest cancel exactly (a
// change of one field always shows). A different valid Params faults kParamsChangedSinceArming, an
// invalid one kInvalidParams, as before. If the State itself is corrupted,
// the final finiteness check still turns any NaN/Inf into a fault with zero
// torque.
struct State {
  bool armed = false;
  Vec2 A;
  Vec2 B;
  Vec2 D;
  Params params;                 // the Params arm() validated
  uint32_t params_digest = 0u;   // params_digest_of(params): step()'s fast check
  NominalConstants nominal;      // from params.nominal
  float beta = 0.0f;             // p1 / p2
  float inv_k_beta = 0.0f;       // 1 / (K beta)
  float ntsmc_eps = 0.0f;        // the NTSMC boundary layer (eps, eps / n or Params::ntsmc_eps)
  // Params::ntsmc_eps > 0: the TVSMC layer over (T, tf] is
  // tvsmc_eps_tf + tvsmc_eps_slope (tf - t) (eps at T, the matching layer at tf).
  bool tvsmc_eps_moves = false;
  float tvsmc_eps_tf = 0.0f;
  float tvsmc_eps_slope = 0.0f;
  RatioExponent two_minus_beta;  // (2 p2 - p1) / p2, in (0, 1)
  // The torques the loop commanded in the last two periods, oldest first
  // (u_hist_Nm[1] is the last one): what acts on the plant until the next
  // torque does. Zero after arm(); step(const Params&, State&, ...) shifts
  // in the torque it returns (zero on a fault, as the loop sends).
  Vec2 u_hist_Nm[kMaxDelayPeriods];
  // The disturbance estimate (Params::disturbance_gain), kept as its
  // excess -d (so that it is +0 when off, and the prediction keeps every
  // bit), the one-period prediction of dq that the last step made for this
  // sample, the clamp, disturbance_gain / period_s, and the gain the next
  // step applies to the residual: disturbance_gain / period_s after a step
  // without a fault, 0 after a fault (its zero torque is not the one the
  // prediction assumed) and after arm(). Zero after arm() (dist_max and
  // dist_gain_per_s set from the Params); the State& step() updates them.
  Vec2 dist_excess_radps2;
  Vec2 dq_next_radps;
  float dist_max_radps2 = 0.0f;
  float dist_gain_next_per_s = 0.0f;
  float dist_gain_per_s = 0.0f;
};

// True if a and b hold the same bits in every field (so -0 != +0; NaN
// equals the same NaN). What step() checks against State::params.
bool same_params(const Params& a, const Params& b);
// A digest of every field's bits (each field's word rotated by its own
// amount and XORed in): a change of any one field always changes it. step()
// compares it with State::params_digest on its fast path (cheaper than
// same_params() on the M4F); same_params() names the fault.
uint32_t params_digest_of(const Params& p);

// M0(q), C0(q, dq) dq and G0(q) of the latched nominal model, with two
// sin_cos calls (theta, phi; cos(theta + phi) by the addition theorem).
DynamicsTerms nominal_terms(const State& s, const Vec2& q_rad, const Vec2& dq_radps);

struct Command {
  Vec2 torque_Nm;      // zero whenever fault != kNone
  Vec2 s;              // the active sliding variable (S1 or S2)
  Vec2 sat_s;          // sat(s)
  Vec2 error_rad;      // q~ = q - q_d (predicted, at t + delay, with delay compensation)
  Vec2 derror_radps;   // dq~ (the same)
  float tau_s = 0.0f;  // the (tf - t) used in the division, after the guard
  float eps = 0.0f;    // the boundary layer used in sat()
  Phase phase = Phase::kDisarmed;
  Fault fault = Fault::kNone;
};

// The time-varying term (13) and its derivative.
Vec2 alpha(const Params& p, const State& s, float t_s);
Vec2 alpha_dot(const Params& p, const State& s, float t_s);

// Phase for time t (t relative to arming).
Phase phase_at(const Params& p, float t_s);

// Latches sigma(0) from the measurement and reference at arming (t = 0).
// On any fault the state is left disarmed.
Fault arm(const Params& p, State& s, const Measurement& m, const RefSample& ref0);

// Delay compensation: the state at t + delay_periods period_s, from the
// measured state m and the torques in s.u_hist_Nm (the last delay_periods
// of them, oldest first), through the nominal model M0 qdd + C0 dq + G0 = u.
// m itself when delay_periods = 0. With Params::disturbance_gain > 0 the
// estimate d, updated from m as step() updates it, is added to every
// period's acceleration (what step() computes at).
//
// Scheme, over D = delay_periods periods of h, the torque of each period
// held (zero-order hold, as the drive applies it): M0, C0 dq and G0 are
// evaluated once, at the measured state, the acceleration of period j is
// a_j = M0(q)^-1 (u_j - C0(q, dq) dq - G0(q)), and
//   dq += h sum_j a_j,  q += D h dq + h^2/2 sum_j (2 (D - j) - 1) a_j
// (exact for a piecewise constant acceleration; for D = 1 the Taylor-2
// step q += h dq + h^2/2 a_0, dq += h a_0). The state-dependent part of the
// acceleration is frozen over the whole D h, so with J = |dqdd/dt| along
// the trajectory the error is at most J (D h)^2 / 2 in dq and J (D h)^3 / 6
// in q: at 1 kHz and the arm's J of a few hundred rad/s^3, below 1e-3 rad/s
// and 1e-6 rad for D <= 2, against h |qdd - qdd0| = 0.03 rad/s that the
// model mismatch alone contributes in one period (a 30 rad/s^2 error of M0
// at +-50 % masses), so a higher-order scheme buys nothing. One evaluation
// of the model for any D (the M4F budget of the step, 1000 instructions,
// holds with D = 2). The sines and cosines at the predicted angles come from
// those at the measured ones by the addition theorem with sin/cos of the
// increment to the fifth/fourth order (error below float rounding for
// increments under 0.1 rad, i.e. speeds under 50 rad/s at 1 kHz over two
// periods): no extra sin_cos call.
Measurement predict(const Params& p, const State& s, const Measurement& m);

// One control step at time t_s since arming. Never returns a non-finite
// torque: any fault gives zero torque and the fault code. With delay
// compensation the surfaces, the phase and the torque are those of the
// predicted state at t_s + delay_periods period_s (predict()) against the
// reference extrapolated there (q_d + h dq_d + h^2/2 qdd_d, dq_d + h qdd_d:
// an error of h^3/6 |q_d'''|, 1e-9 rad for the paper's reference over two
// periods at 1 kHz). The input checks are on the measurement; a predicted
// state beyond the same limits is kPredictedStateOutOfRange.
//
// Call the State& overload once per period with the loop's State: it also
// records the torque it returns in s.u_hist_Nm for the next prediction. The
// const overload computes the same Command and records nothing (analysis,
// tests); with delay_periods = 0 the history is never read and the two give
// the same Command.
Command step(const Params& p, const State& s, float t_s, const Measurement& m,
             const RefSample& ref);
Command step(const Params& p, State& s, float t_s, const Measurement& m, const RefSample& ref);

}  // namespace law
}  // namespace ftsmc
