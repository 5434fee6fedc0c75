// The firmware as a board would link it: ControlTask (law, CANopen, CiA 402,
// fault latch) on the STM32G4 FDCAN driver, a SysTick clock, the paper's
// reference, everything static. Built to be measured, not run: QEMU's
// mps2 boards have no FDCAN (the driver's behaviour is covered by the host
// tests against a register model, docs/fdcan.md), so this image answers
// "what does the whole firmware cost in flash, RAM and stack" with the same
// compiler, flags and linker script as the images that do run
// (tests/mcu/mcu_checks.py footprint; docs/mcu.md).
//
// With FTSMC_FOOTPRINT_SERVICE=1 (ftsmc-mcu-service-footprint) the task is
// built with service mode (kService = true: the motion supervisor, the SDO
// server of node 127) and started with the configuration record's storage
// (hal::RecordStore over two 256-byte slots in RAM, as a board without a
// flash backend keeps it); the idle loop runs the torque check's slice.
//
// Addresses: STM32G474 memory map (RM0440 2.2.2; CMSIS stm32g474xx.h):
// FDCAN1 at APB1 + 0x6400, its message RAM at SRAMCAN = APB1 + 0xA400.
#include <cstdint>

#define FTSMC_SYSTICK_DEFINE_HANDLER
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/stm32g4/accept_list.hpp"
#include "ftsmc/task/rx_ids.hpp"
#include "ftsmc/hal/stm32g4/fdcan.hpp"
#include "ftsmc/hal/storage.hpp"
#include "bus_config.hpp"
#include "systick_clock.hpp"

namespace {

constexpr uintptr_t kFdcan1Base = 0x40006400u;
constexpr uintptr_t kSramcanBase = 0x4000A400u;

using Port = ftsmc::hal::stm32g4::FdcanPort;
#ifndef FTSMC_FOOTPRINT_SERVICE
#define FTSMC_FOOTPRINT_SERVICE 0
#endif
constexpr bool kService = FTSMC_FOOTPRINT_SERVICE != 0;
using Task = ftsmc::ControlTask<Port, ftsmc::mcu::SysTickClock, ftsmc::NullObserver, ftsmc::PaperReference,
                                ftsmc::task::PeriodicPacing, kService>;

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
  ftsmc::ControlConfig cfg = ftsmc::mcu::bus_config();
  if constexpr (kService) {
    cfg.service = true;
    cfg.cycles = 0;
    cfg.motion_check_samples_per_cycle = 0;  // the idle loop runs the torque check
  }
  ftsmc::hal::stm32g4::FdcanConfig fc;
  fc.kernel_clock_hz = 80000000u;  // fdcan_ker_ck = 80 MHz (PLLQ)
  fc.bitrate = 1000000u;
  // Service mode receives the SDO requests to its own node too.
  fc.accept = ftsmc::hal::stm32g4::accept_list(kService ? ftsmc::task::rx_ids(cfg.node_id, cfg.own_node_id)
                                                        : ftsmc::task::rx_ids(cfg.node_id));
  if (port().init(fc) != ftsmc::hal::stm32g4::FdcanStatus::kOk) return nullptr;
  static Task task(port(), g_clock, cfg, g_ref, g_obs);
  return &task;
}

int main() {
  ftsmc::mcu::systick_start();
  Task* const task = start_task();
  if (task == nullptr) return 1;
#if FTSMC_FOOTPRINT_SERVICE
  {
    using Store = ftsmc::hal::RecordStore<ftsmc::hal::MemorySlots<256>>;
    static ftsmc::hal::MemorySlots<256> slots;
    static Store store(slots, ftsmc::motion::kConfigVersion);
    static const ftsmc::task::ConfigStorage storage = ftsmc::task::config_storage(store);
    task->start(&storage);
  }
  uint32_t seen = 0;
  while (!task->done()) {
    task->poll();
    // After each cycle, a fixed slice of a pending torque check (docs/mcu.md).
    if (task->cycles_done() != seen) {
      seen = task->cycles_done();
      (void)task->advance_admission(ftsmc::mcu::kIdleCheckSamples);
    }
    __asm volatile("wfi" ::: "memory");
  }
#else
  task->start();
  while (!task->done()) {
    task->poll();
    __asm volatile("wfi" ::: "memory");
  }
#endif
  return static_cast<int>(task->fault().fault);
}
