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

int main() {
  using namespace ftsmc::mcu;
  const Summary paper = run_scenario(paper_case());
  write_summary("paper", paper, put_line, nullptr);
  const Summary bounded = run_scenario(bounded_v_case());
  write_summary("recommended", bounded, put_line, nullptr);
  return exit_status(bounded);
}
