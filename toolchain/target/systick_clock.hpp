// A monotonic microsecond clock from the Cortex-M SysTick: the interrupt
// counts periods (100 us unless FTSMC_SYSTICK_PERIOD_US says otherwise), the
// down-counter gives the fraction. Used by the images (task_main.cpp,
// footprint_main.cpp; the NUCLEO-G474RE image at 1 ms and 170 MHz). One definition of
// SysTick_Handler per image: the translation unit that includes this header
// with FTSMC_SYSTICK_DEFINE_HANDLER defined provides it.
//
// SYSCLK is 25 MHz on QEMU's mps2-an386/an500 (the SysTick's processor
// clock); a board with another clock sets kSysclkPerUs.
#pragma once

#include <cstdint>

namespace ftsmc::mcu {

inline volatile uint32_t* const kSystCsr = reinterpret_cast<volatile uint32_t*>(0xE000E010u);
inline volatile uint32_t* const kSystRvr = reinterpret_cast<volatile uint32_t*>(0xE000E014u);
inline volatile uint32_t* const kSystCvr = reinterpret_cast<volatile uint32_t*>(0xE000E018u);

#ifndef FTSMC_SYSCLK_PER_US
#define FTSMC_SYSCLK_PER_US 25
#endif
#ifndef FTSMC_SYSTICK_PERIOD_US
#define FTSMC_SYSTICK_PERIOD_US 100
#endif
constexpr uint32_t kSysclkPerUs = FTSMC_SYSCLK_PER_US;
// QEMU images: one interrupt per 100 us (10 kHz, ten per control period at
// 1 kHz), so a WFI wakes the loop within 100 us of the task's deadline. A
// board at 1 ms wakes once per period; FDCAN interrupts wake it too.
constexpr uint32_t kPeriodUs = FTSMC_SYSTICK_PERIOD_US;
constexpr uint32_t kReload = kPeriodUs * kSysclkPerUs - 1u;
static_assert(kReload <= 0xFFFFFFu, "SysTick reload is 24 bits");

inline volatile uint32_t g_systick_periods = 0;

// Monotonic microseconds from the SysTick interrupt count and the counter.
// Read the count, the counter, the count again: a wrap in between (and its
// interrupt) shows as a changed count and the read is retried. The 32-bit
// count (5 days at 100 us, 49 days at 1 ms) is extended to 64 bits here (main context only).
// 32-bit divide only: (kReload - v) / kSysclkPerUs.
// One consistent reading of (interrupt count, down-counter).
inline void read_systick(uint32_t& count, uint32_t& value) {
  do {
    count = g_systick_periods;
    value = *kSystCvr;
  } while (count != g_systick_periods);
}

class SysTickClock {
 public:
  uint64_t now_us() const {
    uint32_t t1, v;
    read_systick(t1, v);
    if (t1 < last_) high_ += 1u;
    last_ = t1;
    const uint64_t ticks = (static_cast<uint64_t>(high_) << 32) | t1;
    return ticks * kPeriodUs + (kReload - v) / kSysclkPerUs;
  }

 private:
  mutable uint32_t last_ = 0;
  mutable uint32_t high_ = 0;
};

inline void systick_start() {
  *kSystRvr = kReload;
  *kSystCvr = 0u;
  *kSystCsr = 0x7u;  // enable, interrupt, processor clock
}

}  // namespace ftsmc::mcu

#ifdef FTSMC_SYSTICK_DEFINE_HANDLER
extern "C" void SysTick_Handler() { ftsmc::mcu::g_systick_periods = ftsmc::mcu::g_systick_periods + 1u; }
#endif
