#include "semihost.hpp"

namespace ftsmc {
namespace mcu {

namespace {

constexpr uint32_t kSysWrite0 = 0x04u;
constexpr uint32_t kSysExit = 0x18u;
constexpr uint32_t kSysExitExtended = 0x20u;
constexpr uint32_t kAdpStoppedApplicationExit = 0x20026u;

uint32_t semihost_call(uint32_t op, const void* arg) {
  register uint32_t r0 __asm("r0") = op;
  register const void* r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

void semihost_write0(const char* s) { semihost_call(kSysWrite0, s); }

void semihost_exit(int status) {
  // SYS_EXIT_EXTENDED takes {reason, subcode}; with ApplicationExit QEMU
  // exits with `subcode` as its own status. The 32-bit SYS_EXIT form cannot
  // carry a code (QEMU: 0 for ApplicationExit, 1 otherwise); it is the
  // fallback for a host without the extended call.
  static uint32_t block[2];
  block[0] = kAdpStoppedApplicationExit;
  block[1] = static_cast<uint32_t>(status);
  semihost_call(kSysExitExtended, block);
  semihost_call(kSysExit,
                reinterpret_cast<const void*>(status == 0 ? kAdpStoppedApplicationExit : 0x20024u));
  for (;;) {
  }
}

}  // namespace mcu
}  // namespace ftsmc
