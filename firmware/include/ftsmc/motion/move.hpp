// A move: reach q* at rest in D seconds from wherever the arm is, with the
// paper's TVSMC re-armed at activation (tf = D) and its NTSMC holding q*
// afterwards. Admission decides whether a move is accepted; the torque part
// of it runs in bounded slices (AdmissionChecker::advance).
#pragma once

#include <cstdint>

#include "ftsmc/law.hpp"
#include "ftsmc/motion/limits.hpp"

namespace ftsmc::motion {

struct MoveRequest {
  Vec2 q_target_rad;
  float D_s = 0.0f;  // duration: the move arrives at t = D after activation
};

// T = kSwitchFraction D: the paper's T / tf = 1 s / 5 s. alpha(t) then
// spends the first fifth of the move bringing S1's reaching term to zero.
constexpr float kSwitchFraction = 0.2f;
// tau_min must stay below tf - T = 0.8 D (law::validate): a move keeps the
// configured tau_min when it is below kTauMinFraction (D - T), else uses that.
constexpr float kTauMinFraction = 0.5f;

// The law's Params for a move of duration D from the configured ones: tf = D,
// T = kSwitchFraction D, tau_min = min(configured, kTauMinFraction (D - T)),
// everything else as configured. The reference of the move is q* with zero
// velocity and acceleration (HoldReference), the law armed at activation.
law::Params move_params(const law::Params& configured, float D_s);

// Why a move is refused. Numbered, never renumbered (sent over the bus;
// docs/motion.md maps each to an SDO abort code). detail: see each code.
// In the detail of a value out of its range: set when above the maximum
// (SDO abort 0x06090031), clear when below the minimum (0x06090032).
constexpr uint32_t kDetailAboveMax = 0x100u;

enum class MoveRefusal : uint8_t {
  kNone = 0,
  kLimitsInvalid = 1,           // the configured Limits fail validate() (detail: LimitsStatus)
  kTargetNotFinite = 2,         // q* has a NaN or Inf
  kTargetOutsideJointLimits = 3,// q* outside a joint range (detail: joint | kDetailAboveMax)
  kDurationOutOfRange = 4,      // D not finite or outside [D_min, D_max] (detail: kDetailAboveMax or 0)
  kParamsInvalid = 5,           // move_params() fails law::validate (detail: ParamStatus)
  kStartStateInvalid = 6,       // the measured start is no state the law arms on (detail: law::Fault)
  kTorqueLimitExceeded = 7,     // the nominal torque along the ideal motion exceeds the limit (detail: joint)
  kMotionTooFast = 8,           // the ideal motion needs more than IdealJoint::kMaxSubsteps RK4 steps
                                // between two samples (detail: joint): far beyond any torque limit
};

const char* to_string(MoveRefusal r);

// The ideal sliding motion of one joint's error e = q - q* (S1 = 0 from
// t = 0 to tf), as ftsmc-study design computes it (host_sim/study), in float:
//   t <= T: (tf - t) e' + n (1 - e^{-e}) + alpha(t) = 0, integrated by RK4
//           in steps h <= kMaxStepFraction T and h lambda <= 1/2, where
//           lambda = n e^{-e} / (tf - t) is the rate of the error's own
//           dynamics (RK4's amplification at h lambda = 1/2 is within 4e-4
//           of e^{-1/2}); at most kMaxSubsteps steps per call of at();
//   T < t < tf: e = ln(1 + c (tau / tau_T)^n), tau = tf - t, c = e^{e(T)} - 1
//           (the closed form of S1 = 0 with alpha = 0);
//   t >= tf: e = 0 at rest.
// e'' from the time derivative of S1 = 0. at() needs non-decreasing t.
struct JointMotion {
  float e = 0.0f;
  float de = 0.0f;
  float dde = 0.0f;
};

class IdealJoint {
 public:
  static constexpr float kMaxStepFraction = 1.0f / 32.0f;
  static constexpr int32_t kMaxSubsteps = 16;
  void begin(const law::Params& p, float e0, float de0);
  // The motion at t_s; false if reaching it took more than kMaxSubsteps steps
  // (the result is then not meaningful).
  bool at(float t_s, JointMotion& out);

 private:
  float rate(float t_s, float e) const;
  float alpha(float t_s) const { return t_s > T_ ? 0.0f : (A_ * t_s + B_) * t_s + D_; }
  float alpha_dot(float t_s) const { return t_s > T_ ? 0.0f : 2.0f * A_ * t_s + B_; }
  bool advance_to(float t_s);
  float n_ = 3.0f, T_ = 1.0f, tf_ = 5.0f, hmax_ = 0.03f;
  float A_ = 0.0f, B_ = 0.0f, D_ = 0.0f;
  float t_ = 0.0f, e_ = 0.0f;
  bool have_c_ = false;
  float c_ = 0.0f, inv_tau_T_ = 0.0f;
};

// ln x for finite x > 0 (x = 2^k m, m in [sqrt(1/2), sqrt(2)), the atanh
// series of ln m to s^9: truncation < 3e-9 relative); NaN otherwise.
float log_f(float x);

enum class CheckStatus : uint8_t {
  kIdle = 0,      // no check begun
  kPending = 1,   // samples left: call advance() again
  kAccepted = 2,  // every sample within the torque limit
  kRefused = 3,   // refusal() says why
};

// The admission of one move. begin() does the cheap checks at once; the
// torque check samples the ideal motion of both joints at t_k = k D / N,
// k = 0..N (N = kSamples), computes the nominal torque
// u_k = M0(q) q'' + C0(q, q') q' + G0(q) there (law::nominal_torque: the
// law's own model code), and refuses at the first segment whose bound
// exceeds the limit. The bound of segment [t_k, t_k+1] is
//   max(|u_k|, |u_k+1|) + max(|d2_k|, |d2_k+1|) / 8,  d2_k = u_k+1 - 2 u_k + u_k-1
// (|d2| / 8 = h^2/8 |u''|: the most a C2 function rises above the larger end
// value of a segment of length h; the second difference estimates u'').
// Why N = 256 suffices: the motion's shortest time scale is T = 0.2 D, i.e.
// 51 samples, and the bound's excess over the true maximum is the h^2/8
// correction at the peak, (D/256)^2/8 |u''|; motion_move_test checks the
// bound against a dense (20000 samples, double) evaluation of the same
// motion for moves across the duration range: never below it, at most 1 %
// above.
// advance(m) computes at most m samples: its cost is m times one sample
// (two sin_cos, <= 4 exp_f per RK4 step and joint, one log_f and exp_f per
// joint after T), whatever D is.
class AdmissionChecker {
 public:
  static constexpr int32_t kSamples = 256;

  // The checks begin() makes before the torque check, without touching a
  // checker: kNone, or the refusal and its detail.
  static MoveRefusal screen(const Limits& lim, const law::Params& configured, const MoveRequest& req,
                            const law::Measurement& m, uint32_t& detail);
  // Starts the admission of `req` from the measured start `m` (screen(),
  // then the torque check). Returns kNone when the torque check is pending,
  // else the refusal (status() kRefused). `samples`: N, kSamples in use;
  // fewer only for tests of the bound (clamped to [kMinSamples, kSamples]).
  // At least kMinSamples: the step limit kMaxStepFraction T = D / 160 alone then
  // takes 160 / N <= kMaxSubsteps RK4 steps per sample.
  static constexpr int32_t kMinSamples = 10;
  MoveRefusal begin(const Limits& lim, const law::Params& configured, const MoveRequest& req,
                    const law::Measurement& m, int32_t samples = kSamples);
  CheckStatus advance(int32_t max_samples);
  // begin() in two halves, for a caller that runs the check outside the
  // cycle: defer() keeps the inputs (the caller has passed screen()) and
  // makes the check pending; the first advance() then does the rest of
  // begin() (the move's Params, the model constants, the joints' start)
  // before its samples. The result is the same as begin()'s.
  void defer(const Limits& lim, const law::Params& configured, const MoveRequest& req, const law::Measurement& m);

  CheckStatus status() const { return status_; }
  MoveRefusal refusal() const { return refusal_; }
  uint32_t detail() const { return detail_; }
  const law::Params& params() const { return params_; }  // the move's law Params
  const MoveRequest& request() const { return req_; }
  float peak_bound_Nm() const { return peak_Nm_; }       // the largest segment bound so far
  int32_t samples_done() const { return k_; }
  const Vec2& first_sample_Nm() const { return u0_Nm_; }  // u at t = 0: the law's torque at activation

 private:
  bool torque_at(int32_t k, Vec2& u);  // false: refused (kMotionTooFast)
  void finish_begin(const law::Measurement& m);  // begin() after screen(), params_ = the configured law
  bool deferred_ = false;  // defer() ran, finish_begin() not yet
  law::Measurement m0_;    // defer(): the measured start
  MoveRefusal refuse(MoveRefusal r, uint32_t detail);
  CheckStatus status_ = CheckStatus::kIdle;
  MoveRefusal refusal_ = MoveRefusal::kNone;
  uint32_t detail_ = 0;
  law::Params params_;
  MoveRequest req_;
  law::NominalConstants k_nom_;
  float limit_Nm_ = 0.0f;
  IdealJoint joint_[2];
  int32_t n_ = kSamples;  // N
  int32_t k_ = 0;      // samples computed
  Vec2 u_[3];          // u_k-2, u_k-1, u_k (the last three samples)
  float d2_prev_[2] = {0.0f, 0.0f};  // |d2| at the sample before the last
  float peak_Nm_ = 0.0f;
  Vec2 u0_Nm_;
};

}  // namespace ftsmc::motion
