// The motion supervisor (firmware/include/ftsmc/motion/supervisor.hpp) in
// closed loop with the nominal arm (host_sim's plant, double RK4): every
// command's transitions, arrival and deadline miss, re-targeting and fault
// reset through law::step, refusals that change nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ftsmc/motion/supervisor.hpp"
#include "motion_rig.hpp"

namespace ftsmc::motion {
namespace {

using testing::check_cycles;
using testing::Rig;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(MotionSupervisorTest, ValidateNamesTheLawTheLimitsThePeriodAndTheSlice) {
  Params p;
  EXPECT_EQ(validate(p), ParamsStatus::kOk);
  p.law.v = -1.0f;
  EXPECT_EQ(validate(p), ParamsStatus::kLawInvalid);
  p = Params{};
  p.limits.torque_limit_Nm = kNaN;
  EXPECT_EQ(validate(p), ParamsStatus::kLimitsInvalid);
  for (float T : {0.0f, -1e-3f, 0.5f * kMinPeriod_s, 0.2f, kNaN}) {
    p = Params{};
    p.period_s = T;
    EXPECT_EQ(validate(p), ParamsStatus::kPeriodInvalid) << T;
  }
  for (int32_t n : {-1, AdmissionChecker::kSamples + 2}) {
    p = Params{};
    p.check_samples_per_cycle = n;
    EXPECT_EQ(validate(p), ParamsStatus::kSliceInvalid) << n;
  }
  p = Params{};
  p.check_samples_per_cycle = 0;
  EXPECT_EQ(validate(p), ParamsStatus::kOk);
}

TEST(MotionSupervisorTest, TheFirstStepArmsOnTheMeasuredPoseAndHoldsIt) {
  Rig r;
  const Output o = r.cycle();
  EXPECT_EQ(o.state, MotionState::kHolding);
  EXPECT_TRUE(o.arm);
  EXPECT_TRUE(o.torque_enabled);
  EXPECT_EQ(r.s.reference.pose_rad[0], 0.2f);
  EXPECT_EQ(r.s.reference.pose_rad[1], -0.3f);
  EXPECT_FALSE(r.cycle().arm);
}

// The law time since arming saturates at kMaxLawCycles periods instead of
// wrapping with the 32-bit cycle index (49.7 days at 1 kHz): without the
// saturation the step after the wrap would see t = 5 periods, the TVSMC
// of an arming made days before. Short differences across the wrap stay
// exact (an arming 3 cycles before the wrap is 5 periods old 2 cycles
// after it).
TEST(MotionSupervisorTest, TheLawTimeOfALongHoldSaturatesAndNeverWrapsBackBeforeTf) {
  Params p;
  State s;
  Input in;
  in.m.q_rad = {0.2f, -0.3f};
  in.k = 0;
  ASSERT_TRUE(step(p, s, in).arm);
  float last = 0.0f;
  for (uint32_t k : {kMaxLawCycles - 1u, kMaxLawCycles, kMaxLawCycles + 10u, 0xFFFFFFFFu, 5u, 6u}) {
    in.k = k;
    const Output o = step(p, s, in);
    EXPECT_EQ(o.state, MotionState::kHolding) << k;
    EXPECT_FALSE(o.arm) << k;
    EXPECT_GE(o.law_t_s, last) << k;
    EXPECT_LE(o.law_t_s, static_cast<float>(kMaxLawCycles) * p.period_s) << k;
    EXPECT_GT(o.law_t_s, p.law.tf_s) << k;
    last = o.law_t_s;
  }
  State w;
  in.k = 0xFFFFFFFDu;
  ASSERT_TRUE(step(p, w, in).arm);
  in.k = 2u;
  EXPECT_EQ(step(p, w, in).law_t_s, 5.0f * p.period_s);
}

// Admission runs over check_cycles() cycles while the hold goes on; the
// move then activates (re-arm, tf = D), counts down to tf and, on the
// nominal arm without disturbance, arrives within the 0.01 rad tolerance
// (the law's residual at tf is of the order of eps = 1e-3 rad).
TEST(MotionSupervisorTest, AnAdmittedMoveActivatesAfterItsCheckCountsDownAndArrives) {
  Rig r;
  r.cycle();
  Output o = r.command(Command::kMove, {0.6f, 0.1f}, 1.0f);
  EXPECT_EQ(o.refusal, CommandRefusal::kNone);
  EXPECT_TRUE(o.check_pending);
  int n = 1;
  while (o.check_pending) {
    EXPECT_EQ(o.state, MotionState::kHolding);
    o = r.cycle();
    ++n;
  }
  EXPECT_EQ(n, check_cycles(r.p));
  EXPECT_EQ(o.state, MotionState::kMoving);
  EXPECT_TRUE(o.arm);
  EXPECT_EQ(o.law_params->tf_s, 1.0f);
  EXPECT_EQ(o.time_to_tf_s, 1.0f);
  const Output o2 = r.cycle();
  EXPECT_NEAR(o2.time_to_tf_s, 1.0f - r.p.period_s, 1e-6f);
  o = r.run(997);
  EXPECT_EQ(o.state, MotionState::kMoving);
  o = r.run(1);  // law time 0.999 s
  EXPECT_EQ(o.state, MotionState::kMoving);
  o = r.run(1);  // law time 1.0 s: tf
  EXPECT_EQ(o.state, MotionState::kArrived);
  EXPECT_EQ(o.time_to_tf_s, 0.0f);
  EXPECT_LE(max_abs(o.e_at_tf_rad), r.p.limits.arrival_tolerance_rad);
  EXPECT_GT(max_abs(o.e_at_tf_rad), 0.0f);
  EXPECT_EQ(r.run(100).state, MotionState::kArrived);
}

// On the paper's true arm (masses 0.5 / 0.8 kg against the nominal 0.3 /
// 0.5, with u_d) the law at v = 5 does not keep S1 = 0: the error at tf is
// well above 1e-4 rad, so that tolerance is missed.
// With no samples in the cycle (the MCU's setting) the check advances only
// through advance_admission() (the idle loop), and the next step activates.
TEST(MotionSupervisorTest, AnAdmissionCheckRunOutsideTheCycleActivatesAtTheNextStep) {
  Rig r;
  r.p.check_samples_per_cycle = 0;
  r.cycle();
  Output o = r.command(Command::kMove, {0.6f, 0.1f}, 1.0f);
  ASSERT_TRUE(o.check_pending);
  o = r.run(50);
  EXPECT_TRUE(o.check_pending);  // nothing advanced it
  EXPECT_EQ(r.s.checker.samples_done(), 0);
  EXPECT_EQ(advance_admission(r.s, 100), CheckStatus::kPending);
  EXPECT_EQ(r.s.checker.samples_done(), 100);
  EXPECT_EQ(advance_admission(r.s, 1000), CheckStatus::kAccepted);
  EXPECT_EQ(r.s.state, MotionState::kHolding);
  o = r.cycle();
  EXPECT_EQ(o.state, MotionState::kMoving);
  EXPECT_TRUE(o.arm);
  EXPECT_FALSE(o.check_pending);
}

TEST(MotionSupervisorTest, AMoveThatMissesItsToleranceReportsDeadlineMissedWithTheErrorAtTf) {
  Rig r({0.2f, -0.3f}, plant::TwoLinkPlant::Params::from(kPaperTrueModel, true));
  r.p.limits.arrival_tolerance_rad = 1e-4f;
  r.cycle();
  ASSERT_EQ(r.command(Command::kMove, {0.6f, 0.1f}, 1.0f).refusal, CommandRefusal::kNone);
  r.run(check_cycles(r.p) - 1 + 999);
  ASSERT_EQ(r.s.state, MotionState::kMoving);
  const law::Measurement at_tf = r.measure();
  const Output o = r.cycle();
  EXPECT_EQ(o.state, MotionState::kDeadlineMissed);
  EXPECT_EQ(o.e_at_tf_rad[0], at_tf.q_rad[0] - 0.6f);
  EXPECT_EQ(o.e_at_tf_rad[1], at_tf.q_rad[1] - 0.1f);
}

// A move during a move re-arms from the state measured at its activation.
// The torque right after the re-arm is the nominal torque of the new ideal
// motion's start (S1(0) = 0: no switching term), which a checker begun from
// that state computes as its first sample; the step is the difference of
// the torque before and that one, so at most |u_before| + |u_after|, each
// within the torque limit (the old through the old admission, the new one
// checked here).
TEST(MotionSupervisorTest, ReTargetingMidMoveReArmsFromTheMeasuredStateWithABoundedTorqueStep) {
  Rig r;
  r.cycle();
  r.command(Command::kMove, {0.6f, 0.1f}, 1.0f);
  r.run(check_cycles(r.p) - 1 + 300);
  ASSERT_EQ(r.s.state, MotionState::kMoving);
  Output o = r.command(Command::kMove, {0.3f, 0.3f}, 1.2f);
  ASSERT_TRUE(o.check_pending);
  law::Command before;
  law::Measurement at_activation;
  while (o.check_pending) {
    EXPECT_EQ(o.state, MotionState::kMoving);
    before = r.last;
    at_activation = r.measure();
    o = r.cycle();
  }
  ASSERT_TRUE(o.arm);
  ASSERT_EQ(o.state, MotionState::kMoving);
  EXPECT_EQ(o.law_params->tf_s, 1.2f);
  AdmissionChecker fresh;
  ASSERT_EQ(fresh.begin(r.p.limits, r.p.law, {{0.3f, 0.3f}, 1.2f}, at_activation), MoveRefusal::kNone);
  fresh.advance(1);
  const Vec2 u_after = r.last.torque_Nm;
  for (int i = 0; i < 2; ++i) {
    // Float rounding of two computations of the same torque (see motion_move_test).
    EXPECT_NEAR(u_after[i], fresh.first_sample_Nm()[i], 1e-3f * (1.0f + abs_f(u_after[i])));
    const float step_Nm = abs_f(u_after[i] - before.torque_Nm[i]);
    EXPECT_LE(step_Nm, abs_f(before.torque_Nm[i]) + abs_f(u_after[i]));
    EXPECT_LE(abs_f(u_after[i]), r.p.limits.torque_limit_Nm);
    EXPECT_GT(step_Nm, 0.1f);  // the re-arm does change the torque
  }
}

TEST(MotionSupervisorTest, HoldDuringAMoveHoldsTheMeasuredPoseWithTheConfiguredLaw) {
  Rig r;
  r.cycle();
  r.command(Command::kMove, {0.6f, 0.1f}, 1.0f);
  r.run(check_cycles(r.p) + 200);
  ASSERT_EQ(r.s.state, MotionState::kMoving);
  const law::Measurement m = r.measure();
  const Output o = r.command(Command::kHold);
  EXPECT_EQ(o.state, MotionState::kHolding);
  EXPECT_TRUE(o.arm);
  EXPECT_EQ(r.s.reference.pose_rad[0], m.q_rad[0]);
  EXPECT_EQ(r.s.reference.pose_rad[1], m.q_rad[1]);
  EXPECT_TRUE(law::same_params(*o.law_params, r.p.law));
}

TEST(MotionSupervisorTest, StopTurnsTorqueOffWithoutAFaultAndHoldResumesAtTheMeasuredPose) {
  Rig r;
  r.cycle();
  Output o = r.command(Command::kStop);
  EXPECT_EQ(o.state, MotionState::kStopped);
  EXPECT_TRUE(o.quick_stop);
  EXPECT_FALSE(o.torque_enabled);
  EXPECT_EQ(o.fault_code, 0u);
  EXPECT_EQ(r.command(Command::kMove, {0.1f, 0.1f}, 1.0f).refusal, CommandRefusal::kNotAllowedInState);
  r.run(50);  // falls without torque
  const law::Measurement m = r.measure();
  o = r.command(Command::kHold);
  EXPECT_EQ(o.state, MotionState::kHolding);
  EXPECT_TRUE(o.arm);
  EXPECT_EQ(r.s.reference.pose_rad[0], m.q_rad[0]);
}

// After a fault the torque is off; the reset re-arms the hold on the
// measured pose. With e = 0 the law's first torque is
//   M0 a0 + C0 dq + G0,  a0 = -dq ((n - 1) / tf + 2 / T)
// (S1(0) = 0; alpha'(0) = 2 tf dq / T): G0(q) at rest, and no larger than
// |M0 a0 + C0 dq| above it when moving. Checked through law::step.
TEST(MotionSupervisorTest, AFaultLatchesCodeAndNodeAndResetHoldsTheMeasuredPoseWithoutAJump) {
  Rig r;
  r.cycle();
  r.fault_code = 3;
  r.fault_node = 2;
  Output o = r.cycle();
  EXPECT_EQ(o.state, MotionState::kFaulted);
  EXPECT_EQ(o.fault_code, 3u);
  EXPECT_EQ(o.fault_node, 2);
  EXPECT_FALSE(o.torque_enabled);
  r.fault_code = 0;
  r.fault_node = -1;
  EXPECT_EQ(r.cycle().state, MotionState::kFaulted);  // latched
  EXPECT_EQ(r.command(Command::kMove, {0.1f, 0.1f}, 1.0f).refusal, CommandRefusal::kNotAllowedInState);
  EXPECT_EQ(r.command(Command::kHold).refusal, CommandRefusal::kNotAllowedInState);
  r.run(20);
  const law::Measurement m = r.measure();
  ASSERT_GT(max_abs(m.dq_radps), 0.01f);  // falling
  o = r.command(Command::kFaultReset);
  EXPECT_EQ(o.state, MotionState::kHolding);
  EXPECT_TRUE(o.arm);
  EXPECT_EQ(o.fault_code, 0u);
  const law::Params& lp = r.p.law;
  const float k = (lp.n - 1.0f) / lp.tf_s + 2.0f / lp.T_s;
  const Vec2 a0{-m.dq_radps[0] * k, -m.dq_radps[1] * k};
  const Vec2 expect = law::nominal_torque(law::nominal_constants(lp.nominal), m.q_rad, m.dq_radps, a0);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(r.last.torque_Nm[i], expect[i], 1e-4f * (1.0f + abs_f(expect[i])));
  EXPECT_EQ(r.command(Command::kFaultReset).refusal, CommandRefusal::kNotAllowedInState);
}

// Catches: a fault before the first hold that arms the law anyway (the
// control task's walk after a fault reset faults with the supervisor idle),
// a stop while faulted that replaces the fault (0x2001 would lose it and a
// hold from stopped would bypass the fault reset).
TEST(MotionSupervisorTest, AFaultBeforeTheFirstHoldLatchesWithoutArmingAndAStopWhileFaultedIsRefused) {
  Rig r;
  r.fault_code = 9;
  r.fault_node = 1;
  Output o = r.cycle();
  EXPECT_EQ(o.state, MotionState::kFaulted);
  EXPECT_FALSE(o.arm);
  EXPECT_FALSE(o.torque_enabled);
  EXPECT_EQ(o.fault_code, 9u);
  EXPECT_EQ(o.fault_node, 1);
  r.fault_code = 0;
  r.fault_node = -1;
  o = r.command(Command::kStop);
  EXPECT_EQ(o.refusal, CommandRefusal::kNotAllowedInState);
  EXPECT_EQ(o.state, MotionState::kFaulted);
  EXPECT_EQ(o.fault_code, 9u);
  o = r.command(Command::kFaultReset);
  EXPECT_EQ(o.state, MotionState::kHolding);
  EXPECT_TRUE(o.arm);
}

TEST(MotionSupervisorTest, MalformedCommandsAreRefusedWithTheirCodeAndChangeNothing) {
  Rig r;
  r.cycle();
  r.command(Command::kMove, {0.6f, 0.1f}, 1.0f);
  r.run(5);  // a check pending
  const State before = r.s;
  const struct {
    CommandFrame f;
    CommandRefusal want;
  } cases[] = {{{6, {0.1f, 0.1f}, 1.0f}, CommandRefusal::kUnknownCommand},
               {{0xFFFF, {0.1f, 0.1f}, 1.0f}, CommandRefusal::kUnknownCommand},
               {{1, {kNaN, 0.1f}, 1.0f}, CommandRefusal::kNonFiniteValue},
               {{1, {0.1f, 0.1f}, std::numeric_limits<float>::infinity()}, CommandRefusal::kNonFiniteValue},
               {{1, {0.1f, 9.0f}, 1.0f}, CommandRefusal::kMoveRefused},
               {{1, {0.1f, 0.1f}, 100.0f}, CommandRefusal::kMoveRefused},
               {{4, {}, 0.0f}, CommandRefusal::kNotAllowedInState}};
  for (const auto& c : cases) {
    r.s = before;
    Input in;
    in.k = r.k;
    in.m = r.measure();
    in.has_command = true;
    in.command = c.f;
    State s = before;
    const Output o = step(r.p, s, in);
    EXPECT_EQ(o.refusal, c.want) << c.f.controlword;
    EXPECT_FALSE(o.arm);
    EXPECT_EQ(s.state, before.state);
    EXPECT_EQ(s.check_pending, before.check_pending);
    EXPECT_EQ(s.checker.request().q_target_rad[0], 0.6f);  // the pending check goes on
    EXPECT_EQ(s.k_arm, before.k_arm);
    EXPECT_EQ(s.reference.pose_rad[0], before.reference.pose_rad[0]);
    EXPECT_TRUE(law::same_params(s.active, before.active));
  }
  Input in;
  in.m = r.measure();
  in.k = r.k;
  in.has_command = true;
  in.command = {1, {0.1f, 9.0f}, 1.0f};
  State s = before;
  const Output o = step(r.p, s, in);
  EXPECT_EQ(o.move_refusal, MoveRefusal::kTargetOutsideJointLimits);
  EXPECT_EQ(o.move_detail, 1u | kDetailAboveMax);
}

TEST(MotionSupervisorTest, ConfigurationWritesAreRefusedWhileMovingAndReArmTheHoldOtherwise) {
  Rig r;
  r.cycle();
  EXPECT_EQ(may_configure(r.s), CommandRefusal::kNone);
  r.command(Command::kMove, {0.6f, 0.1f}, 1.0f);
  EXPECT_EQ(may_configure(r.s), CommandRefusal::kBusyMoving);  // checking
  r.run(check_cycles(r.p));
  ASSERT_EQ(r.s.state, MotionState::kMoving);
  EXPECT_EQ(may_configure(r.s), CommandRefusal::kBusyMoving);
  r.run(1000);
  ASSERT_EQ(r.s.state, MotionState::kArrived);
  EXPECT_EQ(may_configure(r.s), CommandRefusal::kNone);
  r.p.law.v = 7.0f;
  configuration_changed(r.s);
  const Output o = r.cycle();
  EXPECT_TRUE(o.arm);
  EXPECT_EQ(o.state, MotionState::kHolding);
  EXPECT_EQ(o.law_params->v, 7.0f);
  EXPECT_EQ(r.s.reference.pose_rad[0], 0.6f);  // the pose it held
  EXPECT_FALSE(r.cycle().arm);
}

TEST(MotionSupervisorTest, WaypointsStartFollowsTheQueueAndReportsTheUnderflowAtItsEnd) {
  Rig r;
  r.cycle();
  ASSERT_EQ(push_waypoint(r.p, r.s, {0.2f, {0.3f, -0.2f}}), WaypointRefusal::kNone);
  ASSERT_EQ(push_waypoint(r.p, r.s, {0.4f, {0.35f, -0.1f}}), WaypointRefusal::kNone);
  Output o = r.command(Command::kWaypointsStart);
  EXPECT_EQ(o.state, MotionState::kFollowing);
  EXPECT_TRUE(o.arm);
  EXPECT_EQ(may_configure(r.s), CommandRefusal::kBusyMoving);
  o = r.run(200);
  EXPECT_FALSE(o.waypoint_underflow);
  EXPECT_NEAR(r.s.reference.sample(0.2f).q_rad[0], 0.3f, 1e-6f);
  o = r.run(200);
  EXPECT_TRUE(o.waypoint_underflow);
  EXPECT_EQ(r.s.reference.sample(o.law_t_s).q_rad[1], -0.1f);
  // Hold freezes the reference where it is (the last point), waypoints cleared.
  o = r.command(Command::kHold);
  EXPECT_EQ(o.state, MotionState::kHolding);
  EXPECT_EQ(r.s.reference.pose_rad[0], 0.35f);
  EXPECT_EQ(r.s.reference.waypoints.queued(), 0);
}

}  // namespace
}  // namespace ftsmc::motion
