#include "ftsmc/motion/move.hpp"

#include <cstring>
#include <limits>

#include "ftsmc/fastmath.hpp"

namespace ftsmc::motion {

const char* to_string(LimitsStatus s) {
  switch (s) {
    case LimitsStatus::kOk: return "ok";
    case LimitsStatus::kNonFinite: return "a limit is not finite";
    case LimitsStatus::kJointRangeEmpty: return "a joint range needs min < max";
    case LimitsStatus::kJointBoundTooLarge: return "joint bounds must lie within +-10 rad";
    case LimitsStatus::kDurationMinTooSmall: return "D_min must be >= 0.05 s";
    case LimitsStatus::kDurationRangeEmpty: return "D_min must be <= D_max";
    case LimitsStatus::kDurationMaxTooLarge: return "D_max must be <= 1000 s";
    case LimitsStatus::kTorqueLimitNotPositive: return "the torque limit must be > 0";
    case LimitsStatus::kToleranceNotPositive: return "the arrival tolerance must be > 0";
  }
  return "unknown";
}

const char* to_string(MoveRefusal r) {
  switch (r) {
    case MoveRefusal::kNone: return "none";
    case MoveRefusal::kLimitsInvalid: return "the configured limits are invalid";
    case MoveRefusal::kTargetNotFinite: return "the target is not finite";
    case MoveRefusal::kTargetOutsideJointLimits: return "the target is outside the joint limits";
    case MoveRefusal::kDurationOutOfRange: return "the duration is outside [D_min, D_max]";
    case MoveRefusal::kParamsInvalid: return "the move's law parameters are invalid";
    case MoveRefusal::kStartStateInvalid: return "the measured start state is out of the law's range";
    case MoveRefusal::kTorqueLimitExceeded: return "the move needs more than the torque limit";
    case MoveRefusal::kMotionTooFast: return "the move's ideal motion is too fast to check";
  }
  return "unknown";
}

namespace {
// move_params() in place: the checker's Params become the move's without a
// second law::Params on the stack.
void to_move_params(law::Params& p, float D_s) {
  p.tf_s = D_s;
  p.T_s = kSwitchFraction * D_s;
  const float tau_cap = kTauMinFraction * (D_s - p.T_s);
  p.tau_min_s = p.tau_min_s < tau_cap ? p.tau_min_s : tau_cap;
}
}  // namespace

law::Params move_params(const law::Params& configured, float D_s) {
  law::Params p = configured;
  to_move_params(p, D_s);
  return p;
}

float log_f(float x) {
  if (x == 0.0f) return -std::numeric_limits<float>::infinity();
  if (!(x > 0.0f) || !is_finite(x)) return std::numeric_limits<float>::quiet_NaN();
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  int32_t k = 0;
  if ((u >> 23) == 0u) {  // subnormal: scale by 2^23 first
    x *= 8388608.0f;
    std::memcpy(&u, &x, sizeof u);
    k = -23;
  }
  k += static_cast<int32_t>(u >> 23) - 127;
  u = (u & 0x007FFFFFu) | 0x3F800000u;  // m in [1, 2)
  float m;
  std::memcpy(&m, &u, sizeof m);
  if (m > 1.41421356f) {
    m *= 0.5f;
    ++k;
  }
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float series = s * (2.0f + s2 * (2.0f / 3.0f + s2 * (2.0f / 5.0f + s2 * (2.0f / 7.0f + s2 * (2.0f / 9.0f)))));
  // ln 2 in two parts (Cody-Waite): k * kLn2Hi is exact for |k| < 2^9.
  constexpr float kLn2Hi = 0.693145751953125f;
  constexpr float kLn2Lo = 1.42860682030941723212e-6f;
  const float kf = static_cast<float>(k);
  return kf * kLn2Hi + (series + kf * kLn2Lo);
}

void IdealJoint::begin(const law::Params& p, float e0, float de0) {
  n_ = p.n;
  T_ = p.T_s;
  tf_ = p.tf_s;
  hmax_ = kMaxStepFraction * p.T_s;
  // alpha(t) = A t^2 + B t + D with D = -sigma(0): law::arm's latch (14).
  const float sigma0 = tf_ * de0 + n_ * (1.0f - exp_f(-e0));
  D_ = -sigma0;
  A_ = D_ / (T_ * T_);
  B_ = -2.0f * A_ * T_;
  t_ = 0.0f;
  e_ = e0;
  have_c_ = false;
}

float IdealJoint::rate(float t_s, float e) const {
  return -(n_ * (1.0f - exp_f(-e)) + alpha(t_s)) / (tf_ - t_s);
}

bool IdealJoint::advance_to(float t_s) {
  for (int32_t j = 0; t_ < t_s; ++j) {
    if (j >= kMaxSubsteps) return false;
    const float rest = t_s - t_;
    const float lambda = n_ * exp_f(-e_) / (tf_ - t_);
    const float h_stable = 0.5f / lambda;
    float h = rest < hmax_ ? rest : hmax_;
    if (h_stable < h) h = h_stable;
    const float k1 = rate(t_, e_);
    const float k2 = rate(t_ + 0.5f * h, e_ + 0.5f * h * k1);
    const float k3 = rate(t_ + 0.5f * h, e_ + 0.5f * h * k2);
    const float k4 = rate(t_ + h, e_ + h * k3);
    e_ += h * (1.0f / 6.0f) * (k1 + 2.0f * k2 + 2.0f * k3 + k4);
    t_ = h == rest ? t_s : t_ + h;
  }
  return true;
}

bool IdealJoint::at(float t_s, JointMotion& out) {
  if (!(t_s < tf_)) {
    out = {};
    return true;
  }
  if (t_s > T_) {
    if (!have_c_) {
      if (!advance_to(T_)) return false;
      c_ = exp_f(e_) - 1.0f;
      inv_tau_T_ = 1.0f / (tf_ - T_);
      have_c_ = true;
    }
    // e = ln w, w = 1 + u, u = c (tau / tau_T)^n; w' = -n u / tau,
    // w'' = n (n - 1) u / tau^2.
    const float tau = tf_ - t_s;
    const float r = tau * inv_tau_T_;
    const float u = c_ * exp_f(n_ * log_f(r));
    const float w = 1.0f + u;
    const float inv_tau = 1.0f / tau;
    const float w1 = -n_ * u * inv_tau;
    const float w2 = n_ * (n_ - 1.0f) * u * inv_tau * inv_tau;
    const float de = w1 / w;
    out = {log_f(w), de, w2 / w - de * de};
    return true;
  }
  if (!advance_to(t_s)) return false;
  const float de = rate(t_s, e_);
  // d/dt of (tf - t) e' + n (1 - e^{-e}) + alpha = 0.
  const float dde = (de - n_ * exp_f(-e_) * de - alpha_dot(t_s)) / (tf_ - t_s);
  out = {e_, de, dde};
  return true;
}

MoveRefusal AdmissionChecker::refuse(MoveRefusal r, uint32_t detail) {
  status_ = CheckStatus::kRefused;
  refusal_ = r;
  detail_ = detail;
  return r;
}

MoveRefusal AdmissionChecker::screen(const Limits& lim, const law::Params& configured, const MoveRequest& req,
                                     const law::Measurement& m, uint32_t& detail) {
  detail = 0;
  const LimitsStatus ls = validate(lim);
  if (ls != LimitsStatus::kOk) {
    detail = static_cast<uint32_t>(ls);
    return MoveRefusal::kLimitsInvalid;
  }
  if (!is_finite(req.q_target_rad)) return MoveRefusal::kTargetNotFinite;
  for (uint32_t i = 0; i < 2; ++i) {
    const float q = req.q_target_rad[static_cast<int>(i)];
    if (q < lim.joint[i].min_rad || q > lim.joint[i].max_rad) {
      detail = i | (q > lim.joint[i].max_rad ? kDetailAboveMax : 0u);
      return MoveRefusal::kTargetOutsideJointLimits;
    }
  }
  if (!(req.D_s >= lim.duration_min_s && req.D_s <= lim.duration_max_s)) {
    detail = req.D_s > lim.duration_max_s ? kDetailAboveMax : 0u;
    return MoveRefusal::kDurationOutOfRange;
  }
  const law::Params mp = move_params(configured, req.D_s);
  const law::ParamStatus ps = law::validate(mp);
  if (ps != law::ParamStatus::kOk) {
    detail = static_cast<uint32_t>(ps);
    return MoveRefusal::kParamsInvalid;
  }
  // The checks law::arm makes on its measurement, in its order.
  law::Fault f = law::Fault::kNone;
  if (!is_finite(m.q_rad) || !is_finite(m.dq_radps)) {
    f = law::Fault::kNonFiniteMeasurement;
  } else if (max_abs(m.dq_radps) > mp.max_abs_velocity_radps) {
    f = law::Fault::kVelocityOutOfRange;
  } else if (!(max_abs(m.q_rad - req.q_target_rad) <= mp.max_abs_error_rad)) {
    f = law::Fault::kErrorOutOfRange;
  }
  if (f != law::Fault::kNone) {
    detail = static_cast<uint32_t>(f);
    return MoveRefusal::kStartStateInvalid;
  }
  return MoveRefusal::kNone;
}

MoveRefusal AdmissionChecker::begin(const Limits& lim, const law::Params& configured, const MoveRequest& req,
                                    const law::Measurement& m, int32_t samples) {
  req_ = req;
  n_ = samples < kMinSamples ? kMinSamples : (samples > kSamples ? kSamples : samples);
  k_ = 0;
  peak_Nm_ = 0.0f;
  d2_prev_[0] = d2_prev_[1] = 0.0f;
  refusal_ = MoveRefusal::kNone;
  uint32_t detail = 0;
  const MoveRefusal r = screen(lim, configured, req, m, detail);
  if (r != MoveRefusal::kNone) return refuse(r, detail);
  detail_ = 0;
  deferred_ = false;
  params_ = configured;
  limit_Nm_ = lim.torque_limit_Nm;
  finish_begin(m);
  status_ = CheckStatus::kPending;
  return MoveRefusal::kNone;
}

void AdmissionChecker::finish_begin(const law::Measurement& m) {
  to_move_params(params_, req_.D_s);
  k_nom_ = law::nominal_constants(params_.nominal);
  const Vec2 e0 = m.q_rad - req_.q_target_rad;
  for (int i = 0; i < 2; ++i) joint_[i].begin(params_, e0[i], m.dq_radps[i]);
}

void AdmissionChecker::defer(const Limits& lim, const law::Params& configured, const MoveRequest& req,
                             const law::Measurement& m) {
  req_ = req;
  n_ = kSamples;
  k_ = 0;
  peak_Nm_ = 0.0f;
  d2_prev_[0] = d2_prev_[1] = 0.0f;
  refusal_ = MoveRefusal::kNone;
  detail_ = 0;
  params_ = configured;
  limit_Nm_ = lim.torque_limit_Nm;
  m0_ = m;
  deferred_ = true;
  status_ = CheckStatus::kPending;
}

bool AdmissionChecker::torque_at(int32_t k, Vec2& u) {
  const float t = static_cast<float>(k) * (params_.tf_s / static_cast<float>(n_));
  JointMotion a, b;
  if (!joint_[0].at(t, a)) return refuse(MoveRefusal::kMotionTooFast, 0), false;
  if (!joint_[1].at(t, b)) return refuse(MoveRefusal::kMotionTooFast, 1), false;
  const Vec2 q{req_.q_target_rad[0] + a.e, req_.q_target_rad[1] + b.e};
  u = law::nominal_torque(k_nom_, q, Vec2{a.de, b.de}, Vec2{a.dde, b.dde});
  return true;
}

CheckStatus AdmissionChecker::advance(int32_t max_samples) {
  if (deferred_ && status_ == CheckStatus::kPending && max_samples > 0) {
    deferred_ = false;
    finish_begin(m0_);
  }
  for (int32_t j = 0; j < max_samples && status_ == CheckStatus::kPending; ++j) {
    u_[0] = u_[1];
    u_[1] = u_[2];
    if (!torque_at(k_, u_[2])) break;
    if (k_ == 0) u0_Nm_ = u_[2];
    ++k_;
    // A torque beyond float range exceeds any limit (the comparison below is
    // false for NaN: test the good case).
    if (!(abs_f(u_[2][0]) <= limit_Nm_) || !(abs_f(u_[2][1]) <= limit_Nm_)) {
      refuse(MoveRefusal::kTorqueLimitExceeded, abs_f(u_[2][0]) <= limit_Nm_ ? 1u : 0u);
      break;
    }
    if (k_ < 3) continue;  // samples 0, 1, 2 give the first second difference (at 1)
    // Segment [k-3, k-2] of the samples u_0 = u_[0], u_1 = u_[1] (the newest is u_[2]).
    for (uint32_t i = 0; i < 2; ++i) {
      const int ii = static_cast<int>(i);
      const float d2 = abs_f(u_[2][ii] - 2.0f * u_[1][ii] + u_[0][ii]);
      const float hi0 = abs_f(u_[0][ii]) > abs_f(u_[1][ii]) ? abs_f(u_[0][ii]) : abs_f(u_[1][ii]);
      const float hi1 = abs_f(u_[1][ii]) > abs_f(u_[2][ii]) ? abs_f(u_[1][ii]) : abs_f(u_[2][ii]);
      // [u_0, u_1] has d2 at both ends (the one before, d2_prev_, is 0 for the first segment).
      const float bound0 = hi0 + (d2 > d2_prev_[i] ? d2 : d2_prev_[i]) * 0.125f;
      d2_prev_[i] = d2;
      float bound = bound0;
      if (k_ == n_ + 1) {  // the last segment [N-1, N]: d2 at N-1 only
        const float bound1 = hi1 + d2 * 0.125f;
        bound = bound1 > bound0 ? bound1 : bound0;
      }
      if (bound > peak_Nm_) peak_Nm_ = bound;
      if (bound > limit_Nm_) {
        refuse(MoveRefusal::kTorqueLimitExceeded, i);
        return status_;
      }
    }
    if (k_ == n_ + 1) status_ = CheckStatus::kAccepted;
  }
  return status_;
}

}  // namespace ftsmc::motion
