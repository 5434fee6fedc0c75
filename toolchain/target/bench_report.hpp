// The benchmark images' output: one "key=value" line per figure on the
// semihosting console, which toolchain/bench-*.sh and the mcu checks parse.
#pragma once

#include <cstdint>

#include "scenario.hpp"
#include "semihost.hpp"

namespace ftsmc {
namespace mcu {

inline void report_line(const char* key, uint32_t v) {
  char buf[24];  // format_u32 needs at least 24 bytes
  format_u32(v, buf);
  semihost_write0(key);
  semihost_write0("=");
  semihost_write0(buf);
  semihost_write0("\n");
}

}  // namespace mcu
}  // namespace ftsmc
