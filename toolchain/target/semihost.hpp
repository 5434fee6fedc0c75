// Arm semihosting (QEMU: -semihosting-config enable=on,target=native).
#pragma once

#include <cstdint>

namespace ftsmc {
namespace mcu {

void semihost_write0(const char* s);      // SYS_WRITE0: NUL-terminated string
[[noreturn]] void semihost_exit(int status);  // SYS_EXIT_EXTENDED

}  // namespace mcu
}  // namespace ftsmc
