// Vector table and reset handler of the NUCLEO-G474RE image (STM32G474RE,
// Cortex-M4F). The external interrupt slots follow ST's CMSIS stm32g474xx.h
// IRQn_Type: 102 lines, WWDG_IRQn = 0 ... FMAC_IRQn = 101; the image uses
// FDCAN1_IT0_IRQn = 21 (the FDCAN driver routes every interrupt to line 0)
// and SysTick. tests/mcu/mcu_checks.py vectors checks the slots in the ELF
// against a hand-transcribed list of those numbers.
#include <cstdint>

#include "crt_init.hpp"

extern "C" {
extern uint32_t __stack_top__;

int ftsmc_app_main() __asm("main");
void Reset_Handler();
void Default_Handler();
void SysTick_Handler();
void FDCAN1_IT0_IRQHandler();
// The value main() returned (0 while it runs): a debugger reads it.
volatile int32_t g_ftsmc_main_status = 0;
}

namespace {
constexpr int kCoreVectors = 16;
constexpr int kIrqLines = 102;  // stm32g474xx.h: FMAC_IRQn = 101 is the last line
}  // namespace
using Vector = void (*)();

// An unexpected exception or interrupt stops here, interrupts off: the core
// stays halted in a known place for a debugger (IPSR names the exception).
extern "C" void Default_Handler() {
  __asm volatile("cpsid i" ::: "memory");
  for (;;) {
  }
}

// Constant-initialised (addresses only), placed first in flash by the
// linker script. Slot 16 + n is IRQ n; FDCAN1_IT0_IRQn = 21 -> slot 37.
extern "C" __attribute__((section(".isr_vector"), used))
const Vector g_vector_table[kCoreVectors + kIrqLines] = {
    reinterpret_cast<Vector>(&__stack_top__),
    Reset_Handler,
    Default_Handler,  // NMI
    Default_Handler,  // HardFault
    Default_Handler,  // MemManage
    Default_Handler,  // BusFault
    Default_Handler,  // UsageFault
    nullptr, nullptr, nullptr, nullptr,  // reserved (ARMv7-M ARM B1.5.2)
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMonitor
    nullptr,          // reserved
    Default_Handler,  // PendSV
    SysTick_Handler,
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 0..3
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 4..7
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 8..11
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 12..15
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 16..19
    Default_Handler, FDCAN1_IT0_IRQHandler, Default_Handler, Default_Handler,  // IRQ 20..23
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 24..27
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 28..31
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 32..35
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 36..39
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 40..43
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 44..47
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 48..51
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 52..55
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 56..59
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 60..63
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 64..67
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 68..71
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 72..75
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 76..79
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 80..83
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 84..87
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 88..91
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 92..95
    Default_Handler, Default_Handler, Default_Handler, Default_Handler,  // IRQ 96..99
    Default_Handler, Default_Handler,  // IRQ 100..101
};

// No float code may run before CPACR grants CP10/CP11 access: this function
// touches only integer registers, and every float user is called after it.
extern "C" __attribute__((noreturn)) void Reset_Handler() {
  volatile uint32_t* const cpacr = reinterpret_cast<volatile uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);  // CP10, CP11 full access (ARMv7-M ARM B3.2.20)
  __asm volatile("dsb\n\tisb" ::: "memory");

  ftsmc::mcu::crt_init();  // .data, .bss, static constructors

  // main() returns only when the task stops (a latched fault, or start-up
  // failed): keep its status for a debugger and stay halted with interrupts off.
  g_ftsmc_main_status = ftsmc_app_main();
  Default_Handler();
  for (;;) {
  }
}

// The Reference interface has a pure virtual function; its vtable names
// __cxa_pure_virtual. Defined here so that libsupc++'s (which pulls in
// std::terminate and the exception runtime) is never linked.
extern "C" void __cxa_pure_virtual() { Default_Handler(); }
