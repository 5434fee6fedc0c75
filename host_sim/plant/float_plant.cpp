#include "float_plant.hpp"

#include <cmath>

namespace ftsmc::plant {

namespace {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kDegToRad = kPi / 180.0f;

// The paper's disturbance u_d(t) = [0.3 sin(t + pi/6), 0.2 sin(t + pi/3)].
Vec2 disturbance(float t_s) {
  // The project's sin_cos, not libm: the same bits on both ISAs.
  return {0.3f * sin_cos(t_s + kPi / 6.0f).sin, 0.2f * sin_cos(t_s + kPi / 3.0f).sin};
}

// qdd = M(q)^-1 (u + u_d - C(q, dq) dq - G(q)) with the firmware's terms().
bool acceleration(const TwoLinkParams& p, bool dist, float t_s, const Vec2& q, const Vec2& dq,
                  const Vec2& u, Vec2& qdd) {
  const DynamicsTerms tr = terms(p, q, dq);
  Vec2 rhs = u - tr.Cdq - tr.G;
  if (dist) rhs += disturbance(t_s);
  return solve2(tr.M, rhs, qdd);
}

int32_t round_sat_i32_f(float x) {
  if (!(x == x)) return 0;
  // 2^31 is exactly representable; anything at or above saturates.
  if (x >= 2147483648.0f) return INT32_MAX;
  if (x <= -2147483648.0f) return INT32_MIN;
  return static_cast<int32_t>(std::roundf(x));
}

}  // namespace

FloatPlantState float_paper_initial_state() {
  return {{70.0f * kDegToRad, 50.0f * kDegToRad}, {20.0f * kDegToRad, -20.0f * kDegToRad}};
}

bool float_plant_step(const TwoLinkParams& p, bool dist, FloatPlantState& x, float t0_s,
                      float dt_s, uint32_t substeps, const Vec2& u) {
  const float h = dt_s / static_cast<float>(substeps);
  const float h2 = 0.5f * h;
  const float h6 = h / 6.0f;
  for (uint32_t i = 0; i < substeps; ++i) {
    const float t = t0_s + static_cast<float>(i) * h;
    const Vec2 q = x.q_rad;
    const Vec2 dq = x.dq_radps;
    Vec2 a1, a2, a3, a4;
    if (!acceleration(p, dist, t, q, dq, u, a1)) return false;
    const Vec2 q2 = q + dq * h2, dq2 = dq + a1 * h2;
    if (!acceleration(p, dist, t + h2, q2, dq2, u, a2)) return false;
    const Vec2 q3 = q + dq2 * h2, dq3 = dq + a2 * h2;
    if (!acceleration(p, dist, t + h2, q3, dq3, u, a3)) return false;
    const Vec2 q4 = q + dq3 * h, dq4 = dq + a3 * h;
    if (!acceleration(p, dist, t + h, q4, dq4, u, a4)) return false;
    x.q_rad = q + (dq + dq2 * 2.0f + dq3 * 2.0f + dq4) * h6;
    x.dq_radps = dq + (a1 + a2 * 2.0f + a3 * 2.0f + a4) * h6;
  }
  return true;
}

int32_t encoder_counts_f(float q_rad, const WireUnits& w) {
  constexpr float kTwoPi = 6.28318530717958647692f;
  return round_sat_i32_f(q_rad * static_cast<float>(w.encoder_cpr) / kTwoPi);
}

int32_t velocity_raw_f(float dq_radps, const WireUnits& w) {
  return round_sat_i32_f(dq_radps / w.velocity_lsb_radps);
}

}  // namespace ftsmc::plant
