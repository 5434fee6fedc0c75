#include "ftsmc/motion/waypoints.hpp"

namespace ftsmc::motion {

const char* to_string(WaypointRefusal r) {
  switch (r) {
    case WaypointRefusal::kNone: return "none";
    case WaypointRefusal::kNonFinite: return "the point is not finite";
    case WaypointRefusal::kQueueFull: return "the waypoint queue is full";
    case WaypointRefusal::kOutOfTimeOrder: return "the point's time is not after the last point and now";
    case WaypointRefusal::kTooClose: return "the point is less than 5 ms after the last point";
    case WaypointRefusal::kOutsideJointLimits: return "the point is outside the joint limits";
    case WaypointRefusal::kTimeTooLarge: return "the point's time is beyond 1000 s";
    case WaypointRefusal::kMalformedFrame: return "the waypoint frame is not 8 data bytes";
  }
  return "unknown";
}

void hermite5(float h, float p0, float v0, float a0, float p1, float v1, float a1, float (&c)[6]) {
  const float dp = p1 - p0;
  const float hv0 = h * v0, hv1 = h * v1;
  const float h2a0 = 0.5f * h * h * a0, h2a1 = 0.5f * h * h * a1;
  c[0] = p0;
  c[1] = hv0;
  c[2] = h2a0;
  c[3] = 10.0f * dp - 6.0f * hv0 - 4.0f * hv1 - 3.0f * h2a0 + h2a1;
  c[4] = -15.0f * dp + 8.0f * hv0 + 7.0f * hv1 + 3.0f * h2a0 - 2.0f * h2a1;
  c[5] = 6.0f * dp - 3.0f * hv0 - 3.0f * hv1 - h2a0 + h2a1;
}

void WaypointReference::clear() {
  head_ = 0;
  count_ = 0;
  last_t_s_ = 0.0f;
  start(end_.q_rad);
}

void WaypointReference::start(const Vec2& pose_rad) {
  in_segment_ = false;
  end_ = Waypoint{0.0f, pose_rad};
  end_v_ = Vec2{};
  end_a_ = Vec2{};
  end_at_rest_ = true;
  now_s_ = 0.0f;
  underflow_ = false;
}

WaypointRefusal WaypointReference::push(const Limits& lim, const Waypoint& w) {
  if (!is_finite(w.t_s) || !is_finite(w.q_rad)) return WaypointRefusal::kNonFinite;
  if (w.t_s > law::kMaxTf_s) return WaypointRefusal::kTimeTooLarge;
  const float after = last_t_s_ > now_s_ ? last_t_s_ : now_s_;
  if (!(w.t_s > after)) return WaypointRefusal::kOutOfTimeOrder;
  if (w.t_s - after < kMinWaypointSpacing_s) return WaypointRefusal::kTooClose;
  if (!inside(lim, w.q_rad)) return WaypointRefusal::kOutsideJointLimits;
  if (count_ >= kWaypointCapacity) {
    ++overflows_;
    return WaypointRefusal::kQueueFull;
  }
  q_[(head_ + count_) % kWaypointCapacity] = w;
  ++count_;
  last_t_s_ = w.t_s;
  return WaypointRefusal::kNone;
}

void WaypointReference::enter_next() {
  // From rest the segment starts now (the rest lasted until this update);
  // from a moving knot exactly at it.
  const float t0 = end_at_rest_ && now_s_ > end_.t_s ? now_s_ : end_.t_s;
  const Waypoint p = at(0);
  head_ = (head_ + 1) % kWaypointCapacity;
  --count_;
  // A point reached late (the updates stopped for longer than it was ahead)
  // gets the shortest segment instead of a negative one.
  float h = p.t_s - t0;
  if (h < kMinWaypointSpacing_s) h = kMinWaypointSpacing_s;
  Vec2 v1, a1;
  end_at_rest_ = count_ == 0;
  if (count_ > 0) {
    const Waypoint& s = at(0);
    const float h1 = s.t_s - p.t_s;
    for (int i = 0; i < 2; ++i) {
      const float s0 = (p.q_rad[i] - end_.q_rad[i]) / h;
      const float s1 = (s.q_rad[i] - p.q_rad[i]) / h1;
      v1[i] = (h * s1 + h1 * s0) / (h + h1);
      a1[i] = 2.0f * (s1 - s0) / (h + h1);
    }
  }
  seg_.t0_s = t0;
  seg_.h_s = h;
  seg_.inv_h = 1.0f / h;
  for (int i = 0; i < 2; ++i) {
    hermite5(h, end_.q_rad[i], end_v_[i], end_a_[i], p.q_rad[i], v1[i], a1[i], seg_.c[i]);
  }
  end_ = Waypoint{t0 + h, p.q_rad};
  end_v_ = v1;
  end_a_ = a1;
  in_segment_ = true;
  underflow_ = false;
}

void WaypointReference::update(float t_s) {
  now_s_ = t_s;
  for (;;) {
    if (in_segment_ && t_s >= seg_.t0_s + seg_.h_s) in_segment_ = false;
    if (in_segment_) return;
    if (count_ == 0) {
      if (!underflow_) {
        underflow_ = true;
        ++underflows_;
      }
      return;
    }
    enter_next();
  }
}

RefSample WaypointReference::sample(float t_s) const {
  if (!in_segment_) return {end_.q_rad, {}, {}};
  float s = (t_s - seg_.t0_s) * seg_.inv_h;
  s = s < 0.0f ? 0.0f : (s > 1.0f ? 1.0f : s);
  RefSample r;
  for (int i = 0; i < 2; ++i) {
    const float* c = seg_.c[i];
    r.q_rad[i] = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    r.dq_radps[i] = (c[1] + s * (2.0f * c[2] + s * (3.0f * c[3] + s * (4.0f * c[4] + s * 5.0f * c[5])))) * seg_.inv_h;
    r.ddq_radps2[i] = (2.0f * c[2] + s * (6.0f * c[3] + s * (12.0f * c[4] + s * 20.0f * c[5]))) * seg_.inv_h * seg_.inv_h;
  }
  return r;
}

}  // namespace ftsmc::motion
