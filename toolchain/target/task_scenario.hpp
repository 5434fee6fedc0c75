// The whole firmware on the target: ftsmc::ControlTask (boot, SDO
// configuration, CiA 402 walk, cyclic exchange, fault latch) over an
// in-memory CAN bus against the on-target drive model (drive_model.hpp),
// for the paper's 10 s scenario. Portable: the MCU image runs it with a
// SysTick clock (task_main.cpp), the host build with a manual clock
// (tests/mcu/task_host_main.cpp); both print the same summary lines.
//
// Cases (docs/mcu.md, "The control task on the target"):
//  * "task_paper": the paper's printed parameters (v = 5). Faults with
//    law_fault / error_out_of_range at the same cycle as the host's
//    ftsmc-sim --delay-samples 1 --wire --plant float.
//  * "task_bus":   the bus tuning (v = 19.5, bumpless NTSMC layer,
//    eps = 0.01, layer_dt = 4 ms), the recommended set for one sample of
//    delay and the wire units: must run all 10 001 cycles; the image's exit
//    status is this case's.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drive_model.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/loopback_can.hpp"
#include "scenario.hpp"

namespace ftsmc::mcu {

// Port 0: the controller; port 1: the drives. 32 frames per port queue:
// a cycle puts 5 on the bus.
using TaskBus = hal::LoopbackBus<2, 32>;

ControlConfig task_paper_config();
ControlConfig task_bus_config();

// What the observer gathers from the task's cycle records: the controller's
// view (measured q, the reference, the torque after the guard).
struct TaskSummary {
  uint32_t cycles = 0;           // cycles completed
  TaskState state = TaskState::kIdle;
  FaultReport fault;
  uint32_t tick_misses = 0;      // real-time bookkeeping; 0 when the target keeps up
  uint32_t late_cycles = 0;
  uint32_t incomplete_cycles = 0;
  uint32_t drive_send_failures = 0;
  bool plant_ok = true;
  Vec2 e_tf;                     // q_meas - q_d at t == tf
  Vec2 de_tf;
  Vec2 max_abs_e_after_tf;
  Vec2 max_abs_u;                // after the guard
  Vec2 sum_sq_u;                 // sum of u^2 dt
  Vec2 e_final;
  Vec2 q_final;                  // last measured q
  uint32_t torque_raw_sum[2] = {0, 0};  // wrapping sum of the int16 torques sent (a fingerprint)
};

// A hook sees every cycle record (the host tests record them); a template
// parameter, not a function pointer, so that the target's cycle has no
// indirect call (its stack is bounded by analysis).
// enter() runs first in the observer's on_cycle, on_cycle() last: a hook can
// time the observer (the image's own statistics, not the firmware's work).
struct NoHook {
  void enter() {}
  void on_cycle(const CycleRecord&) {}
};

template <class Hook = NoHook>
class TaskObserver {
 public:
  TaskObserver(float tf_s, float dt_s, Hook* hook) : tf_s_(tf_s), dt_s_(dt_s), hook_(hook) {}
  void on_cycle(const CycleRecord& r) {
    if (hook_ != nullptr) hook_->enter();
    ++s.cycles;
    for (int i = 0; i < 2; ++i) {
      const float e = r.m.q_rad[i] - r.ref.q_rad[i];
      const float u = r.torque_Nm[i];
      if (abs_f(u) > s.max_abs_u[i]) s.max_abs_u[i] = abs_f(u);
      s.sum_sq_u[i] += u * u * dt_s_;
      if (r.t_s > tf_s_ && abs_f(e) > s.max_abs_e_after_tf[i]) s.max_abs_e_after_tf[i] = abs_f(e);
      if (r.t_s == tf_s_) {
        s.e_tf[i] = e;
        s.de_tf[i] = r.m.dq_radps[i] - r.ref.dq_radps[i];
      }
      s.e_final[i] = e;
      s.torque_raw_sum[i] += static_cast<uint32_t>(static_cast<int32_t>(r.torque_raw[i]));
    }
    s.q_final = r.m.q_rad;
    if (hook_ != nullptr) hook_->on_cycle(r);
  }
  void on_state(TaskState) {}
  void on_fault(const FaultReport&) {}
  void on_note(const char*, uint8_t, uint32_t) {}

  TaskSummary s;

 private:
  float tf_s_;
  float dt_s_;
  Hook* hook_;
};

// What run_task_case tells a cost meter around every task.poll(): `worked`
// when the poll had frames to receive or sent some (idle polls are the
// board's wait loop, not the cycle's work), the cycles completed so far and
// the task's state after the poll.
struct NullMeter {
  void begin() {}
  void end(bool /*worked*/, uint32_t /*cycles_done*/, TaskState /*state*/) {}
};

// Runs one case to its end. `clock` is the platform's monotonic clock;
// `idle(deadline_us)` waits (WFI on the target, a clock jump on the host)
// when neither side has a frame queued.
template <class Clock, class Idle, class Meter = NullMeter, class Hook = NoHook>
TaskSummary run_task_case(const ControlConfig& cfg, const Clock& clock, Idle idle,
                          Meter* meter = nullptr, Hook* hook = nullptr) {
  TaskBus bus;
  DriveModelConfig dm;
  dm.node_id[0] = cfg.node_id[0];
  dm.node_id[1] = cfg.node_id[1];
  dm.rate_hz = cfg.rate_hz;
  dm.wire = cfg.wire;
  DriveModel<TaskBus::Port> drives(bus.port(1), dm);
  const PaperReference ref;
  TaskObserver<Hook> obs(cfg.law.tf_s, 1.0f / static_cast<float>(cfg.rate_hz), hook);
  // PaperReference, not the Reference interface: no indirect call per
  // cycle; periodic pacing only, as a board runs it.
  ControlTask<TaskBus::Port, Clock, TaskObserver<Hook>, PaperReference, task::PeriodicPacing> task(
      bus.port(0), clock, cfg, ref, obs);
  drives.power_on(clock.now_us());
  task.start();
  while (!task.done()) {
    const size_t to_receive = bus.port(0).pending();
    const size_t sent_before = bus.port(1).pending();
    if (meter != nullptr) meter->begin();
    task.poll();
    if (meter != nullptr) {
      meter->end(to_receive > 0 || bus.port(1).pending() != sent_before, obs.s.cycles, task.state());
    }
    drives.poll(clock.now_us());
    if (bus.port(0).pending() == 0 && bus.port(1).pending() == 0) idle(task.next_deadline_us());
  }
  TaskSummary s = obs.s;
  s.state = task.state();
  s.fault = task.fault();
  s.tick_misses = static_cast<uint32_t>(task.tick_misses());
  s.late_cycles = task.late_cycles();
  s.incomplete_cycles = task.incomplete_cycles();
  s.drive_send_failures = drives.send_failures();
  s.plant_ok = !drives.plant_failed();
  return s;
}

void write_task_summary(const char* name, const TaskSummary& s, LineSink put, void* ctx);

// Exit status of the bus case: 0 when it stopped after all its cycles with
// no fault and no real-time slip, 1 + fault code when it faulted, 40 for a
// slip (missed ticks, skipped SYNCs) or a drive-side failure.
int task_exit_status(const TaskSummary& s, const ControlConfig& cfg);

}  // namespace ftsmc::mcu
