// Monte Carlo over the plant and the loop, with ftsmc-sim's closed loop
// (sim::run) as a library: one process, runs spread over std::threads.
//
// Reproducible: run i draws everything from its own generator seeded with
// sim::derive_seed(seed, i), and rows are written in index order, so the
// same seed gives the same CSV bytes whatever the number of threads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "closed_loop.hpp"

namespace ftsmc::study {

struct Interval {
  double lo = 0.0;
  double hi = 0.0;
};

// What varies from run to run; each is drawn uniformly from its interval
// (the rate from the list).
struct Scenario {
  sim::Config base;               // controller, gains, nominal model, duration, torque limit
  Interval m1_kg{0.15, 0.45};     // true masses: +-50 % of the nominal 0.3 / 0.5 kg
  Interval m2_kg{0.25, 0.75};
  Interval ud_scale{0.0, 2.0};    // u_d amplitude as a multiple of the paper's (0.3, 0.2) N m, per joint
  bool random_ud_phase = true;    // phases uniform in [0, 2 pi) (else the paper's)
  double q0_spread_rad = 0.2;     // initial q: the paper's +- this, per joint
  double dq0_spread_radps = 0.3;  // initial dq: the paper's +- this
  Interval noise_q_rad{0.0, 0.0}; // standard deviation of the position noise, per run
  Interval noise_dq_radps{0.0, 0.0};
  uint32_t delay_lo = 0, delay_hi = 2;  // samples, inclusive
  std::vector<double> rates_hz{1000.0};
  // Convergence: max |q~| over [tf, end] within band_rad and no fault.
  // For the time to converge: the first time after which max |q~| stays
  // within band_rad to the end of the run.
  double band_rad = 0.02;
  // RK4 sub-steps: enough that each is at most this long (the plant's
  // fastest closed-loop dynamics are ~0.1 s; 0.25 ms steps change e(tf) by
  // < 1e-9 rad against 0.1 ms).
  double max_substep_s = 0.25e-3;
};

struct RunResult {
  uint64_t index = 0;
  uint64_t seed = 0;
  double m1 = 0, m2 = 0, ud_amp[2] = {0, 0}, ud_phase[2] = {0, 0};
  double q0[2] = {0, 0}, dq0[2] = {0, 0};
  double noise_q = 0, noise_dq = 0;
  uint32_t delay = 0;
  double rate_hz = 0;
  double gain = 0;              // v (or BL-SMC's k); 0 for CTC-PD
  double e_tf = 0;              // max over joints of |q~(tf)|
  double max_e_after_tf = 0;    // max |q~| over t > tf
  double t_converge = 0;        // into band_rad for good; duration if never
  // Torque figures are of the torque the plant receives: the command after
  // the delay line and the actuator saturation (Config::torque_limit_Nm).
  double rms_u = 0, peak_u = 0; // [N m]
  double chatter = 0;           // total variation of that torque per second, summed over joints [N m/s]
  double sat_frac = 0;          // share of samples with a joint at the torque limit
  double max_minv_d = 0;        // max over the run and joints of |M0^-1 d|
  bool sliding_bound_ok = false;
  bool converged = false;
  law::Fault fault = law::Fault::kNone;
};

// The Config of run i (exposed for tests): the scenario's base with the
// draws of run i applied.
sim::Config config_for_run(const Scenario& s, uint64_t seed, uint64_t index, RunResult& draws);

RunResult run_one(const Scenario& s, uint64_t seed, uint64_t index);

// Runs n runs on `threads` threads (0: hardware concurrency). progress: a
// bar with ETA on stderr, only if stderr is a terminal.
std::vector<RunResult> run_all(const Scenario& s, uint64_t seed, uint64_t n, unsigned threads,
                               bool progress);

extern const char* const kCsvHeader;
std::string csv_row(const RunResult& r, const char* law_name, const char* scenario);
std::string to_csv(const std::vector<RunResult>& rs, const char* law_name, const char* scenario,
                   bool header = true);

}  // namespace ftsmc::study
