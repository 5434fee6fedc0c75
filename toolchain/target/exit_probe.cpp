// Exits with FTSMC_EXIT_PROBE_CODE: tests/mcu checks that QEMU's status is
// the image's status (semihosting SYS_EXIT_EXTENDED), so that a failing
// scenario cannot pass for a good one.
#include "semihost.hpp"

int main() {
  ftsmc::mcu::semihost_write0("exit_probe\n");
  return FTSMC_EXIT_PROBE_CODE;
}
