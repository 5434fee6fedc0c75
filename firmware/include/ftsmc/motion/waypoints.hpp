// Timed waypoints: a fixed-capacity queue of (t, q1, q2) and the C2
// reference through them.
//
// Spline: one quintic Hermite segment per pair of consecutive points, fixed
// by the value, velocity and acceleration at both ends. A knot's velocity
// and acceleration are those of the parabola through the knot and its two
// neighbours (non-uniform finite differences):
//   v_i = (h0 s1 + h1 s0) / (h0 + h1),  a_i = 2 (s1 - s0) / (h0 + h1),
//   s0 = (q_i - q_i-1) / h0, s1 = (q_i+1 - q_i) / h1.
// A segment's coefficients are fixed when it is entered: its end knot uses
// its successor if that is queued then, else it ends at rest. The next
// segment starts with the end values of the one before, so q, q' and q'' are
// continuous at every knot (C2), whatever arrives later.
// End conditions: the first segment starts at the start pose (t = 0) with
// zero velocity and acceleration (that pose is the first knot's left
// neighbour); a point with no successor when its segment is entered is
// reached with zero velocity and acceleration; past the last point the
// reference holds it at rest and reports an underflow. A point arriving
// during the underflow starts a new segment from the held pose, at rest, at
// the time of the next update().
#pragma once

#include <cstdint>

#include "ftsmc/motion/limits.hpp"
#include "ftsmc/reference.hpp"

namespace ftsmc::motion {

struct Waypoint {
  float t_s = 0.0f;  // since the waypoint run started
  Vec2 q_rad;
};

// Points closer than this in time are refused: a quintic over a shorter
// segment needs accelerations of order dq / h^2 (100 Hz streams are 10 ms apart).
constexpr float kMinWaypointSpacing_s = 0.005f;

// Why a point is refused. Numbered, never renumbered.
enum class WaypointRefusal : uint8_t {
  kNone = 0,
  kNonFinite = 1,            // t or q has a NaN or Inf
  kQueueFull = 2,            // kWaypointCapacity points already queued (counted)
  kOutOfTimeOrder = 3,       // t not after the last queued point and the current time
  kTooClose = 4,             // t less than kMinWaypointSpacing_s after that
  kOutsideJointLimits = 5,   // q outside a joint range
  kTimeTooLarge = 6,         // t > law::kMaxTf_s (float time resolution)
  kMalformedFrame = 7,       // the carrying frame is no 8-byte data frame (never reaches push())
};

const char* to_string(WaypointRefusal r);

constexpr int32_t kWaypointCapacity = 16;

// One quintic per joint on [t0, t0 + h]: q(s) = sum c_j s^j, s = (t - t0) / h.
struct Segment {
  float t0_s = 0.0f;
  float h_s = 0.0f;
  float inv_h = 0.0f;
  float c[2][6] = {};
};

// Coefficients of the quintic with these end values, velocities and
// accelerations over a segment of length h > 0.
void hermite5(float h_s, float p0, float v0, float a0, float p1, float v1, float a1, float (&c)[6]);

class WaypointReference final : public Reference {
 public:
  // Empties the queue; points pushed afterwards are timed from the next start().
  void clear();
  // Starts a run: rests at `pose` at t = 0, the queued points follow.
  void start(const Vec2& pose_rad);
  // Queues a point; refused points change nothing (a full queue counts).
  WaypointRefusal push(const Limits& lim, const Waypoint& w);
  // Moves to time t (non-decreasing): enters the segments t has reached.
  // Call once per cycle before sample(t).
  void update(float t_s);
  RefSample sample(float t_s) const override;

  int32_t queued() const { return count_; }
  bool underflow() const { return underflow_; }  // past the last point, holding it
  uint32_t overflow_count() const { return overflows_; }
  uint32_t underflow_count() const { return underflows_; }  // entries into the underflow

 private:
  const Waypoint& at(int32_t i) const { return q_[(head_ + i) % kWaypointCapacity]; }
  void enter_next();
  Waypoint q_[kWaypointCapacity];
  int32_t head_ = 0;
  int32_t count_ = 0;
  Segment seg_;
  bool in_segment_ = false;  // false: resting at end_
  Waypoint end_;             // the current segment's end knot (or the rest pose)
  Vec2 end_v_, end_a_;       // its velocity and acceleration
  bool end_at_rest_ = true;  // end_ had no successor when its segment was entered
  float now_s_ = 0.0f;
  float last_t_s_ = 0.0f;    // the last point queued or entered
  bool underflow_ = false;
  uint32_t overflows_ = 0;
  uint32_t underflows_ = 0;
};

}  // namespace ftsmc::motion
