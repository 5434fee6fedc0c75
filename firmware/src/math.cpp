#include "ftsmc/math.hpp"

namespace ftsmc {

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
