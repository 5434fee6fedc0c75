// Small fixed-size linear algebra for the two-link law: 2-vectors and 2x2
// matrices held by value, float only, no heap, no exceptions.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

namespace ftsmc {

// True for every finite float; false for NaN and +/-Inf. Written without
// std::isfinite so that it is usable in constexpr parameter validation
// (std::isfinite is not constexpr in C++17): every comparison with NaN is
// false, and Inf lies outside [-FLT_MAX, FLT_MAX]. Needs IEEE semantics: do
// not build with -ffast-math (-ffinite-math-only folds this to true).
constexpr bool is_finite(float x) {
  return x >= -std::numeric_limits<float>::max() && x <= std::numeric_limits<float>::max();
}

constexpr float abs_f(float x) { return x < 0.0f ? -x : x; }

// sin and cos of one angle, in float, without libm.
//
// Why not std::sin/std::cos: newlib's cosf/sinf reach a large-argument
// reduction (__kernel_rem_pio2f) with a 416 B stack frame, which alone
// exceeds the control step's stack budget (256 B), and glibc and newlib
// round differently, so the host and the MCU would disagree in the last
// bit. This version is the same code on every ISA.
//
// Method: x is reduced to r in [-pi, pi] by r = x - k 2pi with a two-part
// (Cody-Waite) 2pi, exact for |k| <= 2^16; r is folded into [-pi/2, pi/2],
// where Taylor series (sin to x^11, cos to x^12) are within 6e-8. Measured error
// against double sin/cos over [-1e3, 1e3]: below 3e-7 (tests/unit/math_test).
// Accepts |x| <= kMaxTrigArg_rad; beyond it (where a float angle has lost
// its sub-milliradian resolution) and for NaN/Inf both results are NaN, so
// a caller's non-finite check turns it into a fault rather than a silently
// wrong torque.
struct SinCos {
  float sin;
  float cos;
};
constexpr float kMaxTrigArg_rad = 4.0e5f;  // |k| <= 2^16 keeps k * 6.28125f exact
SinCos sin_cos(float x_rad);

// sgn with sgn(0) = 0, as the paper's sgn().
constexpr float sign_f(float x) { return x > 0.0f ? 1.0f : (x < 0.0f ? -1.0f : 0.0f); }

struct Vec2 {
  float v[2];

  constexpr Vec2() : v{0.0f, 0.0f} {}
  constexpr Vec2(float a, float b) : v{a, b} {}

  constexpr float& operator[](int i) { return v[i]; }
  constexpr float operator[](int i) const { return v[i]; }

  constexpr Vec2 operator+(const Vec2& o) const { return {v[0] + o.v[0], v[1] + o.v[1]}; }
  constexpr Vec2 operator-(const Vec2& o) const { return {v[0] - o.v[0], v[1] - o.v[1]}; }
  constexpr Vec2 operator-() const { return {-v[0], -v[1]}; }
  constexpr Vec2 operator*(float s) const { return {v[0] * s, v[1] * s}; }
  constexpr Vec2& operator+=(const Vec2& o) {
    v[0] += o.v[0];
    v[1] += o.v[1];
    return *this;
  }
};

constexpr Vec2 operator*(float s, const Vec2& a) { return a * s; }

// Element-wise product, as the paper's vector operations are element-wise
// (docs/paper-reproduction.md, section 1).
constexpr Vec2 hadamard(const Vec2& a, const Vec2& b) { return {a[0] * b[0], a[1] * b[1]}; }
constexpr float dot(const Vec2& a, const Vec2& b) { return a[0] * b[0] + a[1] * b[1]; }
constexpr float max_abs(const Vec2& a) {
  return abs_f(a[0]) > abs_f(a[1]) ? abs_f(a[0]) : abs_f(a[1]);
}
constexpr bool is_finite(const Vec2& a) { return is_finite(a[0]) && is_finite(a[1]); }

// Row-major 2x2 matrix [[a00, a01], [a10, a11]].
struct Mat2 {
  float a00, a01, a10, a11;

  constexpr Vec2 operator*(const Vec2& x) const {
    return {a00 * x[0] + a01 * x[1], a10 * x[0] + a11 * x[1]};
  }
  constexpr Mat2 operator*(const Mat2& o) const {
    return {a00 * o.a00 + a01 * o.a10, a00 * o.a01 + a01 * o.a11,
            a10 * o.a00 + a11 * o.a10, a10 * o.a01 + a11 * o.a11};
  }
  constexpr Mat2 operator+(const Mat2& o) const {
    return {a00 + o.a00, a01 + o.a01, a10 + o.a10, a11 + o.a11};
  }
  constexpr Mat2 operator-(const Mat2& o) const {
    return {a00 - o.a00, a01 - o.a01, a10 - o.a10, a11 - o.a11};
  }
  constexpr Mat2 transposed() const { return {a00, a10, a01, a11}; }
  constexpr float det() const { return a00 * a11 - a01 * a10; }
};

constexpr bool is_finite(const Mat2& A) {
  return is_finite(A.a00) && is_finite(A.a01) && is_finite(A.a10) && is_finite(A.a11);
}

// Smallest |det| that solve2()/inverse2() accept, relative to the squared
// largest entry: below it the matrix is treated as singular. 1e-6 keeps the
// solution's relative error within about 1e-7/1e-6 = 10 % in float; the
// paper's inertia matrices have |det|/max^2 of about 0.1 and above.
constexpr float kSingularRelDet = 1e-6f;

// Solves A x = b in closed form (Cramer's rule). Returns false, leaving `x`
// untouched, when A or b is not finite or |det A| is tiny relative to A's
// scale (the PX4 matrix::inv convention: the caller decides what to do).
bool solve2(const Mat2& A, const Vec2& b, Vec2& x);

// Inverse of A; same contract as solve2().
bool inverse2(const Mat2& A, Mat2& inv);

}  // namespace ftsmc
