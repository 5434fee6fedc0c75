// task::Cycle alone: values in, command and fault out, no port, no clock.
// The oracle is the law's own API (law::arm, law::step) called on the same
// inputs, and the rules of feedback_check.hpp written out as numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>

#include "ftsmc/task/cycle.hpp"

using namespace ftsmc;
using namespace ftsmc::task;

namespace {

constexpr float kDt_s = 1e-3f;
constexpr float kLsb_rad = 1e-4f;

CycleLimits limits(float torque_limit_Nm = 300.0f) {
  CycleLimits lim;
  lim.feedback = FeedbackLimits{law::kPaperParams.max_abs_velocity_radps, kDt_s, kLsb_rad};
  lim.torque_limit_Nm = torque_limit_Nm;
  return lim;
}

// Cycle k near the paper's reference at t = k dt (a small tracking error).
CycleInput input(uint32_t k, const PaperReference& ref) {
  CycleInput in;
  in.k = k;
  in.t_s = static_cast<float>(k) * kDt_s;
  const RefSample r = ref.sample(in.t_s);
  in.m.q_rad = Vec2{r.q_rad[0] + 0.05f, r.q_rad[1] - 0.03f};
  in.m.dq_radps = r.dq_radps;
  return in;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(CycleTest, CyclesGiveTheTorqueOfTheLawArmedOnTheFirstCycle) {
  const law::Params& p = law::kPaperParams;
  const PaperReference ref;
  Cycle cycle(p);
  cycle.reset(limits());
  law::State oracle;
  CycleOutput out;
  for (uint32_t k = 0; k < 3; ++k) {
    const CycleInput in = input(k, ref);
    cycle.step(in, ref, out);
    const RefSample r = ref.sample(in.t_s);
    if (k == 0) {
      ASSERT_EQ(law::arm(p, oracle, in.m, r), law::Fault::kNone);
    }
    const law::Command want = law::step(p, oracle, in.t_s, in.m, r);
    ASSERT_EQ(out.fault, TaskFault::kNone) << k;
    ASSERT_EQ(out.cmd.phase, want.phase);
    for (int i = 0; i < kDrives; ++i) {
      // The same function on the same inputs: bit for bit, no tolerance.
      EXPECT_TRUE(same_bits(out.cmd.torque_Nm[i], want.torque_Nm[i])) << k << " " << i;
      EXPECT_TRUE(same_bits(out.torque_Nm[i], want.torque_Nm[i])) << k << " " << i;
      EXPECT_NE(out.torque_Nm[i], 0.0f);  // the case commands something
    }
  }
  EXPECT_TRUE(cycle.armed());
}

TEST(CycleTest, ADriveNotOperationEnabledFaultsBeforeTheLawRuns) {
  const PaperReference ref;
  Cycle cycle(law::kPaperParams);
  cycle.reset(limits());
  CycleInput in = input(0, ref);
  in.statusword[1] = 0x0023;  // switched on, not operation enabled
  CycleOutput out;
  cycle.step(in, ref, out);
  EXPECT_EQ(out.fault, TaskFault::kDriveLeftOperationEnabled);
  EXPECT_EQ(out.drive, 1);
  EXPECT_EQ(out.detail, 0x0023u);
  EXPECT_EQ(out.torque_Nm[0], 0.0f);
  EXPECT_EQ(out.torque_Nm[1], 0.0f);
  EXPECT_FALSE(cycle.armed());  // the law never saw this cycle
}

// The jump bound of feedback_check.hpp: 2 v_max dt periods + one count.
// Steps of 0.1 % of it on either side of the bound: far above float
// rounding of the subtraction (the positions are about 1.5 rad, an ulp is
// 1.2e-7 rad against a bound of 0.2 rad) and far below the bound itself.
TEST(CycleTest, APositionJumpIsImplausibleJustAboveTwiceTheSpeedLimitOverTheElapsedPeriods) {
  const PaperReference ref;
  const float v = law::kPaperParams.max_abs_velocity_radps;
  for (uint32_t gap = 1; gap <= 3; gap += 2) {  // a cycle missed in between doubles the allowance
    const float bound = 2.0f * v * kDt_s * static_cast<float>(gap) + kLsb_rad;
    for (const float factor : {0.999f, 1.001f}) {
      Cycle cycle(law::kPaperParams);
      cycle.reset(limits());
      CycleOutput out;
      const CycleInput in0 = input(0, ref);
      cycle.step(in0, ref, out);
      ASSERT_EQ(out.fault, TaskFault::kNone);
      CycleInput in = in0;
      in.k = gap;
      in.t_s = static_cast<float>(gap) * kDt_s;
      in.m.q_rad[0] = in0.m.q_rad[0] + factor * bound;
      cycle.step(in, ref, out);
      if (factor < 1.0f) {
        EXPECT_EQ(out.fault, TaskFault::kNone) << gap;
      } else {
        EXPECT_EQ(out.fault, TaskFault::kImplausibleFeedback) << gap;
        EXPECT_EQ(out.drive, 0);
        EXPECT_EQ(out.detail, static_cast<uint32_t>(FeedbackVerdict::kJump));
        EXPECT_EQ(out.torque_Nm[0], 0.0f);
      }
    }
  }
}

TEST(CycleTest, AFrameOutsideACycleIsAllowedOnePeriodMoreThanTheCycle) {
  const PaperReference ref;
  Cycle cycle(law::kPaperParams);
  cycle.reset(limits());
  CycleOutput out;
  const CycleInput in0 = input(0, ref);
  cycle.step(in0, ref, out);
  ASSERT_EQ(out.fault, TaskFault::kNone);
  const float v = law::kPaperParams.max_abs_velocity_radps;
  // Received while cycle 1 is current: 1 + 1 periods since cycle 0.
  const float bound = 2.0f * v * kDt_s * 2.0f + kLsb_rad;
  EXPECT_EQ(cycle.check_arrival(0, in0.m.q_rad[0] + 0.999f * bound, 0.0f, 1).verdict,
            FeedbackVerdict::kOk);
  const FeedbackCheck far = cycle.check_arrival(1, in0.m.q_rad[1] - 1.001f * bound, 0.0f, 1);
  EXPECT_EQ(far.verdict, FeedbackVerdict::kJump);
  EXPECT_EQ(far.drive, 1);
  EXPECT_EQ(cycle.check_arrival(0, in0.m.q_rad[0], 1.001f * v, 1).verdict, FeedbackVerdict::kSpeed);
}

TEST(CycleTest, TheGuardClampsTheLawsTorqueToTheLimitAndKeepsItsSign) {
  const PaperReference ref;
  Cycle cycle(law::kPaperParams);
  const float limit_Nm = 0.5f;
  cycle.reset(limits(limit_Nm));
  CycleOutput out;
  cycle.step(input(0, ref), ref, out);
  ASSERT_EQ(out.fault, TaskFault::kNone);
  for (int i = 0; i < kDrives; ++i) {
    ASSERT_GT(std::fabs(out.cmd.torque_Nm[i]), limit_Nm) << "the case must exceed the limit";
    EXPECT_EQ(out.torque_Nm[i], out.cmd.torque_Nm[i] > 0.0f ? limit_Nm : -limit_Nm) << i;
  }
}

TEST(CycleTest, AFailedArmingIsReportedOnTheFirstCycleAndNotRetried) {
  const PaperReference ref;
  Cycle cycle(law::kPaperParams);
  cycle.reset(limits());
  CycleInput in = input(0, ref);
  // 12 rad from the reference: beyond max_abs_error_rad (10 rad), and no jump
  // check yet (nothing accepted before the first cycle).
  in.m.q_rad[0] += 12.0f;
  law::State oracle;
  const law::Fault arm_fault = law::arm(law::kPaperParams, oracle, in.m, ref.sample(0.0f));
  ASSERT_NE(arm_fault, law::Fault::kNone);
  CycleOutput out;
  cycle.step(in, ref, out);
  EXPECT_EQ(out.fault, TaskFault::kLawFault);
  EXPECT_EQ(out.drive, -1);
  EXPECT_EQ(out.detail, static_cast<uint32_t>(arm_fault));
  // The next cycle is plausible (no jump check: never armed) and valid,
  // but the law stays disarmed.
  CycleInput next = input(1, ref);
  cycle.step(next, ref, out);
  EXPECT_EQ(out.fault, TaskFault::kLawFault);
  EXPECT_EQ(out.detail, static_cast<uint32_t>(law::Fault::kNotArmed));
  EXPECT_EQ(out.torque_Nm[0], 0.0f);
  EXPECT_FALSE(cycle.armed());
}

TEST(CycleTest, ResetDisarmsAndForgetsTheLastAcceptedPosition) {
  const PaperReference ref;
  Cycle cycle(law::kPaperParams);
  cycle.reset(limits());
  CycleOutput out;
  cycle.step(input(0, ref), ref, out);
  ASSERT_TRUE(cycle.armed());
  cycle.reset(limits());
  EXPECT_FALSE(cycle.armed());
  // A first cycle far from the previous run's position: no jump fault.
  CycleInput in = input(0, ref);
  in.m.q_rad[0] += 1.0f;
  cycle.step(in, ref, out);
  EXPECT_EQ(out.fault, TaskFault::kNone);
  EXPECT_TRUE(cycle.armed());
}

}  // namespace
