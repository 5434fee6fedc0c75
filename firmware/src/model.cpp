#include "ftsmc/model.hpp"

namespace ftsmc {

Mat2 inertia(const TwoLinkParams& p, const Vec2& q_rad) {
  const float c2 = sin_cos(q_rad[1]).cos;
  const float m2l2l2 = p.m2_kg * p.l2_m * p.l2_m;
  const float m2l1l2 = p.m2_kg * p.l1_m * p.l2_m;
  const float m11 = (p.m1_kg + p.m2_kg) * p.l1_m * p.l1_m + m2l2l2 + 2.0f * m2l1l2 * c2;
  const float m12 = m2l2l2 + m2l1l2 * c2;
  return {m11, m12, m12, m2l2l2};
}

Mat2 coriolis(const TwoLinkParams& p, const Vec2& q_rad, const Vec2& dq_radps) {
  const float h = p.m2_kg * p.l1_m * p.l2_m * sin_cos(q_rad[1]).sin;
  return {-h * dq_radps[1], -h * (dq_radps[0] + dq_radps[1]), h * dq_radps[0], 0.0f};
}

Vec2 gravity(const TwoLinkParams& p, const Vec2& q_rad) {
  const float c1 = sin_cos(q_rad[0]).cos;
  const float c12 = sin_cos(q_rad[0] + q_rad[1]).cos;
  const float g2 = p.m2_kg * p.l2_m * c12 * p.g_mps2;
  return {(p.m1_kg + p.m2_kg) * p.l1_m * c1 * p.g_mps2 + g2, g2};
}

DynamicsTerms terms(const TwoLinkParams& p, const Vec2& q_rad, const Vec2& dq_radps) {
  return {inertia(p, q_rad), coriolis(p, q_rad, dq_radps) * dq_radps, gravity(p, q_rad)};
}

float potential_energy_J(const TwoLinkParams& p, const Vec2& q_rad) {
  return p.g_mps2 * ((p.m1_kg + p.m2_kg) * p.l1_m * sin_cos(q_rad[0]).sin +
                     p.m2_kg * p.l2_m * sin_cos(q_rad[0] + q_rad[1]).sin);
}

float kinetic_energy_J(const TwoLinkParams& p, const Vec2& q_rad, const Vec2& dq_radps) {
  return 0.5f * dot(dq_radps, inertia(p, q_rad) * dq_radps);
}

}  // namespace ftsmc
