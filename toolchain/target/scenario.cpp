#include "scenario.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "ftsmc/math.hpp"
#include "ftsmc/model.hpp"
#include "ftsmc/reference.hpp"
#include "ftsmc/task/cycle.hpp"
#include "float_plant.hpp"

namespace ftsmc {
namespace mcu {

PlantState paper_initial_state() { return plant::float_paper_initial_state(); }

bool plant_step(const TwoLinkParams& p, bool dist, PlantState& x, float t0_s, float dt_s,
                uint32_t substeps, const Vec2& u) {
  return plant::float_plant_step(p, dist, x, t0_s, dt_s, substeps, u);
}

Summary run_scenario(const ScenarioConfig& cfg) {
  const law::Params& params = cfg.params;
  const PaperReference ref;
  Summary s;
  s.v = params.v;
  PlantState x = paper_initial_state();
  // The firmware's cycle (task/cycle.hpp) with open limits: this plant has
  // no bus that could garble a frame, and the law checks the speed itself.
  task::Cycle cycle(params);
  task::CycleLimits lim;
  lim.feedback.max_abs_velocity_radps = std::numeric_limits<float>::max();
  lim.feedback.dt_s = cfg.dt_s;
  lim.torque_limit_Nm = std::numeric_limits<float>::max();
  cycle.reset(lim);
  task::CycleInput in;
  task::CycleOutput out;
  // t_k = k / rate is correctly rounded: t = 1 s (= T) and t = 5 s (= tf)
  // are hit exactly, unlike k * 1e-3f.
  const float rate_hz = 1.0f / cfg.dt_s;
  const float rate_rounded = static_cast<float>(static_cast<uint32_t>(rate_hz + 0.5f));
  // The delay line between the law and the plant: pending[0] is applied
  // next, the newest command enters at pending[delay - 1].
  const uint32_t delay = cfg.delay_samples < static_cast<uint32_t>(law::kMaxDelayPeriods)
                             ? cfg.delay_samples
                             : static_cast<uint32_t>(law::kMaxDelayPeriods);
  Vec2 pending[law::kMaxDelayPeriods] = {};

  for (uint32_t k = 0; k < cfg.steps; ++k) {
    const float t = static_cast<float>(k) / rate_rounded;
    in.k = k;
    in.t_s = t;
    in.m = law::Measurement{x.q_rad, x.dq_radps};
    cycle.step(in, ref, out);
    const law::Command& c = out.cmd;
    if (out.fault != TaskFault::kNone) {
      // kLawFault (arming or step): the plant's state is finite (plant_step
      // stops the run otherwise), so no plausibility fault can occur.
      s.fault = out.fault == TaskFault::kLawFault ? static_cast<law::Fault>(out.detail)
                                                  : law::Fault::kNonFiniteMeasurement;
      s.fault_step = k;
      return s;
    }
    for (int i = 0; i < 2; ++i) {
      const float au = abs_f(c.torque_Nm[i]);
      if (au > s.max_abs_u[i]) s.max_abs_u[i] = au;
      s.sum_sq_u[i] += c.torque_Nm[i] * c.torque_Nm[i] * cfg.dt_s;
      if (t > params.tf_s) {
        const float ae = abs_f(c.error_rad[i]);
        const float ade = abs_f(c.derror_radps[i]);
        if (ae > s.max_abs_e_after_tf[i]) s.max_abs_e_after_tf[i] = ae;
        if (ade > s.max_abs_de_after_tf[i]) s.max_abs_de_after_tf[i] = ade;
      }
    }
    if (t == params.tf_s) {
      s.e_tf = c.error_rad;
      s.de_tf = c.derror_radps;
    }
    s.e_final = c.error_rad;
    Vec2 applied = c.torque_Nm;
    if (delay > 0u) {
      applied = pending[0];
      for (uint32_t j = 0; j + 1u < delay; ++j) pending[j] = pending[j + 1u];
      pending[delay - 1u] = c.torque_Nm;
    }
    if (!plant_step(kPaperTrueModel, cfg.disturbance, x, t, cfg.dt_s, cfg.substeps, applied)) {
      s.plant_ok = false;
      s.fault_step = k;
      return s;
    }
    s.steps = k + 1;
    s.t_final_s = static_cast<float>(k + 1) / rate_rounded;
  }
  s.q_final = x.q_rad;
  s.dq_final = x.dq_radps;
  return s;
}

ScenarioConfig paper_case() { return ScenarioConfig{}; }

ScenarioConfig bounded_v_case() {
  ScenarioConfig c;
  c.params.v = kBoundedV;
  // The project's recommended 1 kHz configuration (docs/paper-reproduction.md):
  // without the sampling-aware layer the thin fixed layer chatters at 1 kHz,
  // and a chattering loop turns one-ulp libm differences into different
  // trajectories, which no host-vs-target comparison can pin down.
  c.params.layer_dt_s = 1e-3f;
  c.params.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  return c;
}

ScenarioConfig compensated_case() {
  ScenarioConfig c = bounded_v_case();
  c.delay_samples = 1;
  c.params.delay_periods = 1;
  c.params.period_s = c.dt_s;
  return c;
}

int run_image_cases(LineSink put, void* ctx) {
  const Summary paper = run_scenario(paper_case());
  write_summary("paper", paper, put, ctx);
  const Summary bounded = run_scenario(bounded_v_case());
  write_summary("recommended", bounded, put, ctx);
  const Summary compensated = run_scenario(compensated_case());
  write_summary("recommended_dc", compensated, put, ctx);
  return exit_status(bounded);
}

int exit_status(const Summary& s) {
  if (!s.plant_ok) return 20;
  if (s.fault != law::Fault::kNone) return 1 + static_cast<int>(s.fault);
  return 0;
}

// ---- formatting: integers only, no printf, no double ----

int format_u32(uint32_t x, char* buf) {
  char tmp[12];
  int n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + x % 10u);
    x /= 10u;
  } while (x != 0u);
  for (int i = 0; i < n; ++i) buf[i] = tmp[n - 1 - i];
  buf[n] = '\0';
  return n;
}

int format_hex32(uint32_t x, char* buf) {
  static const char kHex[] = "0123456789abcdef";
  buf[0] = '0';
  buf[1] = 'x';
  for (int i = 0; i < 8; ++i) buf[2 + i] = kHex[(x >> (28 - 4 * i)) & 0xfu];
  buf[10] = '\0';
  return 10;
}

// Exact decimal expansion of the float, rounded (half up) to 9 significant
// digits, which identify any float uniquely: x = m 2^e2 is written as the
// integer W = m 2^e2 (e2 >= 0) or W = m 5^-e2 with a decimal point -e2
// places from the right (e2 < 0), in a 13-word big integer (5^149 2^24 <
// 2^370), and W's digits come from repeated division by 10^9.
int format_float(float x, char* buf) {
  uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  char* p = buf;
  const bool neg = (bits >> 31) != 0u;
  const uint32_t ex = (bits >> 23) & 0xffu;
  const uint32_t man = bits & 0x7fffffu;
  if (ex == 0xffu) {
    const char* t = man != 0u ? "nan" : (neg ? "-inf" : "inf");
    const int n = static_cast<int>(std::strlen(t));
    std::memcpy(buf, t, static_cast<size_t>(n) + 1u);
    return n;
  }
  if (neg) *p++ = '-';
  if (ex == 0u && man == 0u) {
    std::memcpy(p, "0.00000000e+00", 15);
    return static_cast<int>(p - buf) + 14;
  }
  const uint32_t m = ex == 0u ? man : (man | 0x800000u);
  const int32_t e2 = ex == 0u ? -149 : static_cast<int32_t>(ex) - 150;

  constexpr int kWords = 13;
  uint32_t w[kWords] = {m};
  int nw = 1;
  int32_t dexp = 0;  // x = W 10^dexp
  if (e2 >= 0) {
    for (int32_t i = 0; i < e2; ++i) {
      uint32_t carry = 0;
      for (int j = 0; j < nw; ++j) {
        const uint32_t nv = (w[j] << 1) | carry;
        carry = w[j] >> 31;
        w[j] = nv;
      }
      if (carry != 0u) w[nw++] = carry;
    }
  } else {
    for (int32_t i = 0; i < -e2; ++i) {
      uint64_t carry = 0;
      for (int j = 0; j < nw; ++j) {
        const uint64_t v = static_cast<uint64_t>(w[j]) * 5u + carry;
        w[j] = static_cast<uint32_t>(v);
        carry = v >> 32;
      }
      if (carry != 0u) w[nw++] = static_cast<uint32_t>(carry);
    }
    dexp = e2;
  }
  // Base-1e9 chunks, least significant first.
  uint32_t chunks[16];
  int nc = 0;
  while (nw > 0) {
    uint64_t rem = 0;
    for (int j = nw - 1; j >= 0; --j) {
      const uint64_t cur = (rem << 32) | w[j];
      w[j] = static_cast<uint32_t>(cur / 1000000000u);
      rem = cur % 1000000000u;
    }
    chunks[nc++] = static_cast<uint32_t>(rem);
    while (nw > 0 && w[nw - 1] == 0u) --nw;
  }
  char d[16 * 9 + 2];
  int nd = 0;
  {
    char tmp[12];
    const int n = format_u32(chunks[nc - 1], tmp);
    std::memcpy(d, tmp, static_cast<size_t>(n));
    nd = n;
    for (int c = nc - 2; c >= 0; --c) {
      uint32_t v = chunks[c];
      for (int k = 8; k >= 0; --k) {
        d[nd + k] = static_cast<char>('0' + v % 10u);
        v /= 10u;
      }
      nd += 9;
    }
  }
  int32_t e10 = nd - 1 + dexp;
  constexpr int kSig = 9;
  if (nd > kSig) {
    if (d[kSig] >= '5') {
      int i = kSig - 1;
      while (i >= 0 && d[i] == '9') d[i--] = '0';
      if (i >= 0) {
        ++d[i];
      } else {
        d[0] = '1';
        ++e10;
      }
    }
  } else {
    for (int i = nd; i < kSig; ++i) d[i] = '0';
  }
  *p++ = d[0];
  *p++ = '.';
  for (int i = 1; i < kSig; ++i) *p++ = d[i];
  *p++ = 'e';
  *p++ = e10 < 0 ? '-' : '+';
  const uint32_t ae = static_cast<uint32_t>(e10 < 0 ? -e10 : e10);
  if (ae < 10u) *p++ = '0';
  p += format_u32(ae, p);
  *p = '\0';
  return static_cast<int>(p - buf);
}

namespace {

const char* g_prefix = "";

struct LineBuf {
  char s[96];
  int n = 0;
  void add(const char* t) {
    while (*t != '\0' && n < static_cast<int>(sizeof s) - 1) s[n++] = *t++;
    s[n] = '\0';
  }
};

void put_u32(LineSink put, void* ctx, const char* key, uint32_t v) {
  LineBuf l;
  char num[16];
  format_u32(v, num);
  l.add(g_prefix);
  l.add(key);
  l.add("=");
  l.add(num);
  put(l.s, ctx);
}

void put_str(LineSink put, void* ctx, const char* key, const char* v) {
  LineBuf l;
  l.add(g_prefix);
  l.add(key);
  l.add("=");
  l.add(v);
  put(l.s, ctx);
}

void put_float(LineSink put, void* ctx, const char* key, float v) {
  char num[32];
  format_float(v, num);
  LineBuf l;
  l.add(g_prefix);
  l.add(key);
  l.add("=");
  l.add(num);
  put(l.s, ctx);
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  format_hex32(bits, num);
  LineBuf h;
  h.add(g_prefix);
  h.add(key);
  h.add(".hex=");
  h.add(num);
  put(h.s, ctx);
}

void put_vec(LineSink put, void* ctx, const char* key, const Vec2& v) {
  char k[48];
  const int n = static_cast<int>(std::strlen(key));
  std::memcpy(k, key, static_cast<size_t>(n));
  k[n] = '_';
  k[n + 2] = '\0';
  k[n + 1] = '0';
  put_float(put, ctx, k, v[0]);
  k[n + 1] = '1';
  put_float(put, ctx, k, v[1]);
}

// Sets the line prefix for the duration of one writer call.
struct PrefixScope {
  explicit PrefixScope(const char* p) { g_prefix = p; }
  ~PrefixScope() { g_prefix = ""; }
};

}  // namespace

SummaryLines::SummaryLines(const char* name, LineSink put, void* ctx) : put_(put), ctx_(ctx) {
  int n = 0;
  while (name[n] != '\0' && n < 22) {
    prefix_[n] = name[n];
    ++n;
  }
  prefix_[n++] = '.';
  prefix_[n] = '\0';
}
void SummaryLines::u32(const char* key, uint32_t v) const {
  PrefixScope p(prefix_);
  put_u32(put_, ctx_, key, v);
}
void SummaryLines::str(const char* key, const char* v) const {
  PrefixScope p(prefix_);
  put_str(put_, ctx_, key, v);
}
void SummaryLines::f32(const char* key, float v) const {
  PrefixScope p(prefix_);
  put_float(put_, ctx_, key, v);
}
void SummaryLines::vec(const char* key, const Vec2& v) const {
  PrefixScope p(prefix_);
  put_vec(put_, ctx_, key, v);
}

void write_summary(const char* name, const Summary& s, LineSink put, void* ctx) {
  SummaryLines w(name, put, ctx);
  PrefixScope scope(w.prefix());
  put_str(put, ctx, "ftsmc_mcu_summary", "begin");
  put_u32(put, ctx, "steps", s.steps);
  put_u32(put, ctx, "fault", static_cast<uint32_t>(s.fault));
  put_str(put, ctx, "fault_name", law::to_string(s.fault));
  put_u32(put, ctx, "fault_step", s.fault_step);
  put_u32(put, ctx, "plant_ok", s.plant_ok ? 1u : 0u);
  put_float(put, ctx, "t_final_s", s.t_final_s);
  put_vec(put, ctx, "e_tf", s.e_tf);
  put_vec(put, ctx, "de_tf", s.de_tf);
  put_vec(put, ctx, "max_abs_e_after_tf", s.max_abs_e_after_tf);
  put_vec(put, ctx, "max_abs_de_after_tf", s.max_abs_de_after_tf);
  put_vec(put, ctx, "max_abs_u", s.max_abs_u);
  put_vec(put, ctx, "sum_sq_u", s.sum_sq_u);
  put_vec(put, ctx, "e_final", s.e_final);
  put_vec(put, ctx, "q_final", s.q_final);
  put_vec(put, ctx, "dq_final", s.dq_final);
  put_float(put, ctx, "v", s.v);
  put_u32(put, ctx, "exit_status", static_cast<uint32_t>(exit_status(s)));
  put_str(put, ctx, "ftsmc_mcu_summary", "end");
}

}  // namespace mcu
}  // namespace ftsmc
