// The rigid two-link arm of the paper's section 4, hand-coded in float.
//
// Joint angles q = [theta, phi]: theta is the first link's angle from the
// horizontal, phi the second link's angle relative to the first. Masses are
// point masses at the link ends (r1 = l1, r2 = l2: docs/paper-reproduction.md, section 1).
//
// Gravity deviates from the paper on purpose (docs/paper-reproduction.md, section 1): the paper
// prints g1 = (m1 + m2) r1 cos(phi) + m2 r2 cos(theta + phi); the gradient of
// the potential energy
//   P(q) = (m1 + m2) g l1 sin(theta) + m2 g l2 sin(theta + phi)
// has cos(theta) in that place. With cos(phi) the generalized force is not
// conservative and the unforced plant gains or loses energy; the test
// ModelTest.UnforcedPlantConservesEnergy tells the two apart.
#pragma once

#include "ftsmc/math.hpp"

namespace ftsmc {

struct TwoLinkParams {
  float m1_kg;
  float m2_kg;
  float l1_m;
  float l2_m;
  float g_mps2;
};

// Standard gravity is not given by the paper; we use 9.81 m/s^2.
constexpr float kGravity_mps2 = 9.81f;

// The paper's true plant and the controller's nominal model (section 4:
// true m1 = 0.5 kg, m2 = 0.8 kg; uncertainty -0.2 kg and -0.3 kg).
constexpr TwoLinkParams kPaperTrueModel{0.5f, 0.8f, 1.0f, 0.8f, kGravity_mps2};
constexpr TwoLinkParams kPaperNominalModel{0.3f, 0.5f, 1.0f, 0.8f, kGravity_mps2};

constexpr bool model_is_finite(const TwoLinkParams& p) {
  return is_finite(p.m1_kg) && is_finite(p.m2_kg) && is_finite(p.l1_m) && is_finite(p.l2_m) &&
         is_finite(p.g_mps2);
}

// Physical plausibility of a model: masses and lengths positive and finite,
// g finite and not negative. Used by parameter validation.
constexpr bool model_is_valid(const TwoLinkParams& p) {
  return model_is_finite(p) && p.m1_kg > 0.0f && p.m2_kg > 0.0f &&
         p.l1_m > 0.0f && p.l2_m > 0.0f && p.g_mps2 >= 0.0f;
}

// The three terms of M(q) qdd + C(q, dq) dq + G(q) = u.
struct DynamicsTerms {
  Mat2 M;    // inertia, symmetric positive definite [kg m^2]
  Vec2 Cdq;  // Coriolis and centrifugal torque C(q, dq) dq [N m]
  Vec2 G;    // gravity torque [N m]
};

Mat2 inertia(const TwoLinkParams& p, const Vec2& q_rad);
// The paper's C matrix: [[-h dphi, -h (dtheta + dphi)], [h dtheta, 0]],
// h = m2 l1 l2 sin(phi). dM/dt - 2C is skew-symmetric with this choice.
Mat2 coriolis(const TwoLinkParams& p, const Vec2& q_rad, const Vec2& dq_radps);
Vec2 gravity(const TwoLinkParams& p, const Vec2& q_rad);
DynamicsTerms terms(const TwoLinkParams& p, const Vec2& q_rad, const Vec2& dq_radps);

float potential_energy_J(const TwoLinkParams& p, const Vec2& q_rad);
float kinetic_energy_J(const TwoLinkParams& p, const Vec2& q_rad, const Vec2& dq_radps);

}  // namespace ftsmc
