// ftsmc-study: Monte Carlo over the plant and the loop, and the gain design
// over a mass interval (docs/study.md).
//
//   ftsmc-study mc [flags]      one CSV row per run (monte_carlo.hpp)
//   ftsmc-study design [flags]  v from a mass interval and a |u_d| bound (gain_design.hpp)
//   ftsmc-study prediction [flags]  the delay compensation's prediction error
//                               against |u| (prediction_error.hpp)
//
// Exit status: 0 ok; 1 a run faulted is NOT an error here (it is a row);
// design --check-v X exits 1 when X does not meet the bound; 2 bad flags.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "cli.hpp"
#include "closed_loop.hpp"
#include "gain_design.hpp"
#include "monte_carlo.hpp"
#include "prediction_error.hpp"

namespace {

using namespace ftsmc;

const char* kUsage =
    "usage: ftsmc-study mc|design|prediction [flags]\n"
    "Controller (as ftsmc-sim): --law ftsmc|ctc-pd|bl-smc|ntsmc, --ctc-wn --ctc-zeta --bl-lambda --bl-k\n"
    "  --bl-phi, and the law's flags:\n"
    "%s"
    "mc: Monte Carlo, one CSV row per run, in index order\n"
    "  --runs N            number of runs                                  [1000]\n"
    "  --seed N            run i uses derive_seed(seed, i)                 [1]\n"
    "  --threads N         worker threads (0: all cores)                   [0]\n"
    "  --m1 LO:HI          true m1 interval [kg]            [+-50%% of nominal: 0.15:0.45]\n"
    "  --m2 LO:HI          true m2 interval [kg]                          [0.25:0.75]\n"
    "  --ud-scale LO:HI    u_d amplitude / the paper's (0.3, 0.2) N m       [0:2]\n"
    "  --paper-ud-phase    phases pi/6, pi/3 (default: uniform per run)\n"
    "  --q0-spread X       initial q = paper's +- X [rad]                   [0.2]\n"
    "  --dq0-spread X      initial dq = paper's +- X [rad/s]                [0.3]\n"
    "  --noise-q LO:HI     position noise standard deviation [rad]         [0:0]\n"
    "  --noise-dq LO:HI    velocity noise standard deviation [rad/s]       [0:0]\n"
    "  --delay LO:HI       delay in samples, integers                      [0:2]\n"
    "  --rates A,B,...     control rates [Hz], one drawn per run           [1000]\n"
    "  --band X            error band [rad] for converged / t_converge     [0.02]\n"
    "  --wire              feedback and torque in the bus's integer units (the drive sim's\n"
    "                      encoder and velocity resolution, the int16 torque), as ftsmc-sim --wire\n"
    "  --torque-limit X    actuator saturation [N m] (0: none)             [0]\n"
    "  --duration X        simulated time [s]                              [10]\n"
    "  --scenario NAME     first CSV column                                [mc]\n"
    "  --csv FILE          output (default stdout)   --no-header   --no-progress\n"
    "design: v over a mass interval (worst case at the interval's vertices)\n"
    "  --m1 LO:HI --m2 LO:HI   true mass intervals [kg]                    [0.5:0.5, 0.8:0.8]\n"
    "  --ud-bound A1,A2    |u_d,i| <= Ai [N m]                              [0.3,0.2]\n"
    "  --margin X          v = X * bound, rounded up to 0.5                [1.2]\n"
    "  --q0-spread X --dq0-spread X   also the corners of the x0 box        [0, 0]\n"
    "  --torque-limit X    warn when the ideal motion needs more [N m]     [0]\n"
    "  --grid N            also an N x N mass grid (cross-check)           [0]\n"
    "  --check-v X         report whether X meets the bound; exit 1 if not\n"
    "prediction: the one-period prediction error of --delay-comp 1 against |u|, one CSV row per\n"
    "  bin, from one run of the paper's initial state and u_d with the true masses at each vertex\n"
    "  of --m1 x --m2 and one with the true masses equal to the nominal model (case \"exact\");\n"
    "  needs --delay 1:1 and --delay-comp 1 (with --rates: its first rate; --wire as mc)\n";

int fail(const std::string& msg) {
  std::fprintf(stderr, "ftsmc-study: %s\n", msg.c_str());
  return 2;
}

bool parse_interval(const char* s, study::Interval& out) {
  const char* colon = s ? std::strchr(s, ':') : nullptr;
  if (!colon) return false;
  const std::string a(s, colon), b(colon + 1);
  double lo = 0, hi = 0;
  if (!cli::parse_double(a.c_str(), lo) || !cli::parse_double(b.c_str(), hi) || lo > hi) return false;
  out = {lo, hi};
  return true;
}

bool parse_list(const char* s, std::vector<double>& out) {
  out.clear();
  std::string rest = s ? s : "";
  while (!rest.empty()) {
    const size_t c = rest.find(',');
    const std::string item = rest.substr(0, c);
    double d = 0;
    if (!cli::parse_double(item.c_str(), d)) return false;
    out.push_back(d);
    if (c == std::string::npos) break;
    rest = rest.substr(c + 1);
  }
  return !out.empty();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help") {
    std::printf(kUsage, cli::law_flags_help());
    return argc < 2 ? 2 : 0;
  }
  const std::string mode = argv[1];
  if (mode != "mc" && mode != "design" && mode != "prediction") {
    return fail("first argument must be mc, design or prediction (see --help)");
  }

  study::Scenario sc;
  study::DesignInput din;
  uint64_t runs = 1000, seed = 1;
  unsigned threads = 0;
  bool header = true, progress = true, m_given = false;
  std::string csv_path, scenario = "mc";
  double check_v = 0.0;
  bool have_check = false;

  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--no-header") { header = false; continue; }
    if (flag == "--no-progress") { progress = false; continue; }
    if (flag == "--paper-ud-phase") { sc.random_ud_phase = false; continue; }
    if (flag == "--wire") { sc.base.wire = true; continue; }
    if (i + 1 >= argc) return fail(flag + ": missing value");
    const char* value = argv[++i];
    std::string err;
    int r = cli::parse_law_flag(flag, value, sc.base.law, err);
    if (r == 0) r = cli::parse_controller_flag(flag, value, sc.base.controller, sc.base.ctc, sc.base.bl, err);
    if (r < 0) return fail(err);
    if (r > 0) continue;
    double d = 0;
    int64_t n = 0;
    study::Interval iv;
    if (flag == "--runs") {
      if (!cli::parse_int(value, n) || n < 1 || n > 10000000) return fail("--runs: integer in [1, 1e7]");
      runs = static_cast<uint64_t>(n);
    } else if (flag == "--seed") {
      if (!cli::parse_int(value, n) || n < 0) return fail("--seed: integer >= 0");
      seed = static_cast<uint64_t>(n);
    } else if (flag == "--threads") {
      if (!cli::parse_int(value, n) || n < 0 || n > 256) return fail("--threads: integer in [0, 256]");
      threads = static_cast<unsigned>(n);
    } else if (flag == "--m1" || flag == "--m2") {
      if (!parse_interval(value, iv) || !(iv.lo > 0.0)) return fail(flag + ": LO:HI with 0 < LO <= HI [kg]");
      (flag == "--m1" ? sc.m1_kg : sc.m2_kg) = iv;
      (flag == "--m1" ? din.m1_kg : din.m2_kg) = iv;
      m_given = true;
    } else if (flag == "--ud-scale") {
      if (!parse_interval(value, iv) || iv.lo < 0.0) return fail("--ud-scale: LO:HI with 0 <= LO <= HI");
      sc.ud_scale = iv;
    } else if (flag == "--q0-spread" || flag == "--dq0-spread") {
      if (!cli::parse_double(value, d) || d < 0.0 || d > 3.0) return fail(flag + ": number in [0, 3]");
      (flag == "--q0-spread" ? sc.q0_spread_rad : sc.dq0_spread_radps) = d;
      (flag == "--q0-spread" ? din.q0_spread_rad : din.dq0_spread_radps) = d;
    } else if (flag == "--noise-q" || flag == "--noise-dq") {
      if (!parse_interval(value, iv) || iv.lo < 0.0 || iv.hi > 1.0) return fail(flag + ": LO:HI within [0, 1]");
      (flag == "--noise-q" ? sc.noise_q_rad : sc.noise_dq_radps) = iv;
    } else if (flag == "--delay") {
      if (!parse_interval(value, iv) || iv.lo < 0.0 || iv.hi > 100.0 || iv.lo != static_cast<uint32_t>(iv.lo) ||
          iv.hi != static_cast<uint32_t>(iv.hi))
        return fail("--delay: LO:HI integers in [0, 100]");
      sc.delay_lo = static_cast<uint32_t>(iv.lo);
      sc.delay_hi = static_cast<uint32_t>(iv.hi);
    } else if (flag == "--rates") {
      if (!parse_list(value, sc.rates_hz)) return fail("--rates: comma-separated numbers");
      for (double x : sc.rates_hz)
        if (!(x >= 10.0 && x <= 100000.0)) return fail("--rates: each in [10, 100000] Hz");
    } else if (flag == "--band") {
      if (!cli::parse_double(value, d) || !(d > 0.0)) return fail("--band: number > 0 rad");
      sc.band_rad = d;
    } else if (flag == "--torque-limit") {
      if (!cli::parse_double(value, d) || d < 0.0) return fail("--torque-limit: number >= 0");
      sc.base.torque_limit_Nm = d;
      din.torque_limit_Nm = d;
    } else if (flag == "--duration") {
      if (!cli::parse_double(value, d) || !(d > 0.0) || d > 3600.0) return fail("--duration: in (0, 3600] s");
      sc.base.duration_s = d;
      din.duration_s = d;
    } else if (flag == "--scenario") {
      scenario = value;
      if (scenario.empty() || scenario.find_first_of(",\n\"") != std::string::npos)
        return fail("--scenario: a non-empty name without commas or quotes");
    } else if (flag == "--csv") {
      csv_path = value;
    } else if (flag == "--ud-bound") {
      std::vector<double> l;
      if (!parse_list(value, l) || l.size() != 2 || l[0] < 0.0 || l[1] < 0.0)
        return fail("--ud-bound: A1,A2 with both >= 0");
      din.ud_bound_Nm[0] = l[0];
      din.ud_bound_Nm[1] = l[1];
    } else if (flag == "--margin") {
      if (!cli::parse_double(value, d) || !(d > 0.0) || d > 100.0) return fail("--margin: in (0, 100]");
      din.margin = d;
    } else if (flag == "--grid") {
      if (!cli::parse_int(value, n) || n < 0 || n > 101) return fail("--grid: integer in [0, 101]");
      din.grid = static_cast<int>(n);
    } else if (flag == "--check-v") {
      if (!cli::parse_double(value, d) || !(d > 0.0)) return fail("--check-v: number > 0");
      check_v = d;
      have_check = true;
    } else {
      return fail("unknown flag '" + flag + "' (see --help)");
    }
  }
  std::string bad_flag;
  const std::string bad = sim::validate_controller(sc.base, bad_flag);
  if (!bad.empty()) return fail(bad_flag + ": " + bad);

  if (mode == "design") {
    if (!m_given) {
      // The paper's true masses as a point interval.
      din.m1_kg = {0.5, 0.5};
      din.m2_kg = {0.8, 0.8};
    }
    din.law = sc.base.law;
    const study::DesignResult r = study::design(din);
    std::printf(
        "{\n  \"m1\": [%.9g, %.9g], \"m2\": [%.9g, %.9g], \"ud_bound\": [%.9g, %.9g],\n"
        "  \"n\": %.9g, \"T\": %.9g, \"tf\": %.9g, \"x0_motions\": %d,\n"
        "  \"bound\": [%.9g, %.9g],\n  \"v_bound\": %.9g,\n  \"margin_asked\": %.9g,\n"
        "  \"v\": %.9g,\n  \"margin\": %.9g,\n"
        "  \"worst\": {\"t\": %.9g, \"m1\": %.9g, \"m2\": %.9g, \"joint\": %d},\n"
        "  \"grid\": %d, \"grid_max\": %.9g,\n"
        "  \"peak_torque_Nm\": %.9g, \"peak_torque_t\": %.9g, \"torque_limit_Nm\": %.9g, "
        "\"torque_warning\": %s\n}\n",
        din.m1_kg.lo, din.m1_kg.hi, din.m2_kg.lo, din.m2_kg.hi, din.ud_bound_Nm[0], din.ud_bound_Nm[1],
        static_cast<double>(din.law.n), static_cast<double>(din.law.T_s), static_cast<double>(din.law.tf_s),
        r.motions, r.bound[0], r.bound[1], r.v_bound, din.margin, r.v, r.margin, r.worst_t_s, r.worst_m1,
        r.worst_m2, r.worst_joint + 1, din.grid, r.grid_max, r.peak_torque_Nm, r.peak_torque_t_s,
        din.torque_limit_Nm, r.torque_warning ? "true" : "false");
    if (r.torque_warning) {
      std::fprintf(stderr,
                   "ftsmc-study: warning: with T = %g s and tf = %g s the ideal motion needs %.3g N m at "
                   "t = %.3g s, above the limit %.3g N m (Remark 3: larger T and tf need less)\n",
                   static_cast<double>(din.law.T_s), static_cast<double>(din.law.tf_s), r.peak_torque_Nm,
                   r.peak_torque_t_s, din.torque_limit_Nm);
    }
    if (have_check) {
      const bool ok = study::meets_bound(r, check_v);
      std::fprintf(stderr, "ftsmc-study: v = %.9g %s the bound %.6g (margin %.3g)\n", check_v,
                   ok ? "meets" : "FAILS", r.v_bound, check_v / r.v_bound);
      return ok ? 0 : 1;
    }
    return 0;
  }

  if (mode == "prediction") {
    if (sc.delay_lo != 1 || sc.delay_hi != 1 || sc.base.law.delay_periods != 1) {
      return fail("prediction: needs --delay 1:1 and --delay-comp 1");
    }
    sim::Config c = sc.base;
    c.delay_samples = 1;
    if (!sc.rates_hz.empty()) c.rate_hz = sc.rates_hz[0];
    struct Case {
      const char* name;
      double m1, m2;
    };
    const TwoLinkParams& nm = sc.base.law.nominal;
    const Case cases[] = {{"exact", nm.m1_kg, nm.m2_kg},
                          {"vertex", sc.m1_kg.lo, sc.m2_kg.lo},
                          {"vertex", sc.m1_kg.lo, sc.m2_kg.hi},
                          {"vertex", sc.m1_kg.hi, sc.m2_kg.lo},
                          {"vertex", sc.m1_kg.hi, sc.m2_kg.hi}};
    if (header) std::printf("case,m1,m2,u_lo,u_hi,n,median_err,p95_err,median_model\n");
    for (const Case& k : cases) {
      sim::Config ck = c;
      ck.plant.m1_kg = k.m1;
      ck.plant.m2_kg = k.m2;
      for (const study::PredictionBin& b : study::prediction_error(ck)) {
        std::printf("%s,%.9g,%.9g,%.9g,%s,%llu,%.6g,%.6g,%.6g\n", k.name, k.m1, k.m2, b.u_lo_Nm,
                    b.u_hi_Nm > 1e299 ? "inf" : std::to_string(b.u_hi_Nm).c_str(),
                    static_cast<unsigned long long>(b.n), b.median_err_radps, b.p95_err_radps,
                    b.median_model_radps);
      }
    }
    return 0;
  }

  const std::vector<study::RunResult> rs = study::run_all(sc, seed, runs, threads, progress);
  const std::string csv = study::to_csv(rs, baselines::to_string(sc.base.controller), scenario.c_str(), header);
  if (csv_path.empty()) {
    std::fwrite(csv.data(), 1, csv.size(), stdout);
  } else if (!cli::write_file_atomic(csv_path, csv)) {
    std::fprintf(stderr, "ftsmc-study: cannot write %s: %s\n", csv_path.c_str(), std::strerror(errno));
    return 1;
  }
  return 0;
}
