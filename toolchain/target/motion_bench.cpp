// Instruction counts of the motion core on the target (toolchain/bench-motion.sh
// runs it under QEMU with -icount): the supervisor's step while holding,
// moving and following waypoints (with the reference sample the cycle then
// takes), and the admission check per sample and in total. SysTick ticks are
// printed; the script converts them (5 instructions per tick at -icount shift=3).
#include <cstdint>

#include "bench_report.hpp"
#include "ftsmc/motion/supervisor.hpp"
#include "scenario.hpp"
#include "semihost.hpp"

namespace {

volatile uint32_t* const kSystCsr = reinterpret_cast<volatile uint32_t*>(0xE000E010u);
volatile uint32_t* const kSystRvr = reinterpret_cast<volatile uint32_t*>(0xE000E014u);
volatile uint32_t* const kSystCvr = reinterpret_cast<volatile uint32_t*>(0xE000E018u);

inline uint32_t now() { return *kSystCvr; }
inline uint32_t between(uint32_t a, uint32_t b) { return (a - b) & 0x00FFFFFFu; }

void line(const char* key, uint32_t v) { ftsmc::mcu::report_line(key, v); }

struct Stat {
  uint32_t n = 0, min = 0xFFFFFFFFu, max = 0, sum = 0;
  void add(uint32_t v) {
    ++n;
    sum += v;
    if (v < min) min = v;
    if (v > max) max = v;
  }
  void print(const char* name) const {
    ftsmc::mcu::semihost_write0(name);
    ftsmc::mcu::semihost_write0(":\n");
    line("  n", n);
    line("  min_ticks", min);
    line("  max_ticks", max);
    line("  sum_ticks", sum);
  }
};

volatile float g_sink;

ftsmc::motion::Params g_p;
ftsmc::motion::State g_s;

}  // namespace

int main() {
  using namespace ftsmc;
  using namespace ftsmc::motion;
  *kSystRvr = 0x00FFFFFFu;
  *kSystCvr = 0u;
  *kSystCsr = 0x5u;
  Input in;
  in.m = {{0.2f, -0.3f}, {0.0f, 0.0f}};
  Stat hold, check, moving, follow;
  uint32_t k = 0;
  for (int i = 0; i < 100; ++i, ++k) {  // first step arms the hold
    in.k = k;
    const uint32_t a = now();
    const Output o = step(g_p, g_s, in);
    const RefSample r = g_s.reference.sample(o.law_t_s);
    hold.add(between(a, now()));
    g_sink = r.q_rad[0];
  }
  // A move: its check spread over cycles (8 samples each), then moving.
  in.has_command = true;
  in.command = {static_cast<uint16_t>(Command::kMove), {0.6f, 0.1f}, 1.0f};
  Output o;
  do {
    in.k = k++;
    const uint32_t a = now();
    o = step(g_p, g_s, in);
    const RefSample r = g_s.reference.sample(o.law_t_s);
    check.add(between(a, now()));
    g_sink = r.q_rad[0];
    in.has_command = false;
  } while (o.check_pending);
  if (o.state != MotionState::kMoving) return 1;
  for (int i = 0; i < 900; ++i) {
    in.k = k++;
    const uint32_t a = now();
    o = step(g_p, g_s, in);
    const RefSample r = g_s.reference.sample(o.law_t_s);
    moving.add(between(a, now()));
    g_sink = r.q_rad[0] + o.time_to_tf_s;
  }
  // Waypoints: hold, 16 points queued 50 ms apart, start, follow 1 s.
  in.has_command = true;
  in.command = {static_cast<uint16_t>(Command::kHold), {}, 0.0f};
  in.k = k++;
  step(g_p, g_s, in);
  for (int i = 0; i < kWaypointCapacity; ++i) {
    const float t = 0.05f * static_cast<float>(i + 1);
    if (push_waypoint(g_p, g_s, {t, {0.2f + 0.01f * static_cast<float>(i), -0.3f}}) != WaypointRefusal::kNone) {
      return 2;
    }
  }
  in.command = {static_cast<uint16_t>(Command::kWaypointsStart), {}, 0.0f};
  for (int i = 0; i < 1000; ++i) {
    in.k = k++;
    const uint32_t a = now();
    o = step(g_p, g_s, in);
    const RefSample r = g_s.reference.sample(o.law_t_s);
    follow.add(between(a, now()));
    g_sink = r.ddq_radps2[0];
    in.has_command = false;
  }
  if (o.state != MotionState::kFollowing) return 3;
  // The admission alone, one sample per advance().
  Stat sample;
  AdmissionChecker c;
  const uint32_t b0 = now();
  c.begin(g_p.limits, g_p.law, {{0.6f, 0.1f}, 1.0f}, {{0.2f, -0.3f}, {0.0f, 0.0f}});
  line("admission_begin_ticks", between(b0, now()));
  while (c.status() == CheckStatus::kPending) {
    const uint32_t a = now();
    c.advance(1);
    sample.add(between(a, now()));
  }
  if (c.status() != CheckStatus::kAccepted) return 4;
  hold.print("holding_cycle");
  check.print("checking_cycle");
  moving.print("moving_cycle");
  follow.print("following_cycle");
  sample.print("admission_sample");
  return 0;
}
