// The control-task image: the whole firmware (ftsmc::ControlTask with the
// law, CANopen codecs and CiA 402) on the target, SysTick driving its clock
// and so its period tick, against the on-target drive model over an
// in-memory bus (task_scenario.hpp). Prints both cases' summaries over
// semihosting; the exit status is the bus case's (task_exit_status).
//
// It also measures what the firmware costs per control cycle: every
// task.poll() that does work (receives frames or sends them) is timed with
// SysTick; under QEMU `-icount shift=S` the virtual clock advances 2^S ns
// per instruction and SysTick counts the 25 MHz SYSCLK (40 ns), so
// instructions = ticks * 40 / 2^S (tests/mcu/mcu_checks.py task).
// Sums go per phase of the cycle's law time: t <= T, T < t <= tf, t > tf.
#include <cstdint>

#include "semihost.hpp"
#define FTSMC_SYSTICK_DEFINE_HANDLER
#include "systick_clock.hpp"
#include "task_scenario.hpp"

namespace {

using ftsmc::mcu::SysTickClock;
using ftsmc::mcu::systick_start;
using ftsmc::mcu::kReload;

// SysTick time in SYSCLK ticks since start (count of reloads and the
// down-counter, read as in SysTickClock).
uint64_t systick_abs() {
  uint32_t t1, v;
  ftsmc::mcu::read_systick(t1, v);
  return static_cast<uint64_t>(t1) * (kReload + 1u) + (kReload - v);
}

// Per-cycle cost of the firmware: the working polls of a cycle (the one that
// sends SYNC k, the one that receives both TPDO1, runs the law and sends
// both RPDO1; plus heartbeats when they fall in it), summed per cycle, by
// phase of the cycle's law time.
class CycleMeter {
 public:
  CycleMeter(float dt_s, float T_s, float tf_s) : dt_s_(dt_s), T_s_(T_s), tf_s_(tf_s) {}
  void begin() { t0_ = systick_abs(); }
  void end(bool worked, uint32_t cycles_done, ftsmc::TaskState st) {
    const uint32_t d = static_cast<uint32_t>(systick_abs() - t0_);
    if (st != ftsmc::TaskState::kRunning && st != ftsmc::TaskState::kStopped) return;
    if (worked) acc_ += d - (d >= observer_ ? observer_ : d);
    observer_ = 0;
    if (cycles_done != seen_) {  // this poll completed cycle seen_
      const float t = static_cast<float>(seen_) * dt_s_;
      stat_[t <= T_s_ ? 0 : (t <= tf_s_ ? 1 : 2)].add(acc_);
      acc_ = 0;
      seen_ = cycles_done;
    }
  }
  // The image's observer runs inside the poll (statistics for the summary):
  // timed by ObserverTimer and left out of the firmware's figure.
  void add_observer_ticks(uint32_t t) { observer_ += t; }

  // The measurement's own cost: begin() and end() with nothing between.
  uint32_t empty_bracket() {
    begin();
    const uint32_t d = static_cast<uint32_t>(systick_abs() - t0_);
    return d;
  }
  void print(ftsmc::mcu::LineSink put) const {
    const char* names[3] = {"cycle_tvsmc_reaching", "cycle_tvsmc", "cycle_ntsmc"};
    for (int i = 0; i < 3; ++i) {
      const ftsmc::mcu::SummaryLines w(names[i], put, nullptr);
      w.u32("n", stat_[i].n);
      w.u32("min_ticks", stat_[i].min);
      w.u32("max_ticks", stat_[i].max);
      w.u32("sum_ticks_lo", static_cast<uint32_t>(stat_[i].sum & 0xFFFFFFFFu));
      w.u32("sum_ticks_hi", static_cast<uint32_t>(stat_[i].sum >> 32));
    }
  }

 private:
  struct Stat {
    uint32_t n = 0, min = 0xFFFFFFFFu, max = 0;
    uint64_t sum = 0;
    void add(uint32_t v) {
      ++n;
      min = v < min ? v : min;
      max = v > max ? v : max;
      sum += v;
    }
  };
  float dt_s_, T_s_, tf_s_;
  uint64_t t0_ = 0;
  uint32_t acc_ = 0;
  uint32_t observer_ = 0;
  uint32_t seen_ = 0;
  Stat stat_[3];
};

// Times the observer's on_cycle (TaskObserver hook: enter() first,
// on_cycle() last) for CycleMeter.
struct ObserverTimer {
  CycleMeter* meter;
  uint64_t t0 = 0;
  void enter() { t0 = systick_abs(); }
  void on_cycle(const ftsmc::CycleRecord&) {
    meter->add_observer_ticks(static_cast<uint32_t>(systick_abs() - t0));
  }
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
  const ControlConfig paper = mcu::task_paper_config();
  const mcu::TaskSummary sp = mcu::run_task_case(paper, clock, wait_for_interrupt);
  mcu::write_task_summary("task_paper", sp, put_line, nullptr);
  const ControlConfig bus = mcu::task_bus_config();
  CycleMeter meter(1.0f / static_cast<float>(bus.rate_hz), bus.law.T_s, bus.law.tf_s);
  ObserverTimer obs_timer{&meter};
  const mcu::TaskSummary sb = mcu::run_task_case(bus, clock, wait_for_interrupt, &meter, &obs_timer);
  mcu::write_task_summary("task_bus", sb, put_line, nullptr);
  meter.print(put_line);
  mcu::SummaryLines("meter", put_line, nullptr).u32("empty_bracket_ticks", meter.empty_bracket());
  const int rc = mcu::task_exit_status(sb, bus);
  mcu::SummaryLines("task", put_line, nullptr).u32("exit_status", static_cast<uint32_t>(rc));
  return rc;
}
