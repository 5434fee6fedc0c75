// The control-task image's cases on the host (the same sources as
// toolchain/target/task_main.cpp, a manual clock instead of SysTick): the
// reference that tests/mcu/mcu_checks.py task compares the target with.
#include <cstdio>

#include "ftsmc/hal/clock.hpp"
#include "task_scenario.hpp"

namespace {
ftsmc::hal::ManualClock g_clock;
void idle(uint64_t deadline_us) {
  // Nothing queued: time jumps to the task's next deadline.
  const uint64_t now = g_clock.now_us();
  g_clock.set_us(deadline_us > now ? deadline_us : now + 1u);
}
void put_line(const char* line, void*) { std::printf("%s\n", line); }
}  // namespace

int main() {
  using namespace ftsmc;
  const mcu::TaskSummary sp = mcu::run_task_case(mcu::task_paper_config(), g_clock, idle);
  mcu::write_task_summary("task_paper", sp, put_line, nullptr);
  const ControlConfig bus = mcu::task_bus_config();
  const mcu::TaskSummary sb = mcu::run_task_case(bus, g_clock, idle);
  mcu::write_task_summary("task_bus", sb, put_line, nullptr);
  const int rc = mcu::task_exit_status(sb, bus);
  mcu::SummaryLines("task", put_line, nullptr).u32("exit_status", static_cast<uint32_t>(rc));
  return rc;
}
