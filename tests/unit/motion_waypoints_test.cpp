// Timed waypoints (firmware/include/ftsmc/motion/waypoints.hpp): the
// quintic's end conditions, C2 continuity across knots, the start and end
// conditions, the queue's refusals, overflow and underflow.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "ftsmc/motion/waypoints.hpp"

namespace ftsmc::motion {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Trace {
  std::vector<float> t;
  std::vector<RefSample> r;
};

// Runs the reference as the cycle does (update, then sample) every dt_s.
Trace play(WaypointReference& w, float until_s, float dt_s) {
  Trace tr;
  for (int k = 0; static_cast<float>(k) * dt_s <= until_s; ++k) {
    const float t = static_cast<float>(k) * dt_s;
    w.update(t);
    tr.t.push_back(t);
    tr.r.push_back(w.sample(t));
  }
  return tr;
}

const Waypoint kPoints[] = {{0.20f, {0.3f, -0.2f}}, {0.35f, {0.5f, 0.1f}}, {0.60f, {0.2f, 0.4f}},
                            {0.70f, {0.25f, 0.3f}}, {1.00f, {-0.3f, 0.0f}}};

TEST(MotionWaypointsTest, QuinticMeetsItsSixEndConditions) {
  float c[6];
  const float h = 0.25f;
  hermite5(h, 0.1f, -0.7f, 3.0f, 0.9f, 1.1f, -2.0f, c);
  auto val = [&](float s) { return c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5])))); };
  auto d1 = [&](float s) { return (c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))) / h; };
  auto d2 = [&](float s) { return (2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))) / (h * h); };
  // Horner's rounding at s = 1: about 2 ulp per term of the sums
  // sum |c_j|, sum j |c_j| / h, sum j (j - 1) |c_j| / h^2 (10 float eps).
  float s0 = 0, s1 = 0, s2 = 0;
  for (int j = 0; j < 6; ++j) {
    s0 += std::fabs(c[j]);
    s1 += static_cast<float>(j) * std::fabs(c[j]) / h;
    s2 += static_cast<float>(j * (j - 1)) * std::fabs(c[j]) / (h * h);
  }
  const float eps = 10 * std::numeric_limits<float>::epsilon();
  EXPECT_FLOAT_EQ(val(0), 0.1f);
  EXPECT_FLOAT_EQ(d1(0), -0.7f);
  EXPECT_FLOAT_EQ(d2(0), 3.0f);
  EXPECT_NEAR(val(1), 0.9f, eps * s0);
  EXPECT_NEAR(d1(1), 1.1f, eps * s1);
  EXPECT_NEAR(d2(1), -2.0f, eps * s2);
}

TEST(MotionWaypointsTest, ReferenceStartsAtThePoseAtRestAndPassesThroughEachPoint) {
  WaypointReference w;
  w.clear();
  const Vec2 pose{0.1f, -0.1f};
  for (const Waypoint& p : kPoints) ASSERT_EQ(w.push(kDefaultLimits, p), WaypointRefusal::kNone);
  w.start(pose);
  w.update(0.0f);
  const RefSample r0 = w.sample(0.0f);
  EXPECT_EQ(r0.q_rad[0], pose[0]);
  EXPECT_EQ(r0.dq_radps[1], 0.0f);
  EXPECT_EQ(r0.ddq_radps2[0], 0.0f);
  const Trace tr = play(w, 1.2f, 0.001f);
  for (const Waypoint& p : kPoints) {
    const auto k = static_cast<size_t>(std::lround(p.t_s / 0.001f));
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(tr.r[k].q_rad[i], p.q_rad[i], 1e-5f) << p.t_s;
  }
}

// Across every knot t_k the one-sided values 1 ms apart differ by at most
// what a C2 curve allows: |dx| <= 2 delta max|x'| (mean value theorem) for
// x = q, q', q'', with max|x'| measured over the whole run (q', q'' and the
// jerk, the last by differences of q'' inside segments, times 1.5 for the
// sampling of those maxima), plus 1e-4 of float rounding of q'' (c_j / h^2).
// A segment that starts with zero acceleration instead of the knot's jumps
// q'' by the knot acceleration (several rad/s^2 here) and fails.
TEST(MotionWaypointsTest, PositionVelocityAndAccelerationAreContinuousAcrossKnots) {
  WaypointReference w;
  w.clear();
  for (const Waypoint& p : kPoints) ASSERT_EQ(w.push(kDefaultLimits, p), WaypointRefusal::kNone);
  w.start({0.1f, -0.1f});
  const float dt = 1e-4f;
  const Trace tr = play(w, 1.1f, dt);
  float max_dq = 0, max_ddq = 0, max_jerk = 0;
  for (size_t k = 1; k < tr.t.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      max_dq = std::max(max_dq, std::fabs(tr.r[k].dq_radps[i]));
      max_ddq = std::max(max_ddq, std::fabs(tr.r[k].ddq_radps2[i]));
    }
  }
  for (size_t k = 1; k < tr.t.size(); ++k) {
    bool near_knot = false;
    for (const Waypoint& p : kPoints) near_knot = near_knot || std::fabs(tr.t[k] - p.t_s) < 3 * dt;
    if (near_knot) continue;
    for (int i = 0; i < 2; ++i) {
      max_jerk = std::max(max_jerk, std::fabs(tr.r[k].ddq_radps2[i] - tr.r[k - 1].ddq_radps2[i]) / dt);
    }
  }
  ASSERT_GT(max_ddq, 1.0f);
  const float delta = 1e-3f;
  for (const Waypoint& p : kPoints) {
    const auto k = static_cast<size_t>(std::lround(p.t_s / dt));
    const auto m = static_cast<size_t>(std::lround(delta / dt));
    const RefSample& a = tr.r[k - m];
    const RefSample& b = tr.r[k + m];
    for (int i = 0; i < 2; ++i) {
      EXPECT_LE(std::fabs(b.q_rad[i] - a.q_rad[i]), 2 * delta * 1.5f * max_dq) << p.t_s;
      EXPECT_LE(std::fabs(b.dq_radps[i] - a.dq_radps[i]), 2 * delta * 1.5f * max_ddq) << p.t_s;
      EXPECT_LE(std::fabs(b.ddq_radps2[i] - a.ddq_radps2[i]), 2 * delta * 1.5f * max_jerk + 1e-4f)
          << p.t_s << " joint " << i;
    }
  }
}

// Points streamed at 50 Hz while the reference runs, each queued 60 ms
// before its time, so a segment is always entered with its successor
// queued: no underflow until the stream ends, no overflow, every knot
// passed moving. One point, at 0.70 s, is sent only 35 ms ahead, after its
// predecessor's segment was entered without it: that predecessor is reached
// at rest, and the run goes on without an underflow. (Continuity across
// knots: the test above.)
TEST(MotionWaypointsTest, AStreamedSequenceNeverUnderflowsWhileItLastsAndALatePointsPredecessorEndsAtRest) {
  WaypointReference w;
  w.clear();
  w.start({0.0f, 0.3f});
  auto q_of = [](float t) { return Vec2{0.4f * std::sin(3.0f * t), 0.3f * std::cos(2.0f * t)}; };
  const float dt = 1e-3f;
  std::vector<float> knots;
  std::vector<RefSample> r;
  int next = 3;  // the point at next * 20 ms
  for (int k = 0; k <= 1500; ++k) {
    const float t = static_cast<float>(k) * dt;
    for (;;) {
      const float tp = 0.02f * static_cast<float>(next);
      const float ahead = next == 35 ? 0.035f : 0.06f;
      if (next > 60 || tp - t > ahead) break;
      ASSERT_EQ(w.push(kDefaultLimits, {tp, q_of(tp)}), WaypointRefusal::kNone) << tp;
      knots.push_back(tp);
      ++next;
    }
    w.update(t);
    r.push_back(w.sample(t));
    if (t < 1.2f) {
      EXPECT_FALSE(w.underflow()) << t;
    }
  }
  EXPECT_EQ(knots.size(), 58u);
  EXPECT_TRUE(w.underflow());
  EXPECT_EQ(w.overflow_count(), 0u);
  EXPECT_GT(max_abs(r[640].dq_radps), 0.1f);  // a knot passed moving
  EXPECT_LT(max_abs(r[680].dq_radps), 1e-3f);  // the late point's predecessor, at rest
  EXPECT_EQ(w.underflow_count(), 1u);  // the end of the stream only
}

TEST(MotionWaypointsTest, LastPointIsReachedAtRestThenHeldWithAnUnderflow) {
  WaypointReference w;
  w.clear();
  for (const Waypoint& p : kPoints) ASSERT_EQ(w.push(kDefaultLimits, p), WaypointRefusal::kNone);
  w.start({0.1f, -0.1f});
  play(w, 0.999f, 0.001f);
  EXPECT_FALSE(w.underflow());
  // 1 ms before the last point: velocity of order h^2 q'' (at rest at the end).
  const RefSample before = w.sample(0.999f);
  EXPECT_LT(max_abs(before.dq_radps), 0.01f);
  w.update(1.0f);
  EXPECT_TRUE(w.underflow());
  EXPECT_EQ(w.underflow_count(), 1u);
  for (float t : {1.0f, 1.5f, 7.0f}) {
    w.update(t);
    const RefSample r = w.sample(t);
    EXPECT_EQ(r.q_rad[0], kPoints[4].q_rad[0]);
    EXPECT_EQ(r.q_rad[1], kPoints[4].q_rad[1]);
    EXPECT_EQ(max_abs(r.dq_radps), 0.0f);
    EXPECT_EQ(max_abs(r.ddq_radps2), 0.0f);
  }
  EXPECT_EQ(w.underflow_count(), 1u);
  // A point after the underflow starts from the held pose at rest.
  ASSERT_EQ(w.push(kDefaultLimits, {7.5f, {0.0f, 0.2f}}), WaypointRefusal::kNone);
  w.update(7.001f);
  EXPECT_FALSE(w.underflow());
  const RefSample r = w.sample(7.001f);
  EXPECT_NEAR(r.q_rad[0], kPoints[4].q_rad[0], 1e-6f);
  EXPECT_LT(max_abs(r.dq_radps), 1e-5f);
  play(w, 0.0f, 1.0f);  // (no-op: time does not go back)
  w.update(7.5f);
  EXPECT_EQ(w.sample(7.5f).q_rad[1], 0.2f);
  EXPECT_TRUE(w.underflow());
  EXPECT_EQ(w.underflow_count(), 2u);
}

TEST(MotionWaypointsTest, AFullQueueRefusesAndCountsAndEachBadPointHasItsCode) {
  WaypointReference w;
  w.clear();
  for (int i = 0; i < kWaypointCapacity; ++i) {
    ASSERT_EQ(w.push(kDefaultLimits, {0.01f * static_cast<float>(i + 1), {0.0f, 0.0f}}), WaypointRefusal::kNone);
  }
  EXPECT_EQ(w.push(kDefaultLimits, {1.0f, {0.0f, 0.0f}}), WaypointRefusal::kQueueFull);
  EXPECT_EQ(w.push(kDefaultLimits, {1.1f, {0.0f, 0.0f}}), WaypointRefusal::kQueueFull);
  EXPECT_EQ(w.overflow_count(), 2u);
  EXPECT_EQ(w.queued(), kWaypointCapacity);
  w.clear();
  ASSERT_EQ(w.push(kDefaultLimits, {0.5f, {0.0f, 0.0f}}), WaypointRefusal::kNone);
  EXPECT_EQ(w.push(kDefaultLimits, {kNaN, {0.0f, 0.0f}}), WaypointRefusal::kNonFinite);
  EXPECT_EQ(w.push(kDefaultLimits, {0.6f, {0.0f, kNaN}}), WaypointRefusal::kNonFinite);
  EXPECT_EQ(w.push(kDefaultLimits, {0.5f, {0.0f, 0.0f}}), WaypointRefusal::kOutOfTimeOrder);
  EXPECT_EQ(w.push(kDefaultLimits, {0.4f, {0.0f, 0.0f}}), WaypointRefusal::kOutOfTimeOrder);
  EXPECT_EQ(w.push(kDefaultLimits, {0.504f, {0.0f, 0.0f}}), WaypointRefusal::kTooClose);
  EXPECT_EQ(w.push(kDefaultLimits, {0.6f, {3.6f, 0.0f}}), WaypointRefusal::kOutsideJointLimits);
  EXPECT_EQ(w.push(kDefaultLimits, {1000.5f, {0.0f, 0.0f}}), WaypointRefusal::kTimeTooLarge);
  EXPECT_EQ(w.queued(), 1);  // nothing changed
  EXPECT_EQ(w.overflow_count(), 2u);
  // A point in the past of the running reference is out of order too.
  w.start({0.0f, 0.0f});
  w.update(0.55f);
  EXPECT_EQ(w.push(kDefaultLimits, {0.54f, {0.0f, 0.0f}}), WaypointRefusal::kOutOfTimeOrder);
  EXPECT_EQ(w.push(kDefaultLimits, {0.56f, {0.0f, 0.0f}}), WaypointRefusal::kNone);
}

}  // namespace
}  // namespace ftsmc::motion
