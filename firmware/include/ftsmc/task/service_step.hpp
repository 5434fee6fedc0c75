// One service-mode cycle without a port or a clock: the cycle's checks
// (task/cycle.hpp), the motion supervisor (motion/supervisor.hpp) with the
// command queued in Service, then the law on the supervisor's reference at
// its law time. The control task's service cycle (running.hpp) and
// ftsmc-sim --script (sim::run) both call it, so the rig and its in-process
// twin run one service step, not two copies of it. When the answer to a
// command is due, and with which code, is command_answer()'s; sending it
// stays the task's (it has the bus).
#pragma once

#include <cstdint>

#include "ftsmc/motion/supervisor.hpp"
#include "ftsmc/task/cycle.hpp"
#include "ftsmc/task/motion_aborts.hpp"
#include "ftsmc/task/service.hpp"

namespace ftsmc::task {

// What a service step did. Numbered.
enum class ServiceStepResult : uint8_t {
  kChecksFailed = 0,  // statuswords or plausibility: out.fault says which; the supervisor did not step
  kStepped = 1,       // the supervisor stepped and the law ran (out: the guarded torques or a law fault)
  kQuickStop = 2,     // the supervisor stopped: no torque (the task parks; ftsmc-sim ends the run); out.fault is kNone
};

// `in` and `out` may be the same CycleRecord. On return after the checks:
// s.out is the supervisor's output, s.command_applied tells whether it took
// the queued command (s.command), in.t_s is the law time it ran at.
// Inlined into its caller: the control task's cycle keeps one frame above
// law::step (the MCU's stack budget).
__attribute__((always_inline)) inline ServiceStepResult service_step(Cycle& control, Service& s, CycleInput& in,
                                                                    CycleOutput& out) {
  if (!control.check(in, out)) return ServiceStepResult::kChecksFailed;
  // The supervisor's Input and Output are the service state's, not
  // locals: the cycle's stack (the law's step runs below this frame).
  motion::Input& mi = s.in;
  mi.k = in.k;
  mi.m = in.m;
  s.command_applied = s.has_command;
  mi.has_command = s.has_command;
  mi.command = s.command;
  s.has_command = false;
  s.take_waypoints();
  motion::step(s.params, s.state, mi, s.out);
  const motion::Output& o = s.out;
  if (o.refusal != motion::CommandRefusal::kNone) s.note_refusal(o.refusal, o.move_refusal, o.move_detail);
  in.t_s = o.law_t_s;
  if (o.quick_stop) return ServiceStepResult::kQuickStop;
  control.step_law(in.m, *o.law_params, o.arm, o.law_t_s, s.state.reference, out);
  return ServiceStepResult::kStepped;
}

// The answer to a write of 0x2000:1, decided by the step that took the
// command (`applied`) or by a later one: `queued` (the command waits for
// its step) and `checking` (an accepted move waits for its torque check)
// are the waiting answer's state (Service::answer_queued, answer_checking).
// True when the answer is due, with its abort code (0: accepted): at once
// for a refusal or a command without a check, else when the check ends.
inline bool command_answer(bool applied, const motion::Output& o, bool& queued, bool& checking, uint32_t& abort) {
  abort = o.refusal == motion::CommandRefusal::kNone ? 0u : command_abort(o.refusal, o.move_refusal, o.move_detail);
  if (applied && queued) {
    queued = false;
    if (abort == 0 && o.check_pending) {
      checking = true;
      return false;
    }
    return true;
  }
  if (checking && (abort != 0 || !o.check_pending)) {
    checking = false;
    return true;
  }
  return false;
}

}  // namespace ftsmc::task
