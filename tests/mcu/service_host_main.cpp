// The service-mode image's case on the host (the same sources as
// toolchain/target/service_main.cpp, a manual clock instead of SysTick):
// the reference that tests/mcu/mcu_checks.py service compares the target
// with, line for line.
#include <cstdio>

#include "ftsmc/hal/clock.hpp"
#include "service_scenario.hpp"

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
  const mcu::ServiceSummary s = mcu::run_service_case(mcu::service_config(), g_clock, idle);
  mcu::write_service_summary("service", s, put_line, nullptr);
  const int rc = mcu::service_exit_status(s);
  mcu::SummaryLines("task", put_line, nullptr).u32("exit_status", static_cast<uint32_t>(rc));
  return rc;
}
