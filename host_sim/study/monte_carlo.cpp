#include "monte_carlo.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "rng.hpp"

namespace ftsmc::study {

namespace {
constexpr double kTwoPi = 6.283185307179586;
}

sim::Config config_for_run(const Scenario& s, uint64_t seed, uint64_t index, RunResult& d) {
  sim::Config c = s.base;
  d.index = index;
  d.seed = sim::derive_seed(seed, index);
  sim::Rng rng(d.seed);
  // The order of the draws is part of the format: never reorder (a seed
  // would give other runs).
  d.m1 = rng.uniform(s.m1_kg.lo, s.m1_kg.hi);
  d.m2 = rng.uniform(s.m2_kg.lo, s.m2_kg.hi);
  const double paper_amp[2] = {0.3, 0.2};
  for (int i = 0; i < 2; ++i) d.ud_amp[i] = paper_amp[i] * rng.uniform(s.ud_scale.lo, s.ud_scale.hi);
  for (int i = 0; i < 2; ++i) {
    const double ph = rng.uniform(0.0, kTwoPi);
    d.ud_phase[i] = s.random_ud_phase ? ph : c.plant.ud_phase_rad[i];
  }
  const plant::TwoLinkPlant::State x0 = plant::TwoLinkPlant::paper_initial_state();
  for (int i = 0; i < 2; ++i) d.q0[i] = x0.q_rad[i] + rng.uniform(-s.q0_spread_rad, s.q0_spread_rad);
  for (int i = 0; i < 2; ++i) {
    d.dq0[i] = x0.dq_radps[i] + rng.uniform(-s.dq0_spread_radps, s.dq0_spread_radps);
  }
  d.noise_q = rng.uniform(s.noise_q_rad.lo, s.noise_q_rad.hi);
  d.noise_dq = rng.uniform(s.noise_dq_radps.lo, s.noise_dq_radps.hi);
  d.delay = s.delay_lo + rng.below(s.delay_hi - s.delay_lo + 1);
  d.rate_hz = s.rates_hz.empty() ? c.rate_hz : s.rates_hz[rng.below(static_cast<uint32_t>(s.rates_hz.size()))];
  const uint64_t noise_seed = rng.next();

  c.plant.m1_kg = d.m1;
  c.plant.m2_kg = d.m2;
  for (int i = 0; i < 2; ++i) {
    c.plant.ud_amp_Nm[i] = d.ud_amp[i];
    c.plant.ud_phase_rad[i] = d.ud_phase[i];
    c.x0.q_rad[i] = d.q0[i];
    c.x0.dq_radps[i] = d.dq0[i];
  }
  c.x0.t_s = 0.0;
  c.noise_q_rad = d.noise_q;
  c.noise_dq_radps = d.noise_dq;
  c.noise_seed = noise_seed;
  c.delay_samples = d.delay;
  c.rate_hz = d.rate_hz;
  c.plant.substeps =
      static_cast<uint32_t>(std::max(1.0, std::ceil(1.0 / (d.rate_hz * s.max_substep_s) - 1e-9)));
  d.gain = sim::switching_gain(c);
  return c;
}

RunResult run_one(const Scenario& s, uint64_t seed, uint64_t index) {
  RunResult r;
  const sim::Config c = config_for_run(s, seed, index, r);
  const double tf = static_cast<double>(c.law.tf_s);
  const double dt = 1.0 / c.rate_hz;
  double sum_u2 = 0.0, tv = 0.0, last_out = -1.0, t_end = 0.0, u_prev[2] = {0.0, 0.0};
  const double lim = c.torque_limit_Nm;
  uint64_t n = 0, n_sat = 0;
  const sim::Summary sum = sim::run(c, [&](const sim::Sample& x) {
    double e = 0.0;
    bool sat = false;
    for (int i = 0; i < 2; ++i) {
      e = std::max(e, std::fabs(x.q_rad[i] - static_cast<double>(x.qd_rad[i])));
      double u = static_cast<double>(x.u_applied_Nm[i]);
      if (lim > 0.0 && std::fabs(u) >= lim) {
        u = std::clamp(u, -lim, lim);  // as the loop's actuator does
        sat = true;
      }
      sum_u2 += u * u;
      r.peak_u = std::max(r.peak_u, std::fabs(u));
      if (n > 0) tv += std::fabs(u - u_prev[i]);
      u_prev[i] = u;
    }
    n_sat += sat ? 1 : 0;
    if (!(e <= s.band_rad)) last_out = x.t_s;
    if (x.t_s > tf) r.max_e_after_tf = std::max(r.max_e_after_tf, e);
    t_end = x.t_s;
    ++n;
  });
  r.e_tf = std::max(std::fabs(sum.e_tf[0]), std::fabs(sum.e_tf[1]));
  r.rms_u = n ? std::sqrt(sum_u2 / (2.0 * static_cast<double>(n))) : 0.0;
  r.chatter = t_end > 0.0 ? tv / t_end : 0.0;
  r.sat_frac = n ? static_cast<double>(n_sat) / static_cast<double>(n) : 0.0;
  r.t_converge = last_out < 0.0 ? 0.0 : std::min(last_out + dt, t_end);
  r.max_minv_d = std::max(sum.max_minv_d[0], sum.max_minv_d[1]);
  r.sliding_bound_ok = sum.sliding_bound_ok;
  r.fault = sum.first_fault;
  // A fault zeroes the torque and the arm falls: the errors after it are
  // the plant's, and such a run never counts as converged.
  r.converged = r.fault == law::Fault::kNone && r.max_e_after_tf <= s.band_rad;
  return r;
}

std::vector<RunResult> run_all(const Scenario& s, uint64_t seed, uint64_t n, unsigned threads,
                               bool progress) {
  std::vector<RunResult> out(n);
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<uint64_t>(threads, std::max<uint64_t>(n, 1)));
  std::atomic<uint64_t> next{0}, done{0};
  auto worker = [&]() {
    for (;;) {
      const uint64_t i = next.fetch_add(1);
      if (i >= n) return;
      out[i] = run_one(s, seed, i);
      done.fetch_add(1);
    }
  };
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < threads; ++k) pool.emplace_back(worker);
  const bool bar = progress && ::isatty(2);
  if (bar) {
    // This thread reports; the pool works. With one thread it works too.
    std::thread self(worker);
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      const uint64_t d = done.load();
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const int w = 30;
      const int fill = n ? static_cast<int>(static_cast<double>(w) * static_cast<double>(d) / static_cast<double>(n)) : w;
      const double eta = d ? el * static_cast<double>(n - d) / static_cast<double>(d) : 0.0;
      std::fprintf(stderr, "\r[%.*s%*s] %llu/%llu  %.0f s elapsed, ETA %.0f s ", fill,
                   "##############################", w - fill, "", static_cast<unsigned long long>(d),
                   static_cast<unsigned long long>(n), el, eta);
      std::fflush(stderr);
      if (d >= n) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    std::fputc('\n', stderr);
    self.join();
  } else {
    worker();
  }
  for (auto& t : pool) t.join();
  return out;
}

const char* const kCsvHeader =
    "scenario,law,index,seed,m1,m2,ud_amp1,ud_amp2,ud_phase1,ud_phase2,q01,q02,dq01,dq02,"
    "noise_q,noise_dq,delay,rate_hz,gain,e_tf,max_e_after_tf,t_converge,rms_u,peak_u,chatter,"
    "sat_frac,max_minv_d,sliding_bound_ok,converged,fault\n";

std::string csv_row(const RunResult& r, const char* law_name, const char* scenario) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "%s,%s,%llu,%llu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%.9g,"
                "%.9g,%.9e,%.9e,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%d,%s\n",
                scenario, law_name, static_cast<unsigned long long>(r.index),
                static_cast<unsigned long long>(r.seed), r.m1, r.m2, r.ud_amp[0], r.ud_amp[1],
                r.ud_phase[0], r.ud_phase[1], r.q0[0], r.q0[1], r.dq0[0], r.dq0[1], r.noise_q,
                r.noise_dq, r.delay, r.rate_hz, r.gain, r.e_tf, r.max_e_after_tf, r.t_converge,
                r.rms_u, r.peak_u, r.chatter, r.sat_frac, r.max_minv_d, r.sliding_bound_ok ? 1 : 0,
                r.converged ? 1 : 0, law::to_string(r.fault));
  return buf;
}

std::string to_csv(const std::vector<RunResult>& rs, const char* law_name, const char* scenario,
                   bool header) {
  std::string s = header ? kCsvHeader : "";
  for (const auto& r : rs) s += csv_row(r, law_name, scenario);
  return s;
}

}  // namespace ftsmc::study
