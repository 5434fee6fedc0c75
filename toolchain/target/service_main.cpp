// The service-mode image: the whole firmware with the command path
// (ftsmc::ControlTask<..., kService = true>: the motion supervisor and the
// SDO server of node 127) on the target, SysTick driving its clock, against
// the on-target drive model and the master's scripted commands over an
// in-memory bus (service_scenario.hpp). Prints the run's lines over
// semihosting; the exit status is service_exit_status's.
//
// Cost per control cycle as in task_main.cpp (SysTick under QEMU -icount:
// instructions = ticks * 40 / 2^S), the working polls of a cycle summed,
// per class of the cycle: the law phase, and whether the command path is
// active (moving, following, a torque check pending) or the pose is held;
// the cycles that take an SDO request or re-arm the law apart.
// The idle loop's torque-check slice (ControlTask::advance_admission) is
// outside the polls and timed on its own.
#include <cstdint>

#include "semihost.hpp"
#define FTSMC_SYSTICK_DEFINE_HANDLER
#include "service_scenario.hpp"
#include "systick_clock.hpp"

namespace {

using ftsmc::mcu::kReload;
using ftsmc::mcu::SysTickClock;
using ftsmc::mcu::systick_start;

uint64_t systick_abs() {
  uint32_t t1, v;
  ftsmc::mcu::read_systick(t1, v);
  return static_cast<uint64_t>(t1) * (kReload + 1u) + (kReload - v);
}

struct Stat {
  uint32_t n = 0, min = 0xFFFFFFFFu, max = 0, max_at = 0;
  uint64_t sum = 0;
  void add(uint32_t v, uint32_t at = 0) {
    ++n;
    min = v < min ? v : min;
    if (v > max) {
      max = v;
      max_at = at;
    }
    sum += v;
  }
  void print(const char* name, ftsmc::mcu::LineSink put) const {
    const ftsmc::mcu::SummaryLines w(name, put, nullptr);
    w.u32("n", n);
    w.u32("min_ticks", n == 0 ? 0u : min);
    w.u32("max_ticks", max);
    w.u32("max_at", max_at);  // the cycle count at the maximum
    w.u32("sum_ticks_lo", static_cast<uint32_t>(sum & 0xFFFFFFFFu));
    w.u32("sum_ticks_hi", static_cast<uint32_t>(sum >> 32));
  }
};

// Stats: [command path active?][law phase 1..3], then per motion state
// (moving, following) and the cycles with a torque check pending.
class ServiceMeter {
 public:
  void begin() { t0_ = systick_abs(); }
  void end(bool worked, uint32_t cycles_done, ftsmc::TaskState st, const ftsmc::mcu::CycleClass& c) {
    const uint32_t d = static_cast<uint32_t>(systick_abs() - t0_);
    if (st != ftsmc::TaskState::kRunning && st != ftsmc::TaskState::kStopped) return;
    if (worked) acc_ += d - (d >= observer_ ? observer_ : d);
    observer_ = 0;
    if (cycles_done != seen_) {
      if (c.command_cycle) {
        command_.add(acc_, cycles_done);
      } else if (c.law_phase >= 1 && c.law_phase <= 3) {
        by_phase_[c.command_path ? 1 : 0][c.law_phase - 1].add(acc_, cycles_done);
        if (c.state == ftsmc::motion::MotionState::kMoving) moving_.add(acc_, cycles_done);
        if (c.state == ftsmc::motion::MotionState::kFollowing) following_.add(acc_, cycles_done);
      }
      acc_ = 0;
      seen_ = cycles_done;
    }
  }
  void idle_begin() { i0_ = systick_abs(); }
  void idle_end(bool pending) {
    const uint32_t d = static_cast<uint32_t>(systick_abs() - i0_);
    if (pending) idle_check_.add(d, seen_);
  }
  void add_observer_ticks(uint32_t t) { observer_ += t; }
  uint32_t empty_bracket() {
    begin();
    return static_cast<uint32_t>(systick_abs() - t0_);
  }
  void print(ftsmc::mcu::LineSink put) const {
    static const char* const kNames[2][3] = {
        {"cycle_hold_tvsmc_alpha", "cycle_hold_tvsmc", "cycle_hold_ntsmc"},
        {"cycle_cmd_tvsmc_alpha", "cycle_cmd_tvsmc", "cycle_cmd_ntsmc"}};
    for (int a = 0; a < 2; ++a) {
      for (int p = 0; p < 3; ++p) by_phase_[a][p].print(kNames[a][p], put);
    }
    moving_.print("cycle_moving", put);
    following_.print("cycle_following", put);
    command_.print("cycle_command", put);
    idle_check_.print("idle_check", put);
  }

 private:
  uint64_t t0_ = 0, i0_ = 0;
  uint32_t acc_ = 0, observer_ = 0, seen_ = 0;
  Stat by_phase_[2][3];
  Stat moving_, following_, command_, idle_check_;
};

struct ObserverTimer {
  ServiceMeter* meter;
  uint64_t t0 = 0;
  void enter() { t0 = systick_abs(); }
  void on_cycle(const ftsmc::CycleRecord&) { meter->add_observer_ticks(static_cast<uint32_t>(systick_abs() - t0)); }
};

void wait_for_interrupt(uint64_t) { __asm volatile("wfi" ::: "memory"); }

void put_line(const char* line, void*) {
  ftsmc::mcu::semihost_write0(line);
  ftsmc::mcu::semihost_write0("\n");
}

}  // namespace

int main() {
  using namespace ftsmc;
  systick_start();
  const SysTickClock clock;
  ServiceMeter meter;
  ObserverTimer obs_timer{&meter};
  const mcu::ServiceSummary s =
      mcu::run_service_case(mcu::service_config(), clock, wait_for_interrupt, &meter, &obs_timer);
  mcu::write_service_summary("service", s, put_line, nullptr);
  meter.print(put_line);
  mcu::SummaryLines("meter", put_line, nullptr).u32("empty_bracket_ticks", meter.empty_bracket());
  const int rc = mcu::service_exit_status(s);
  mcu::SummaryLines("task", put_line, nullptr).u32("exit_status", static_cast<uint32_t>(rc));
  return rc;
}
