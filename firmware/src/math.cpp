#include "ftsmc/math.hpp"

namespace ftsmc {

namespace {

constexpr float kPi = 3.14159265358979f;
constexpr float kHalfPi = 1.57079632679490f;
constexpr float kInvTwoPi = 0.159154943091895f;
// 2 pi = kTwoPiHi + kTwoPiLo; kTwoPiHi = 201/32 has 8 significant bits, so
// k * kTwoPiHi is exact for |k| <= 2^16.
constexpr float kTwoPiHi = 6.28125f;
constexpr float kTwoPiLo = 1.93530717958647692e-3f;

// sin(a) for a in [-pi/2, pi/2]: Taylor series to a^11, Horner form.
float sin_poly(float a) {
  const float a2 = a * a;
  float p = -2.50521084e-8f;
  p = p * a2 + 2.75573192e-6f;
  p = p * a2 - 1.98412698e-4f;
  p = p * a2 + 8.33333333e-3f;
  p = p * a2 - 1.66666667e-1f;
  return a + a * (p * a2);
}

// cos(a) for a in [-pi/2, pi/2]: Taylor series to a^12 (truncation below
// 7e-9), exactly 1 at a = 0.
float cos_poly(float a) {
  const float a2 = a * a;
  float p = 2.08767570e-9f;
  p = p * a2 - 2.75573192e-7f;
  p = p * a2 + 2.48015873e-5f;
  p = p * a2 - 1.38888889e-3f;
  p = p * a2 + 4.16666667e-2f;
  p = p * a2 - 0.5f;
  return 1.0f + p * a2;
}

}  // namespace

SinCos sin_cos(float x_rad) {
  if (!(abs_f(x_rad) <= kMaxTrigArg_rad)) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    return {nan, nan};
  }
  float r = x_rad;
  if (abs_f(r) > kPi) {
    const float kf = r * kInvTwoPi;
    const float k = static_cast<float>(static_cast<int32_t>(kf + (kf >= 0.0f ? 0.5f : -0.5f)));
    r = (r - k * kTwoPiHi) - k * kTwoPiLo;
  }
  // sin(r) = sin(pi - r) and cos(r) = -cos(pi - |r|) fold (pi/2, pi] and
  // [-pi, -pi/2) into [-pi/2, pi/2].
  float a = r;
  if (a > kHalfPi) a = kPi - a;
  if (a < -kHalfPi) a = -kPi - a;
  const float ar = abs_f(r);
  const float c = ar > kHalfPi ? -cos_poly(kPi - ar) : cos_poly(ar);
  return {sin_poly(a), c};
}

namespace {
// |det| must exceed kSingularRelDet times the squared largest entry.
bool det_is_usable(const Mat2& A, float det) {
  float scale = abs_f(A.a00);
  if (abs_f(A.a01) > scale) scale = abs_f(A.a01);
  if (abs_f(A.a10) > scale) scale = abs_f(A.a10);
  if (abs_f(A.a11) > scale) scale = abs_f(A.a11);
  return is_finite(det) && scale > 0.0f && abs_f(det) > kSingularRelDet * scale * scale;
}
}  // namespace

bool solve2(const Mat2& A, const Vec2& b, Vec2& x) {
  if (!is_finite(A) || !is_finite(b)) return false;
  const float det = A.det();
  if (!det_is_usable(A, det)) return false;
  const float inv_det = 1.0f / det;
  const Vec2 r{(A.a11 * b[0] - A.a01 * b[1]) * inv_det, (A.a00 * b[1] - A.a10 * b[0]) * inv_det};
  if (!is_finite(r)) return false;
  x = r;
  return true;
}

bool inverse2(const Mat2& A, Mat2& inv) {
  if (!is_finite(A)) return false;
  const float det = A.det();
  if (!det_is_usable(A, det)) return false;
  const float inv_det = 1.0f / det;
  const Mat2 r{A.a11 * inv_det, -A.a01 * inv_det, -A.a10 * inv_det, A.a00 * inv_det};
  if (!is_finite(r)) return false;
  inv = r;
  return true;
}

}  // namespace ftsmc
