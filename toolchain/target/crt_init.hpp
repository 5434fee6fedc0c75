// The C/C++ runtime set-up that every image's Reset_Handler runs after it
// has enabled the FPU and before main(): copy .data from flash, zero .bss,
// run the preinit and init arrays (static constructors). The symbols are
// the linker scripts' (mps2_an386.ld, nucleo_g474re/stm32g474re.ld).
// Integer code only: nothing here needs the FPU, and nothing may call
// memcpy/memset before the runtime exists.
#pragma once

#include <cstdint>

extern "C" {
extern uint32_t __data_start__, __data_end__, __data_load__;
extern uint32_t __bss_start__, __bss_end__;
using InitFn = void (*)();
extern InitFn __preinit_array_start[], __preinit_array_end[];
extern InitFn __init_array_start[], __init_array_end[];
}

namespace ftsmc::mcu {

inline void crt_init() {
  // Volatile pointers keep GCC from turning the loops into memcpy/memset
  // calls before the runtime is set up.
  volatile uint32_t* dst = &__data_start__;
  const volatile uint32_t* src = &__data_load__;
  while (dst < &__data_end__) *dst++ = *src++;
  for (volatile uint32_t* b = &__bss_start__; b < &__bss_end__;) *b++ = 0u;

  for (InitFn* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (InitFn* f = __init_array_start; f < __init_array_end; ++f) (*f)();
}

}  // namespace ftsmc::mcu
