// ftsmc-sim: the paper's scenario (or a variant) in closed loop, in process.
// Writes a CSV trajectory and a JSON summary. Exit 0 on a completed run,
// 1 if the controller faulted, 2 on bad flags or parameters (nothing is
// written then).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "cli.hpp"
#include "closed_loop.hpp"

namespace {

const char* kUsage =
    "usage: ftsmc-sim [flags]\n"
    "Runs the paper's two-link scenario in closed loop and reports the result.\n"
    "Controller parameters:\n"
    "%s"
    "Controller (the baselines share --nominal-m1/-m2 and --max-error; ntsmc uses --K --beta-p1\n"
    "--beta-p2 --eps --v):\n"
    "  --law NAME        ftsmc | ctc-pd | bl-smc | ntsmc                  [ftsmc]\n"
    "  --ctc-wn X        CTC-PD natural frequency [rad/s]                  [8]\n"
    "  --ctc-zeta X      CTC-PD damping ratio                              [1]\n"
    "  --bl-lambda X     BL-SMC surface slope [rad/s]                      [4]\n"
    "  --bl-k X          BL-SMC switching gain [rad/s^2]                   [19.5]\n"
    "  --bl-phi X        BL-SMC boundary layer [rad/s]                     [0.5]\n"
    "Simulation:\n"
    "  --torque-limit X  actuator saturation per joint [N m] (0: none)     [0]\n"
    "  --noise-q X       Gaussian noise on q, standard deviation [rad]     [0]\n"
    "  --noise-dq X      Gaussian noise on dq, standard deviation [rad/s]  [0]\n"
    "  --noise-seed N    seed of the noise stream                          [1]\n"
    "  --ud-amp1 X, --ud-amp2 X      disturbance amplitudes [N m]          [0.3, 0.2]\n"
    "  --ud-phase1 X, --ud-phase2 X  disturbance phases [rad]              [pi/6, pi/3]\n"
    "  --duration X      simulated time [s]                                [10]\n"
    "  --rate-hz X       controller sample rate [Hz]                       [1000]\n"
    "  --delay-samples N samples between measurement and applied torque    [0]\n"
    "  --wire            quantize feedback and torque like the CAN bus\n"
    "  --encoder-cpr N   quantize position to N counts/rev (0: off)        [0]\n"
    "  --substeps N      RK4 steps per control period                      [10]\n"
    "  --true-m1 X       true plant m1 [kg]                                [0.5]\n"
    "  --true-m2 X       true plant m2 [kg]                                [0.8]\n"
    "  --no-disturbance  no external disturbance u_d\n"
    "  --plant double|float  the true plant in double (reference) or in float,\n"
    "                    as in the MCU images (integer --rate-hz)           [double]\n"
    "  --pick-v MARGIN   choose v >= MARGIN x max|M0^-1 d| along the run, then run with it\n"
    "Service mode (docs/ftsmc-sim.md, \"Command scripts\"):\n"
    "  --script FILE     run the motion supervisor as ftsmc-controller --service does: hold the start\n"
    "                    pose, apply FILE's timed commands at their cycles; the CSV gains the\n"
    "                    supervisor's columns, the summary each command's outcome; the run ends at the\n"
    "                    script's end line, else after --duration, else --settle after its last command\n"
    "  --settle S        without an end line or --duration: run S s past the last command [2]\n"
    "Output:\n"
    "  --csv FILE            trajectory, one row per sample\n"
    "  --summary-json FILE   summary (- for stdout)\n";

int fail(const std::string& msg) {
  std::fprintf(stderr, "ftsmc-sim: %s\n", msg.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ftsmc;
  sim::Config cfg;
  std::string csv_path, json_path;
  double pick_margin = 0.0;
  std::string script_path;
  double settle_s = 2.0;
  bool duration_set = false;

  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "-h" || flag == "--help") {
      std::printf(kUsage, cli::law_flags_help());
      return 0;
    }
    if (flag == "--wire") { cfg.wire = true; continue; }
    if (flag == "--no-disturbance") { cfg.plant.disturbance = false; continue; }
    if (i + 1 >= argc) return fail(flag + ": missing value (see --help)");
    const char* value = argv[++i];
    std::string err;
    const int r = cli::parse_law_flag(flag, value, cfg.law, err);
    if (r < 0) return fail(err);
    if (r > 0) continue;
    const int rc = cli::parse_controller_flag(flag, value, cfg.controller, cfg.ctc, cfg.bl, err);
    if (rc < 0) return fail(err);
    if (rc > 0) continue;
    double d = 0;
    int64_t n = 0;
    if (flag == "--duration") {
      if (!cli::parse_double(value, d) || !(d > 0.0) || d > 3600.0)
        return fail("--duration: must be a number in (0, 3600] s");
      cfg.duration_s = d;
      duration_set = true;
    } else if (flag == "--script") {
      script_path = value;
    } else if (flag == "--settle") {
      if (!cli::parse_double(value, d) || !(d >= 0.0) || d > 3600.0)
        return fail("--settle: must be a number in [0, 3600] s");
      settle_s = d;
    } else if (flag == "--rate-hz") {
      if (!cli::parse_double(value, d) || !(d >= 10.0) || d > 100000.0)
        return fail("--rate-hz: must be a number in [10, 100000] Hz");
      cfg.rate_hz = d;
    } else if (flag == "--delay-samples") {
      if (!cli::parse_int(value, n) || n < 0 || n > 1000)
        return fail("--delay-samples: must be an integer in [0, 1000]");
      cfg.delay_samples = static_cast<uint32_t>(n);
    } else if (flag == "--encoder-cpr") {
      if (!cli::parse_int(value, n) || n < 0 || n > (int64_t{1} << 30))
        return fail("--encoder-cpr: must be an integer in [0, 2^30]");
      cfg.encoder_cpr = static_cast<uint32_t>(n);
    } else if (flag == "--substeps") {
      if (!cli::parse_int(value, n) || n < 1 || n > 10000)
        return fail("--substeps: must be an integer in [1, 10000]");
      cfg.plant.substeps = static_cast<uint32_t>(n);
    } else if (flag == "--true-m1" || flag == "--true-m2") {
      if (!cli::parse_double(value, d) || !(d > 0.0))
        return fail(flag + ": must be a mass > 0 kg");
      (flag == "--true-m1" ? cfg.plant.m1_kg : cfg.plant.m2_kg) = d;
    } else if (flag == "--torque-limit") {
      if (!cli::parse_double(value, d) || !(d >= 0.0)) return fail("--torque-limit: must be a number >= 0 N m");
      cfg.torque_limit_Nm = d;
    } else if (flag == "--noise-q" || flag == "--noise-dq") {
      if (!cli::parse_double(value, d) || !(d >= 0.0) || d > 1.0)
        return fail(flag + ": must be a standard deviation in [0, 1]");
      (flag == "--noise-q" ? cfg.noise_q_rad : cfg.noise_dq_radps) = d;
    } else if (flag == "--noise-seed") {
      if (!cli::parse_int(value, n) || n < 0) return fail("--noise-seed: must be an integer >= 0");
      cfg.noise_seed = static_cast<uint64_t>(n);
    } else if (flag == "--ud-amp1" || flag == "--ud-amp2") {
      if (!cli::parse_double(value, d) || !(d >= 0.0) || d > 1000.0)
        return fail(flag + ": must be an amplitude in [0, 1000] N m");
      cfg.plant.ud_amp_Nm[flag == "--ud-amp1" ? 0 : 1] = d;
    } else if (flag == "--ud-phase1" || flag == "--ud-phase2") {
      if (!cli::parse_double(value, d) || std::fabs(d) > 100.0)
        return fail(flag + ": must be a phase in [-100, 100] rad");
      cfg.plant.ud_phase_rad[flag == "--ud-phase1" ? 0 : 1] = d;
    } else if (flag == "--pick-v") {
      if (!cli::parse_double(value, d) || !(d >= 1.0) || d > 10.0)
        return fail("--pick-v: margin must be a number in [1, 10]");
      pick_margin = d;
    } else if (flag == "--plant") {
      const std::string v = value;
      if (v != "double" && v != "float") return fail("--plant: must be 'double' or 'float'");
      cfg.float_plant = v == "float";
    } else if (flag == "--csv") {
      csv_path = value;
    } else if (flag == "--summary-json") {
      json_path = value;
    } else {
      return fail("unknown flag '" + flag + "' (see --help)");
    }
  }
  if (cfg.float_plant && cfg.rate_hz != std::floor(cfg.rate_hz)) {
    return fail("--plant: float needs an integer --rate-hz");
  }
  sim::Script script;
  if (!script_path.empty()) {
    std::ifstream f(script_path);
    if (!f) return fail("--script: cannot read " + script_path + ": " + std::strerror(errno));
    std::ostringstream text;
    text << f.rdbuf();
    sim::ScriptError se;
    if (!sim::parse_script(text.str(), script, se)) {
      return fail(script_path + ":" + std::to_string(se.line) + ": " + se.reason);
    }
    if (cfg.controller != baselines::Kind::kFtsmc) return fail("--script: service mode runs --law ftsmc only");
    if (cfg.rate_hz != std::floor(cfg.rate_hz) || cfg.rate_hz > 10000.0) {
      return fail("--script: service mode needs an integer --rate-hz in [10, 10000] (the controller's)");
    }
    if (pick_margin > 0.0) return fail("--script: not with --pick-v");
    cfg.script = &script;
    if (script.has_end) {
      cfg.samples = script.end_k;
    } else if (!duration_set) {
      const uint32_t last = script.commands.empty() ? 0u : script.commands.back().k;
      cfg.duration_s = static_cast<double>(last) / cfg.rate_hz + settle_s;
    }
    cfg.duration_s = cfg.samples > 0 ? static_cast<double>(cfg.samples - 1) / cfg.rate_hz : cfg.duration_s;
  }
  std::string bad_flag;
  const std::string bad = sim::validate_controller(cfg, bad_flag);
  if (!bad.empty()) return fail(bad_flag + ": " + bad);

  if (pick_margin > 0.0 && cfg.controller != baselines::Kind::kFtsmc &&
      cfg.controller != baselines::Kind::kNtsmc) {
    return fail("--pick-v: picks v, which only --law ftsmc and ntsmc have");
  }
  if (pick_margin > 0.0) {
    const sim::VPick pk = sim::pick_v(cfg, pick_margin);
    std::fprintf(stderr, "ftsmc-sim: picked v = %.9g after %d runs (max |M0^-1 d| = %.4g, margin %.3g)%s\n",
                 static_cast<double>(pk.v), pk.runs, pk.max_minv_d, pick_margin,
                 pk.ok ? "" : " -- margin NOT met");
    cfg.law.v = pk.v;
    if (!pk.ok) return fail("--pick-v: no v met the margin within the iteration limit");
  }
  std::string csv;
  if (!csv_path.empty()) {
    csv.reserve(static_cast<size_t>(cfg.duration_s * cfg.rate_hz + 2) * 200);
    csv += cfg.script != nullptr ? sim::kServiceCsvHeader : sim::kCsvHeader;
  }
  const sim::Summary sum = sim::run(cfg, [&](const sim::Sample& s) {
    if (csv_path.empty()) return;
    // The controller's view of the loop (what ftsmc-controller logs too).
    if (cfg.script != nullptr) {
      sim::append_service_csv_row(csv, s.t_s, s.y, RefSample{s.qd_rad, s.dqd_radps, {}}, s.u_cmd_Nm, s.s, s.phase,
                                  sim::ServiceColumns{static_cast<uint8_t>(s.motion_state), s.time_to_tf_s, s.command,
                                                      static_cast<uint8_t>(s.refusal),
                                                      static_cast<uint8_t>(s.move_refusal)});
      return;
    }
    sim::append_csv_row(csv, s.t_s, s.y, RefSample{s.qd_rad, s.dqd_radps, {}}, s.u_cmd_Nm, s.s,
                        s.phase);
  });
  if (!csv_path.empty() && !cli::write_file_atomic(csv_path, csv)) {
    std::fprintf(stderr, "ftsmc-sim: cannot write %s: %s\n", csv_path.c_str(), std::strerror(errno));
    return 1;
  }
  std::string json = sim::summary_json(cfg, sum);
  if (cfg.script != nullptr) {
    // Service mode: each command's outcome, after the summary's fields.
    std::string j = ",\n  \"stopped\": " + std::string(sum.stopped ? "true" : "false") + ",\n  \"commands\": [";
    for (size_t i = 0; i < sum.outcomes.size(); ++i) {
      const sim::CommandOutcome& o = sum.outcomes[i];
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s\n    {\"line\": %d, \"k\": %u, \"command\": \"", i ? "," : "", o.line, o.k);
      j += buf;
      j += o.text;
      if (o.answered) {
        std::snprintf(buf, sizeof buf, "\", \"outcome\": \"%s\", \"abort\": \"0x%08X\", \"k_answer\": %u}",
                      o.abort == 0 ? "accepted" : "refused", o.abort, o.k_answer);
      } else {
        std::snprintf(buf, sizeof buf, "\", \"outcome\": \"unanswered\"}");
      }
      j += buf;
    }
    j += "\n  ]\n}\n";
    json.resize(json.rfind("\n}"));
    json += j;
  }
  if (!json_path.empty() && !cli::write_file_atomic(json_path, json)) {
    std::fprintf(stderr, "ftsmc-sim: cannot write %s: %s\n", json_path.c_str(), std::strerror(errno));
    return 1;
  }
  if (json_path.empty()) std::fputs(json.c_str(), stdout);
  if (sum.first_fault != law::Fault::kNone) {
    std::fprintf(stderr, "ftsmc-sim: controller fault '%s' at sample %u\n",
                 law::to_string(sum.first_fault), sum.first_fault_sample);
    return 1;
  }
  return 0;
}
