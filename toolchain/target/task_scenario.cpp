#include "task_scenario.hpp"

namespace ftsmc::mcu {

namespace {
// 10 s at 1 kHz: samples k = 0 .. 10000, as ftsmc-sim --duration 10.
constexpr uint32_t kCycles = 10001;

ControlConfig base_config() {
  ControlConfig c;
  c.rate_hz = 1000;
  c.cycles = kCycles;
  c.lockstep = false;  // real time: SYNC on the period tick (SysTick on the target)
  return c;
}
}  // namespace

ControlConfig task_paper_config() { return base_config(); }

ControlConfig task_bus_config() {
  ControlConfig c = base_config();
  c.law = law::kBusTuning;  // keeps base_config()'s other fields
  return c;
}

void write_task_summary(const char* name, const TaskSummary& s, LineSink put, void* ctx) {
  const SummaryLines w(name, put, ctx);
  w.str("ftsmc_mcu_summary", "begin");
  w.u32("cycles", s.cycles);
  w.str("state", to_string(s.state));
  w.u32("fault", static_cast<uint32_t>(s.fault.fault));
  w.str("fault_name", to_string(s.fault.fault));
  w.u32("fault_node", s.fault.node);
  w.u32("fault_detail", s.fault.detail);
  w.u32("fault_cycle", s.fault.cycle);
  w.u32("tick_misses", s.tick_misses);
  w.u32("incomplete_cycles", s.incomplete_cycles);
  w.u32("drive_send_failures", s.drive_send_failures);
  w.u32("plant_ok", s.plant_ok ? 1u : 0u);
  w.vec("e_tf", s.e_tf);
  w.vec("de_tf", s.de_tf);
  w.vec("max_abs_e_after_tf", s.max_abs_e_after_tf);
  w.vec("max_abs_u", s.max_abs_u);
  w.vec("sum_sq_u", s.sum_sq_u);
  w.vec("e_final", s.e_final);
  w.vec("q_final", s.q_final);
  w.str("ftsmc_mcu_summary", "end");
}

int task_exit_status(const TaskSummary& s, const ControlConfig& cfg) {
  if (s.fault.fault != TaskFault::kNone) return 1 + static_cast<int>(s.fault.fault);
  if (!s.plant_ok || s.drive_send_failures != 0 || s.tick_misses != 0 || s.incomplete_cycles != 0) return 40;
  if (s.state != TaskState::kStopped || s.cycles != cfg.cycles) return 41;
  return 0;
}

}  // namespace ftsmc::mcu
