#include "ftsmc/math.hpp"

#include <cstring>

#include "ftsmc/fastmath.hpp"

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

// ---------- exp_f, pow_ratio (ftsmc/fastmath.hpp) ----------

namespace {

uint32_t bits_of(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

float float_of(uint32_t u) {
  float x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

// ln 2 = kLn2 + kLn2Lo; kLn2Hi = 355/512 has 9 significant bits, so k * kLn2Hi
// is exact for |k| <= 2^15.
constexpr float kLn2 = 0.693147182f;
constexpr float kLn2Lo = -1.90465430e-9f;
constexpr float kLn2Hi = 0.693359375f;
constexpr float kLn2HiLo = -2.12194440e-4f;  // ln 2 - kLn2Hi
constexpr float kInvLn2 = 1.44269504f;
constexpr float kHalfLn2 = 0.346573591f;

// e^r for |r| <= ln2/2 (+ rounding): Taylor series to r^7, truncation below
// 0.3466^8/8! = 5.6e-9 relative. 1 + (r + r^2 q(r)) keeps the small part
// together so that only the last addition rounds at the scale of 1.
float exp_core(float r) {
  float q = 1.98412698e-4f;         // 1/7!
  q = q * r + 1.38888889e-3f;       // 1/6!
  q = q * r + 8.33333333e-3f;       // 1/5!
  q = q * r + 4.16666667e-2f;       // 1/4!
  q = q * r + 1.66666667e-1f;       // 1/3!
  q = q * r + 0.5f;
  return 1.0f + (r + (r * r) * q);
}

// y 2^k for y in [0.7, 1.42] and -151 <= k <= 128: two factors 2^k1, 2^k2
// with k1, k2 in [-76, 64] are normal floats; y 2^k1 is exact, so the
// result rounds once (only when it is subnormal).
float scale2(float y, int32_t k) {
  const int32_t k1 = k / 2;
  const int32_t k2 = k - k1;
  const float f1 = float_of(static_cast<uint32_t>(k1 + 127) << 23);
  const float f2 = float_of(static_cast<uint32_t>(k2 + 127) << 23);
  return (y * f1) * f2;
}

}  // namespace

float exp_f(float x) {
  if (!(x <= 88.7228394f)) return x > 0.0f ? std::numeric_limits<float>::infinity() : x;  // NaN stays NaN
  if (x < -103.978f) return 0.0f;
  const float kf = x * kInvLn2;
  const int32_t k = static_cast<int32_t>(kf + (kf >= 0.0f ? 0.5f : -0.5f));
  const float fk = static_cast<float>(k);
  const float r = (x - fk * kLn2Hi) - fk * kLn2HiLo;
  return scale2(exp_core(r), k);
}

float pow_ratio(float a, const RatioExponent& x) {
  if (!(x.num > 0 && x.num < x.den)) return std::numeric_limits<float>::quiet_NaN();
  uint32_t u = bits_of(a);
  // One unsigned test for "0 < a <= FLT_MAX": the bits of exactly those
  // floats are 1 .. 0x7F7FFFFF (0 is +0; -0, negatives, NaN and +Inf lie
  // outside).
  if (u - 1u >= 0x7F7FFFFFu) {
    if (!(a > 0.0f)) return a == 0.0f ? 0.0f : std::numeric_limits<float>::quiet_NaN();
    return a;  // +Inf
  }
  int32_t k = 0;
  if (u < 0x00800000u) {  // subnormal: scale by 2^23 (exact) first
    u = bits_of(a * 8388608.0f);
    k = -23;
  }
  k += static_cast<int32_t>(u >> 23) - 127;
  u = (u & 0x007FFFFFu) | 0x3F800000u;  // m in [1, 2)
  if (u > 0x3FB504F3u) {                // m > sqrt(2): use m/2, k + 1
    u -= 0x00800000u;
    ++k;
  }
  const float m = float_of(u);
  // ln m = 2 atanh(s) = 2 (s + s^3/3 + ... + s^9/9), m - 1 exact (Sterbenz).
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  float p = 0.222222222f;  // 2/9
  p = p * s2 + 0.285714286f;  // 2/7
  p = p * s2 + 0.4f;          // 2/5
  p = p * s2 + 0.666666667f;  // 2/3
  const float ln_m = s * 2.0f + s * (s2 * p);
  // k num = j den + rem, 0 <= rem < den, exactly: j from a float estimate
  // (off by at most one: |k num/den| < 152 and the estimate's relative error
  // is below 2e-7), rem in 64 bits, then one correction step.
  const float jf = x.ratio * static_cast<float>(k);
  int32_t j = static_cast<int32_t>(jf);
  if (static_cast<float>(j) > jf) --j;  // floor
  int64_t rem = int64_t{x.num} * k - int64_t{j} * x.den;
  if (rem < 0) {
    rem += x.den;
    --j;
  } else if (rem >= x.den) {
    rem -= x.den;
    ++j;
  }
  float z = (static_cast<float>(static_cast<int32_t>(rem)) * kLn2 + x.num_f * ln_m) * x.inv_den;
  if (z > kHalfLn2) {
    z = (z - kLn2) - kLn2Lo;  // z in (ln2/2, 3 ln2/2): z - kLn2 is exact (Sterbenz)
    ++j;
  }
  return scale2(exp_core(z), j);
}

}  // namespace ftsmc
