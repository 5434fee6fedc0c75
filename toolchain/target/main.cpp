// The MCU image: the paper's scenario in closed loop on the target, the
// summaries over semihosting. Exit status 0 if the bounded-v case completed
// without fault (the as-printed paper case faults by design: scenario.hpp).
#include "scenario.hpp"
#include "semihost.hpp"

namespace {
void put_line(const char* line, void*) {
  ftsmc::mcu::semihost_write0(line);
  ftsmc::mcu::semihost_write0("\n");
}
}  // namespace

int main() { return ftsmc::mcu::run_image_cases(put_line, nullptr); }
