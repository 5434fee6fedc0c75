// Vector table and reset handler for the QEMU mps2-an386 target image
// (Cortex-M4F). Not part of the board-neutral library.
#include <cstdint>

#include "crt_init.hpp"

#include "semihost.hpp"

extern "C" {
extern uint32_t __stack_top__;

// main() itself may not be called in ISO C++; the same symbol under
// another name may.
int ftsmc_app_main() __asm("main");
void Reset_Handler();
void Fault_Handler();
// An image that uses the SysTick interrupt defines it; elsewhere it is a fault.
void SysTick_Handler() __attribute__((weak, alias("Fault_Handler")));
}

namespace {
constexpr int kVectors = 16 + 32;  // core exceptions + AN386's 32 IRQs
}

// Everything but reset ends the run with a distinct status: an unexpected
// exception is a failure, not a hang.
extern "C" void Fault_Handler() { ftsmc::mcu::semihost_exit(99); }

using Vector = void (*)();
extern "C" __attribute__((section(".isr_vector"), used))
const Vector g_vector_table[kVectors] = {
    reinterpret_cast<Vector>(&__stack_top__),
    Reset_Handler,
    Fault_Handler,  // NMI
    Fault_Handler,  // HardFault
    Fault_Handler,  // MemManage
    Fault_Handler,  // BusFault
    Fault_Handler,  // UsageFault
    nullptr, nullptr, nullptr, nullptr,
    Fault_Handler,  // SVCall
    Fault_Handler,  // DebugMon
    nullptr,
    Fault_Handler,  // PendSV
    SysTick_Handler,
    // External interrupts: none enabled.
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler,
};

// No float code may run before CPACR grants CP10/CP11 access: this function
// touches only integer registers (checked in the disassembly: no v* insns
// before the CPACR store), and every float user is called after it.
extern "C" __attribute__((noreturn)) void Reset_Handler() {
  volatile uint32_t* const cpacr = reinterpret_cast<volatile uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);  // CP10, CP11 full access
  __asm volatile("dsb\n\tisb" ::: "memory");

  ftsmc::mcu::crt_init();  // .data, .bss, static constructors

  const int status = ftsmc_app_main();
  ftsmc::mcu::semihost_exit(status);
}

// The Reference interface has a pure virtual function; its vtable names
// __cxa_pure_virtual. Defined here so that libsupc++'s (which pulls in
// std::terminate and the exception runtime) is never linked.
extern "C" void __cxa_pure_virtual() { ftsmc::mcu::semihost_exit(98); }
