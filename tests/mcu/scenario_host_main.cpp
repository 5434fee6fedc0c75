// Host build of the MCU image's scenario (toolchain/target/scenario.cpp):
// the same float code on x86-64, printed in the same format, so that
// mcu_checks.py scenario can set the target's summary against it.
#include <cstdio>

#include "scenario.hpp"

namespace {
void put_line(const char* line, void*) {
  std::fputs(line, stdout);
  std::fputc('\n', stdout);
}
}  // namespace

int main() { return ftsmc::mcu::run_image_cases(put_line, nullptr); }
