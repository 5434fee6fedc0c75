// The NUCLEO-G474RE image: the control task (law, CANopen master, CiA 402
// drives, fault latch) on FDCAN1 at 1 Mbit/s, SysTick at 1 kHz as its clock.
// UNTESTED ON SILICON: what is checked here is listed in docs/mcu.md
// ("The NUCLEO-G474RE image"). The task is the one of the other images: it
// boots the drives, runs the cyclic exchange and stops at its end or at a
// latched fault; main() then returns and the core halts (startup.cpp).
#include <cstdint>

#define FTSMC_SYSTICK_DEFINE_HANDLER
#include "board_init.hpp"
#include "ftsmc/control_task.hpp"
#include "bus_config.hpp"
#include "systick_clock.hpp"

namespace board = ftsmc::nucleo_g474re;

static_assert(board::kHclkHz == FTSMC_SYSCLK_PER_US * 1000000u, "SysTickClock's clock is HCLK");
static_assert(board::kSysTickReload == ftsmc::mcu::kReload, "one SysTick period, one source");

extern "C" {
// The start-up's result for a debugger: BoardStatus, then the FDCAN driver's
// FdcanStatus when it is kFdcanInit.
volatile uint8_t g_ftsmc_board_status = 0xFF;
volatile uint8_t g_ftsmc_fdcan_status = 0xFF;
}

namespace {

using Port = ftsmc::hal::stm32g4::FdcanPort;
using Task = ftsmc::ControlTask<Port, ftsmc::mcu::SysTickClock, ftsmc::NullObserver, ftsmc::PaperReference,
                                ftsmc::task::PeriodicPacing>;

Port& port() {
  static Port p(*reinterpret_cast<ftsmc::hal::stm32g4::FdcanRegisters*>(board::kFdcan1Base),
                reinterpret_cast<volatile uint32_t*>(board::kSramcanBase));
  return p;
}

const ftsmc::mcu::SysTickClock g_clock;
const ftsmc::PaperReference g_ref;
ftsmc::NullObserver g_obs;

}  // namespace

extern "C" void FDCAN1_IT0_IRQHandler() { port().on_interrupt(); }

// Sets up FDCAN1 and the task (nullptr if the driver refused its
// configuration). The configuration is a local: the task keeps its own
// copy, so once this returns nothing else of it stays in RAM (out of line,
// so that its frame is gone before the loop runs).
static __attribute__((noinline)) Task* start_task(board::BoardMmio& io) {
  const ftsmc::ControlConfig cfg = ftsmc::mcu::bus_config();
  const ftsmc::hal::stm32g4::FdcanStatus can = port().init(board::fdcan_config(cfg.node_id));
  g_ftsmc_fdcan_status = static_cast<uint8_t>(can);
  if (can != ftsmc::hal::stm32g4::FdcanStatus::kOk) return nullptr;
  board::enable_fdcan_irq(io);
  static Task task(port(), g_clock, cfg, g_ref, g_obs);
  return &task;
}

int main() {
  board::BoardMmio io;
  const board::BoardStatus clocks = board::init_clocks(io);
  g_ftsmc_board_status = static_cast<uint8_t>(clocks);
  if (clocks != board::BoardStatus::kOk) return 100 + static_cast<int>(clocks);
  board::init_fdcan_clock_and_pins(io);
  ftsmc::mcu::systick_start();

  Task* const task = start_task(io);
  if (task == nullptr) {
    g_ftsmc_board_status = static_cast<uint8_t>(board::BoardStatus::kFdcanInit);
    return 100 + static_cast<int>(board::BoardStatus::kFdcanInit);
  }
  task->start();
  // Polled without WFI: at 1 kHz the SysTick edges have an arbitrary phase
  // against the task's period, so a WFI could sleep through a deadline by
  // up to a whole period. SysTick only counts time here.
  while (!task->done()) task->poll();
  return static_cast<int>(task->fault().fault);
}
