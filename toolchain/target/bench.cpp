// Instruction counts of ftsmc::law::step on the target, per phase
// (toolchain/bench-insns.sh runs this under QEMU).
//
// Two independent measurements of the same calls:
//  * SysTick under `-icount shift=S`: QEMU's virtual clock advances 2^S ns
//    per instruction and SysTick counts the 25 MHz SYSCLK (40 ns), so
//    instructions = ticks * 40 / 2^S. Read around every step of the full
//    closed-loop scenario (FTSMC_BENCH_FULL_RUN=1): min/mean/max per phase.
//  * Marker functions ftsmc_bench_begin/end around one synthetic call per
//    phase (FTSMC_BENCH_FULL_RUN=0): the script counts the instructions in
//    QEMU's `-d exec,nochain -singlestep` trace between the two markers.
#include <cstdint>

#include "bench_report.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/reference.hpp"
#include "scenario.hpp"
#include "semihost.hpp"

namespace {

volatile uint32_t* const kSystCsr = reinterpret_cast<volatile uint32_t*>(0xE000E010u);
volatile uint32_t* const kSystRvr = reinterpret_cast<volatile uint32_t*>(0xE000E014u);
volatile uint32_t* const kSystCvr = reinterpret_cast<volatile uint32_t*>(0xE000E018u);

void systick_start() {
  *kSystRvr = 0x00FFFFFFu;
  *kSystCvr = 0u;
  *kSystCsr = 0x5u;  // enable, processor clock, no interrupt
}
inline uint32_t systick_now() { return *kSystCvr; }
// SysTick counts down, 24 bits.
inline uint32_t ticks_between(uint32_t a, uint32_t b) { return (a - b) & 0x00FFFFFFu; }

void line(const char* key, uint32_t v) { ftsmc::mcu::report_line(key, v); }

struct Stat {
  uint32_t n = 0, min = 0xFFFFFFFFu, max = 0;
  uint32_t sum_lo = 0, sum_hi = 0;  // 64-bit sum in two words
  void add(uint32_t v) {
    ++n;
    if (v < min) min = v;
    if (v > max) max = v;
    const uint32_t lo = sum_lo + v;
    if (lo < sum_lo) ++sum_hi;
    sum_lo = lo;
  }
  void print(const char* prefix) const {
    char key[48];
    const char* suffix[] = {"_n", "_min_ticks", "_max_ticks", "_sum_ticks_lo", "_sum_ticks_hi"};
    const uint32_t vals[] = {n, min, max, sum_lo, sum_hi};
    for (int i = 0; i < 5; ++i) {
      int k = 0;
      for (const char* p = prefix; *p != '\0'; ++p) key[k++] = *p;
      for (const char* p = suffix[i]; *p != '\0'; ++p) key[k++] = *p;
      key[k] = '\0';
      line(key, vals[i]);
    }
  }
};

}  // namespace

extern "C" __attribute__((noinline)) void ftsmc_bench_begin(uint32_t id) {
  __asm volatile("" ::"r"(id) : "memory");
}
extern "C" __attribute__((noinline)) void ftsmc_bench_end(uint32_t id) {
  __asm volatile("" ::"r"(id) : "memory");
}

// Results land here so that the calls are not dead.
volatile float g_sink;

int main() {
  using namespace ftsmc;
  const law::Params& p = law::kPaperParams;
  const PaperReference ref;
  systick_start();

  // Synthetic calls: armed at the paper's initial state, then one step per
  // phase with q~ = (0.01, -0.01) rad and dq~ = (0.02, -0.02) rad/s.
  const mcu::PlantState x0 = mcu::paper_initial_state();
  law::State st;
  if (law::arm(p, st, {x0.q_rad, x0.dq_radps}, ref.sample(0.0f)) != law::Fault::kNone) return 1;
  const float times[3] = {0.5f, 3.0f, 7.0f};
  const char* names[3] = {"synthetic_tvsmc_reaching_ticks", "synthetic_tvsmc_ticks",
                          "synthetic_ntsmc_ticks"};
  {
    // Empty bracket: the measurement's own overhead.
    const uint32_t a = systick_now();
    ftsmc_bench_begin(0);
    ftsmc_bench_end(0);
    const uint32_t b = systick_now();
    line("empty_bracket_ticks", ticks_between(a, b));
  }
  for (int i = 0; i < 3; ++i) {
    const RefSample r = ref.sample(times[i]);
    const law::Measurement m{r.q_rad + Vec2{0.01f, -0.01f}, r.dq_radps + Vec2{0.02f, -0.02f}};
    const uint32_t a = systick_now();
    ftsmc_bench_begin(static_cast<uint32_t>(i + 1));
    const law::Command c = law::step(p, st, times[i], m, r);
    ftsmc_bench_end(static_cast<uint32_t>(i + 1));
    const uint32_t b = systick_now();
    g_sink = c.torque_Nm[0];
    if (c.fault != law::Fault::kNone) return 2;
    line(names[i], ticks_between(a, b));
  }
  {
    const uint32_t a = systick_now();
    ftsmc_bench_begin(4);
    const RefSample r = ref.sample(3.0f);
    ftsmc_bench_end(4);
    const uint32_t b = systick_now();
    g_sink = r.q_rad[0];
    line("synthetic_reference_ticks", ticks_between(a, b));
  }

  // The same three calls with delay compensation for one and for two
  // periods (the predictor's cost: one nominal-model evaluation and a 2x2
  // solve per period, no extra sin_cos), the torque history that of a
  // running loop: the paper's torque near the initial state.
  for (int32_t d = 1; d <= law::kMaxDelayPeriods; ++d) {
    law::Params pd = p;
    pd.delay_periods = d;
    pd.period_s = 1e-3f;
    // With the disturbance estimate, its update from a pending prediction
    // included: the costliest compensated step.
    pd.disturbance_gain = 0.1f;
    law::State sd;
    if (law::arm(pd, sd, {x0.q_rad, x0.dq_radps}, ref.sample(0.0f)) != law::Fault::kNone) return 1;
    sd.u_hist_Nm[0] = Vec2{-8.4f, -6.8f};
    sd.u_hist_Nm[1] = Vec2{-8.3f, -6.7f};
    sd.dist_excess_radps2 = Vec2{4.0f, -3.0f};
    for (int i = 0; i < 3; ++i) {
      const RefSample r = ref.sample(times[i]);
      const law::Measurement m{r.q_rad + Vec2{0.01f, -0.01f}, r.dq_radps + Vec2{0.02f, -0.02f}};
      sd.dq_next_radps = m.dq_radps + Vec2{-0.003f, 0.002f};
      sd.dist_gain_next_per_s = sd.dist_gain_per_s;
      const law::State keep = sd;  // the same history for every phase
      const uint32_t id = static_cast<uint32_t>(5 + 3 * (d - 1) + i);
      ftsmc_bench_begin(id);
      const law::Command c = law::step(pd, sd, times[i], m, r);
      ftsmc_bench_end(id);
      sd = keep;
      g_sink = c.torque_Nm[0];
      if (c.fault != law::Fault::kNone) return 2;
    }
  }

#if FTSMC_BENCH_FULL_RUN
  // The closed-loop scenario (as scenario.cpp, bounded-v case: the printed
  // v = 5 faults at 2.5 s and would leave the NTSMC phase unmeasured),
  // timing every step.
  const mcu::ScenarioConfig cfg = mcu::bounded_v_case();
  const law::Params& pc = cfg.params;
  Stat stat[3];
  Stat ref_stat;
  mcu::PlantState x = x0;
  law::State s;
  for (uint32_t k = 0; k < cfg.steps; ++k) {
    const float t = static_cast<float>(k) / 1000.0f;
    const law::Measurement m{x.q_rad, x.dq_radps};
    const uint32_t r0 = systick_now();
    const RefSample r = ref.sample(t);
    const uint32_t r1 = systick_now();
    ref_stat.add(ticks_between(r0, r1));
    if (k == 0 && law::arm(pc, s, m, r) != law::Fault::kNone) return 3;
    const uint32_t a = systick_now();
    const law::Command c = law::step(pc, s, t, m, r);
    const uint32_t b = systick_now();
    if (c.fault != law::Fault::kNone) return 4;
    stat[static_cast<int>(c.phase) - 1].add(ticks_between(a, b));
    if (!mcu::plant_step(kPaperTrueModel, cfg.disturbance, x, t, cfg.dt_s, cfg.substeps,
                         c.torque_Nm)) {
      return 5;
    }
  }
  {
    // Bracket overhead for the loop's reads (no call in between).
    const uint32_t a = systick_now();
    const uint32_t b = systick_now();
    line("loop_empty_ticks", ticks_between(a, b));
  }
  stat[0].print("run_tvsmc_reaching");
  stat[1].print("run_tvsmc");
  stat[2].print("run_ntsmc");
  ref_stat.print("run_reference");

  // The same closed loop with one period of delay and the law's delay
  // compensation and its disturbance estimate (scenario.cpp, compensated_case: the plant applies the
  // previous period's command), timing every compensated step.
  {
    mcu::ScenarioConfig cd = mcu::compensated_case();
    // With the disturbance estimate (ftsmc-dc's filter gain): its cost in
    // every step of the loop.
    cd.params.disturbance_gain = 0.1f;
    Stat dc[3];
    mcu::PlantState xd = x0;
    law::State sd;
    Vec2 pending{};
    for (uint32_t k = 0; k < cd.steps; ++k) {
      const float t = static_cast<float>(k) / 1000.0f;
      const law::Measurement m{xd.q_rad, xd.dq_radps};
      const RefSample r = ref.sample(t);
      if (k == 0 && law::arm(cd.params, sd, m, r) != law::Fault::kNone) return 6;
      const uint32_t a = systick_now();
      const law::Command c = law::step(cd.params, sd, t, m, r);
      const uint32_t b = systick_now();
      if (c.fault != law::Fault::kNone) return 7;
      dc[static_cast<int>(c.phase) - 1].add(ticks_between(a, b));
      const Vec2 applied = pending;
      pending = c.torque_Nm;
      if (!mcu::plant_step(kPaperTrueModel, cd.disturbance, xd, t, cd.dt_s, cd.substeps, applied)) {
        return 8;
      }
    }
    dc[0].print("run_dc_tvsmc_reaching");
    dc[1].print("run_dc_tvsmc");
    dc[2].print("run_dc_ntsmc");
  }
#endif
  mcu::semihost_write0("bench=end\n");
  return 0;
}
