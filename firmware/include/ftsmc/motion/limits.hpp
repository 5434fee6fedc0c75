// What a commanded motion may ask for: joint ranges, the range of move
// durations, the torque the nominal model may need along a move, and the
// error within which a move counts as arrived. One validate(), constexpr,
// used by the admission check, the waypoint queue and the configuration.
#pragma once

#include <cstdint>

#include "ftsmc/law.hpp"
#include "ftsmc/math.hpp"

namespace ftsmc::motion {

struct JointRange {
  float min_rad;
  float max_rad;
};

// Joint bounds are kept within +-kMaxJointBound_rad, so that the largest
// error a move can start with (the width of a range, 2 kMaxJointBound_rad)
// stays within the law's largest error limit (law::kMaxErrorLimit_rad).
constexpr float kMaxJointBound_rad = 10.0f;
// The shortest move: 50 periods at 1 kHz, 5 at 100 Hz. T = kSwitchFraction D
// (move.hpp) is then at least 10 ms.
constexpr float kMinDuration_s = 0.05f;

struct Limits {
  JointRange joint[2] = {{-3.5f, 3.5f}, {-3.5f, 3.5f}};
  float duration_min_s = 0.5f;   // D_min: kMinDuration_s <= D_min <= D_max
  float duration_max_s = 60.0f;  // D_max <= law::kMaxTf_s
  float torque_limit_Nm = 50.0f; // per joint, > 0: the nominal torque a move may need
  float arrival_tolerance_rad = 0.01f;  // |q - q*| at tf, per joint, > 0
};

// Why a Limits is rejected; validate() reports the first failed check in
// this order. Numbered, never renumbered.
enum class LimitsStatus : uint8_t {
  kOk = 0,
  kNonFinite = 1,            // some field is NaN or Inf
  kJointRangeEmpty = 2,      // min_rad < max_rad fails for a joint
  kJointBoundTooLarge = 3,   // |bound| > kMaxJointBound_rad
  kDurationMinTooSmall = 4,  // duration_min_s < kMinDuration_s
  kDurationRangeEmpty = 5,   // duration_min_s > duration_max_s
  kDurationMaxTooLarge = 6,  // duration_max_s > law::kMaxTf_s
  kTorqueLimitNotPositive = 7,
  kToleranceNotPositive = 8,
};

const char* to_string(LimitsStatus s);

__attribute__((noinline)) constexpr LimitsStatus validate(const Limits& l) {
  for (const JointRange& j : l.joint) {
    if (!is_finite(j.min_rad) || !is_finite(j.max_rad)) return LimitsStatus::kNonFinite;
  }
  if (!is_finite(l.duration_min_s) || !is_finite(l.duration_max_s) || !is_finite(l.torque_limit_Nm) ||
      !is_finite(l.arrival_tolerance_rad)) {
    return LimitsStatus::kNonFinite;
  }
  for (const JointRange& j : l.joint) {
    if (!(j.min_rad < j.max_rad)) return LimitsStatus::kJointRangeEmpty;
  }
  for (const JointRange& j : l.joint) {
    if (abs_f(j.min_rad) > kMaxJointBound_rad || abs_f(j.max_rad) > kMaxJointBound_rad) {
      return LimitsStatus::kJointBoundTooLarge;
    }
  }
  if (l.duration_min_s < kMinDuration_s) return LimitsStatus::kDurationMinTooSmall;
  if (l.duration_min_s > l.duration_max_s) return LimitsStatus::kDurationRangeEmpty;
  if (l.duration_max_s > law::kMaxTf_s) return LimitsStatus::kDurationMaxTooLarge;
  if (!(l.torque_limit_Nm > 0.0f)) return LimitsStatus::kTorqueLimitNotPositive;
  if (!(l.arrival_tolerance_rad > 0.0f)) return LimitsStatus::kToleranceNotPositive;
  return LimitsStatus::kOk;
}

constexpr Limits kDefaultLimits{};
static_assert(validate(kDefaultLimits) == LimitsStatus::kOk, "the default limits are valid");

// True if q lies inside the joint ranges (false for NaN).
constexpr bool inside(const Limits& l, const Vec2& q_rad) {
  return q_rad[0] >= l.joint[0].min_rad && q_rad[0] <= l.joint[0].max_rad && q_rad[1] >= l.joint[1].min_rad &&
         q_rad[1] <= l.joint[1].max_rad;
}

}  // namespace ftsmc::motion
