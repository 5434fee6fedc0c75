// One control cycle, without a port or a clock: the feedback values and
// statuswords of both drives and the cycle index in; the guarded torques,
// the law's command and the cycle's fault out. Everything between decoding
// the drives' frames and encoding the commands happens here, in this order:
//   statuswords (both drives still operation enabled?)
//   -> plausibility of the feedback (task/feedback_check.hpp)
//   -> law::arm on the first cycle -> law::step -> output guard.
// ControlTask (the bus), sim::run (ftsmc-sim's loop) and the MCU scenario
// image call it, so the tests that compare them check their transports, not
// copies of the cycle.
//
// Cycle never latches: it reports the cycle's fault and the caller decides
// (the control task latches it and stops; the simulations record the first
// one). The plausibility of a frame that no cycle will use (late, replaced,
// discarded) is checked here too (check_arrival), against the same state.
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/reference.hpp"
#include "ftsmc/task/feedback_check.hpp"
#include "ftsmc/task/output_guard.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task {

// What the cycle checks its inputs and outputs against, fixed for a run.
struct CycleLimits {
  // Plausibility: the law's speed limit, the period and one encoder count.
  FeedbackLimits feedback;
  // Output guard (task/output_guard.hpp): finite, > 0.
  float torque_limit_Nm = 0.0f;
};

// A statusword of a drive in "operation enabled" (CiA 402), for callers
// whose drives have no statusword (the simulations).
constexpr uint16_t kStatuswordOperationEnabled = 0x0027u;
static_assert(canopen::statusword_operation_enabled(kStatuswordOperationEnabled),
              "the constant is what the check accepts");

struct CycleInput {
  uint32_t k = 0;    // cycle index: the jump check's periods since the last accepted cycle
  float t_s = 0.0f;  // law time of cycle k (the caller's time base)
  law::Measurement m;
  uint16_t statusword[kDrives] = {kStatuswordOperationEnabled, kStatuswordOperationEnabled};
};

struct CycleOutput {
  // ref and cmd are the cycle's when fault is kNone or kLawFault; a fault
  // found before the law runs leaves them as they were (no copy of a zero
  // command on the MCU's cycle).
  RefSample ref;
  law::Command cmd;
  Vec2 torque_Nm;  // after the guard; zero whenever fault != kNone
  // kNone, kDriveLeftOperationEnabled (detail: statusword),
  // kImplausibleFeedback (detail: FeedbackVerdict) or kLawFault (detail:
  // law::Fault; law::arm's fault on the first cycle).
  TaskFault fault = TaskFault::kNone;
  int drive = -1;  // the offending drive; -1 when not drive specific
  uint32_t detail = 0;
};

class Cycle {
 public:
  explicit Cycle(const law::Params& law) : law_(law) {}

  // Before the first cycle of a run: disarmed, no accepted feedback yet.
  void reset(const CycleLimits& lim) {
    lim_ = lim;
    reset();
  }
  // The same with the limits already set.
  void reset() {
    law_state_.armed = false;  // law::arm rebuilds the whole state
    started_ = false;
    last_k_ = 0;
  }

  // One cycle. On the first one the law is armed on its feedback; an arming
  // that fails is reported and not retried (the law then answers
  // kNotArmed, as law::step documents). Ref: any Reference; a final class
  // makes the call direct (the MCU's stack bound needs it).
  // Inlined into its caller: the control task's cycle then has one frame
  // above law::step, within the MCU's 512 B stack budget for a poll().
  template <class Ref>
  __attribute__((always_inline)) void step(const CycleInput& in, const Ref& ref, CycleOutput& out) {
    if (!check(in, out)) return;
    // The law part as step_law() has it, but arming on started_ directly: a
    // run-time arm flag costs complete_cycle's frame a stack slot on the
    // MCU (the cycle's stack budget).
    out.ref = ref.sample(in.t_s);
    law::Fault arm_fault = law::Fault::kNone;
    if (!started_) {
      started_ = true;
      arm_fault = law::arm(law_, law_state_, in.m, out.ref);
    }
    out.cmd = law::step(law_, law_state_, in.t_s, in.m, out.ref);
    guard(arm_fault, out);
  }

  // The two halves of step() for a caller that decides between them when
  // and with what the law is armed (service mode: the motion supervisor).
  // check(): statuswords and plausibility; false with the fault in `out`.
  __attribute__((always_inline)) bool check(const CycleInput& in, CycleOutput& out) {
    for (int i = 0; i < kDrives; ++i) {
      if (!canopen::statusword_operation_enabled(in.statusword[i])) {
        report(out, TaskFault::kDriveLeftOperationEnabled, i, in.statusword[i]);
        return false;
      }
    }
    const FeedbackCheck fc = check_feedback(in.m, last_q_, armed(), in.k - last_k_, lim_.feedback);
    if (fc.verdict != FeedbackVerdict::kOk) {
      report(out, TaskFault::kImplausibleFeedback, fc.drive, static_cast<uint32_t>(fc.verdict));
      return false;
    }
    last_q_ = in.m.q_rad;
    last_k_ = in.k;
    return true;
  }
  // step_law(): law::arm with `p` on the reference's sample at t_s when
  // `arm` (t_s is then the arming time), law::step at t_s, the guard.
  template <class Ref>
  __attribute__((always_inline)) void step_law(const law::Measurement& m, const law::Params& p, bool arm,
                                               float t_s, const Ref& ref, CycleOutput& out) {
    out.ref = ref.sample(t_s);
    law::Fault arm_fault = law::Fault::kNone;
    if (arm) arm_fault = law::arm(p, law_state_, m, out.ref);
    out.cmd = law::step(p, law_state_, t_s, m, out.ref);
    guard(arm_fault, out);
  }

  // A feedback frame of drive i that is not part of a complete cycle (late,
  // a replacement, or in a cycle that ended incomplete), received while
  // cycle k is the current one: checked against the last accepted cycle,
  // with one period more (it may be one SYNC stale). Only meaningful once
  // armed (before that there is no accepted position to jump from).
  FeedbackCheck check_arrival(int i, float q_rad, float dq_radps, uint32_t k) const {
    law::Measurement one;
    one.q_rad = last_q_;
    one.q_rad[i] = q_rad;
    one.dq_radps[i] = dq_radps;
    return check_feedback(one, last_q_, true, k - last_k_ + 1u, lim_.feedback);
  }

  bool armed() const { return law_state_.armed; }
  const CycleLimits& limits() const { return lim_; }

 private:
  // After law::step: a fault of the arming or of the step is the cycle's
  // (zero torque), otherwise the command goes through the output guard.
  __attribute__((always_inline)) void guard(law::Fault arm_fault, CycleOutput& out) {
    if (arm_fault != law::Fault::kNone || out.cmd.fault != law::Fault::kNone) {
      const law::Fault f = arm_fault != law::Fault::kNone ? arm_fault : out.cmd.fault;
      report(out, TaskFault::kLawFault, -1, static_cast<uint32_t>(f));
      return;
    }
    out.fault = TaskFault::kNone;
    out.drive = -1;
    out.detail = 0;
    for (int i = 0; i < kDrives; ++i) out.torque_Nm[i] = guard_torque(out.cmd.torque_Nm[i], lim_.torque_limit_Nm);
  }

  static void report(CycleOutput& out, TaskFault f, int drive, uint32_t detail) {
    out.torque_Nm = Vec2{};
    out.fault = f;
    out.drive = drive;
    out.detail = detail;
  }

  const law::Params& law_;
  CycleLimits lim_;
  law::State law_state_;
  Vec2 last_q_;
  uint32_t last_k_ = 0;
  bool started_ = false;
};

}  // namespace ftsmc::task

namespace ftsmc {

// One cycle as the control task ran it: the cycle's input and output plus
// what the wire made of it.
struct CycleRecord : task::CycleInput, task::CycleOutput {
  int16_t torque_raw[kDrives] = {0, 0};  // torque_Nm encoded
  uint64_t sync_us = 0;      // SYNC sent
  uint64_t command_us = 0;   // both RPDO1 handed to the port
};

}  // namespace ftsmc
