#include "ftsmc/reference.hpp"

namespace ftsmc {

namespace {
constexpr float kHalfPi = 1.57079632679489661923f;
constexpr float kAmplitude_rad = 0.92f;
constexpr float kPhase_rad = 1.26f;
}  // namespace

RefSample PaperReference::sample(float t_s) const {
  const float arg = kPhase_rad - t_s;
  const SinCos sc = sin_cos(arg);
  const float c = sc.cos;
  const float s = sc.sin;
  const float q = -kHalfPi + kAmplitude_rad * (1.0f - c);
  const float dq = -kAmplitude_rad * s;  // d/dt cos(1.26 - t) = sin(1.26 - t)
  const float ddq = kAmplitude_rad * c;
  return {{q, q}, {dq, dq}, {ddq, ddq}};
}

RefSample HoldReference::sample(float /*t_s*/) const { return {q_rad_, {}, {}}; }

}  // namespace ftsmc
