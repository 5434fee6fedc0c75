// Plausibility of the drives' feedback before the law sees it: finite, speed
// within the law's limit, and no position jump larger than twice what that
// speed covers in the periods since the last accepted cycle plus one count.
// A pure function: testable alone, no state.
#pragma once

#include <cstdint>

#include "ftsmc/law.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task {

// The detail code of TaskFault::kImplausibleFeedback. Numbered.
enum class FeedbackVerdict : uint8_t {
  kOk = 0,
  kJump = 1,       // position moved more than the speed limit allows
  kSpeed = 2,      // |velocity| above law::Params::max_abs_velocity_radps
  kNonFinite = 3,  // position or velocity NaN/Inf
};

struct FeedbackCheck {
  FeedbackVerdict verdict = FeedbackVerdict::kOk;
  int drive = -1;  // the first offending drive
};

struct FeedbackLimits {
  float max_abs_velocity_radps = 0.0f;
  float dt_s = 0.0f;
  float lsb_rad = 0.0f;  // one encoder count
};

// `periods` = cycles since last_q was accepted; `have_last` = false on the
// first cycle (no jump check).
inline FeedbackCheck check_feedback(const law::Measurement& m, const Vec2& last_q, bool have_last,
                                    uint32_t periods, const FeedbackLimits& lim) {
  FeedbackCheck out;
  const float max_jump =
      2.0f * lim.max_abs_velocity_radps * lim.dt_s * static_cast<float>(periods) + lim.lsb_rad;
  for (int i = 0; i < kDrives; ++i) {
    FeedbackVerdict v = FeedbackVerdict::kOk;
    if (!is_finite(m.q_rad[i]) || !is_finite(m.dq_radps[i])) {
      v = FeedbackVerdict::kNonFinite;
    } else if (abs_f(m.dq_radps[i]) > lim.max_abs_velocity_radps) {
      v = FeedbackVerdict::kSpeed;
    } else if (have_last && abs_f(m.q_rad[i] - last_q[i]) > max_jump) {
      v = FeedbackVerdict::kJump;
    }
    if (v != FeedbackVerdict::kOk) {
      out.verdict = v;
      out.drive = i;
      return out;
    }
  }
  return out;
}

}  // namespace ftsmc::task
