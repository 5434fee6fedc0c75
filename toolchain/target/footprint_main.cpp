// The firmware as a board would link it: ControlTask (law, CANopen, CiA 402,
// fault latch) on the STM32G4 FDCAN driver, a SysTick clock, the paper's
// reference, everything static. Built to be measured, not run: QEMU's
// mps2 boards have no FDCAN (the driver's behaviour is covered by the host
// tests against a register model, docs/fdcan.md), so this image answers
// "what does the whole firmware cost in flash, RAM and stack" with the same
// compiler, flags and linker script as the images that do run
// (tests/mcu/mcu_checks.py footprint; docs/mcu.md).
//
// Addresses: STM32G474 memory map (RM0440 2.2.2; CMSIS stm32g474xx.h):
// FDCAN1 at APB1 + 0x6400, its message RAM at SRAMCAN = APB1 + 0xA400.
#include <cstdint>

#define FTSMC_SYSTICK_DEFINE_HANDLER
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/stm32g4/accept_list.hpp"
#include "ftsmc/task/rx_ids.hpp"
#include "ftsmc/hal/stm32g4/fdcan.hpp"
#include "bus_config.hpp"
#include "systick_clock.hpp"

namespace {

constexpr uintptr_t kFdcan1Base = 0x40006400u;
constexpr uintptr_t kSramcanBase = 0x4000A400u;

using Port = ftsmc::hal::stm32g4::FdcanPort;
using Task = ftsmc::ControlTask<Port, ftsmc::mcu::SysTickClock, ftsmc::NullObserver, ftsmc::PaperReference,
                                ftsmc::task::PeriodicPacing>;

Port& port() {
  static Port p(*reinterpret_cast<ftsmc::hal::stm32g4::FdcanRegisters*>(kFdcan1Base),
                reinterpret_cast<volatile uint32_t*>(kSramcanBase));
  return p;
}

const ftsmc::mcu::SysTickClock g_clock;
const ftsmc::PaperReference g_ref;
ftsmc::NullObserver g_obs;

}  // namespace

// FDCAN1 interrupt line 0 (kept by the link: -Wl,--undefined).
extern "C" void FDCAN1_IT0_IRQHandler() { port().on_interrupt(); }

// Sets up the port and the task. The configuration is a local: the task
// keeps its own copy, so once this returns nothing else of it stays in RAM
// (out of line, so that its frame is gone before the loop runs).
static __attribute__((noinline)) Task* start_task() {
  const ftsmc::ControlConfig cfg = ftsmc::mcu::bus_config();
  ftsmc::hal::stm32g4::FdcanConfig fc;
  fc.kernel_clock_hz = 80000000u;  // fdcan_ker_ck = 80 MHz (PLLQ)
  fc.bitrate = 1000000u;
  fc.accept = ftsmc::hal::stm32g4::accept_list(ftsmc::task::rx_ids(cfg.node_id));
  if (port().init(fc) != ftsmc::hal::stm32g4::FdcanStatus::kOk) return nullptr;
  static Task task(port(), g_clock, cfg, g_ref, g_obs);
  return &task;
}

int main() {
  ftsmc::mcu::systick_start();
  Task* const task = start_task();
  if (task == nullptr) return 1;
  task->start();
  while (!task->done()) {
    task->poll();
    __asm volatile("wfi" ::: "memory");
  }
  return static_cast<int>(task->fault().fault);
}
