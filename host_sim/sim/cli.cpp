#include "cli.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>

#include <signal.h>
#include <sys/stat.h>

namespace ftsmc::cli {

bool parse_double(const char* s, double& out) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s, &end);
  if (errno != 0 || *end != '\0' || !std::isfinite(v)) return false;
  out = v;
  return true;
}

bool parse_float(const char* s, float& out) {
  double d = 0;
  if (!parse_double(s, d)) return false;
  const float f = static_cast<float>(d);
  if (!std::isfinite(f)) return false;
  out = f;
  return true;
}

bool parse_int(const char* s, int64_t& out) {
  if (s == nullptr || *s == '\0') return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s, &end, 10);
  if (errno != 0 || *end != '\0') return false;
  out = v;
  return true;
}

namespace {
struct FloatFlag {
  const char* name;
  float law::Params::*field;
};
// The law's float flags, one table for parsing and for law_flags_from.
constexpr FloatFlag kFloats[] = {
    {"--n", &law::Params::n},         {"--T", &law::Params::T_s},
    {"--tf", &law::Params::tf_s},     {"--K", &law::Params::K},
    {"--eps", &law::Params::eps},     {"--v", &law::Params::v},
    {"--tau-min", &law::Params::tau_min_s},
    {"--max-error", &law::Params::max_abs_error_rad},
    {"--layer-dt", &law::Params::layer_dt_s},
    {"--ntsmc-eps", &law::Params::ntsmc_eps},
    {"--dist-gain", &law::Params::disturbance_gain},
};
}  // namespace

std::string shortest_float(float x) {
  char buf[32];
  for (int digits = 1; digits <= 9; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, static_cast<double>(x));
    float back = 0.0f;
    if (parse_float(buf, back) && back == x) break;
  }
  return buf;
}

std::vector<std::string> law_flags_from(const law::Params& base, const law::Params& p) {
  std::vector<std::string> out;
  auto add = [&out](const char* flag, const std::string& value) {
    out.emplace_back(flag);
    out.push_back(value);
  };
  // The gain and the layer choice first, as the docs write a tuning.
  if (base.v != p.v) add("--v", shortest_float(p.v));
  if (base.ntsmc_layer != p.ntsmc_layer) {
    add("--ntsmc-layer", p.ntsmc_layer == law::NtsmcLayer::kScaledByOneOverN ? "bumpless" : "paper");
  }
  for (const auto& f : kFloats) {
    if (f.field != &law::Params::v && base.*(f.field) != p.*(f.field)) add(f.name, shortest_float(p.*(f.field)));
  }
  if (base.delay_periods != p.delay_periods) add("--delay-comp", std::to_string(p.delay_periods));
  if (base.beta_p1 != p.beta_p1) add("--beta-p1", std::to_string(p.beta_p1));
  if (base.beta_p2 != p.beta_p2) add("--beta-p2", std::to_string(p.beta_p2));
  if (base.nominal.m1_kg != p.nominal.m1_kg) add("--nominal-m1", shortest_float(p.nominal.m1_kg));
  if (base.nominal.m2_kg != p.nominal.m2_kg) add("--nominal-m2", shortest_float(p.nominal.m2_kg));
  return out;
}

int parse_law_flag(const std::string& flag, const char* value, law::Params& p, std::string& err) {
  for (const auto& f : kFloats) {
    if (flag == f.name) {
      if (!parse_float(value, p.*(f.field))) {
        err = flag + ": '" + (value ? value : "") + "' is not a finite number";
        return -1;
      }
      return 1;
    }
  }
  if (flag == "--nominal-m1" || flag == "--nominal-m2") {
    float& m = flag == "--nominal-m1" ? p.nominal.m1_kg : p.nominal.m2_kg;
    if (!parse_float(value, m)) {
      err = flag + ": '" + (value ? value : "") + "' is not a finite number";
      return -1;
    }
    return 1;
  }
  if (flag == "--ntsmc-layer") {
    const std::string v = value ? value : "";
    if (v == "paper") {
      p.ntsmc_layer = law::NtsmcLayer::kSameAsTvsmc;
    } else if (v == "bumpless") {
      p.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
    } else {
      err = flag + ": '" + v + "' is not 'paper' or 'bumpless'";
      return -1;
    }
    return 1;
  }
  if (flag == "--delay-comp") {
    int64_t v = 0;
    if (!parse_int(value, v) || v < 0 || v > law::kMaxDelayPeriods) {
      err = flag + ": '" + (value ? value : "") + "' is not 0, 1 or 2 (periods)";
      return -1;
    }
    p.delay_periods = static_cast<int32_t>(v);
    return 1;
  }
  if (flag == "--beta-p1" || flag == "--beta-p2") {
    int64_t v = 0;
    if (!parse_int(value, v) || v < INT32_MIN || v > INT32_MAX) {
      err = flag + ": '" + (value ? value : "") + "' is not a 32-bit integer";
      return -1;
    }
    (flag == "--beta-p1" ? p.beta_p1 : p.beta_p2) = static_cast<int32_t>(v);
    return 1;
  }
  return 0;
}

int parse_controller_flag(const std::string& flag, const char* value, baselines::Kind& kind,
                          baselines::CtcPdParams& ctc, baselines::BlSmcParams& bl, std::string& err) {
  const std::string v = value ? value : "";
  if (flag == "--law") {
    if (!baselines::kind_from_string(v.c_str(), kind)) {
      err = "--law: '" + v + "' is not ftsmc, ctc-pd, bl-smc or ntsmc";
      return -1;
    }
    return 1;
  }
  float* field = flag == "--ctc-wn"      ? &ctc.wn_radps
                 : flag == "--ctc-zeta"  ? &ctc.zeta
                 : flag == "--bl-lambda" ? &bl.lambda_radps
                 : flag == "--bl-k"      ? &bl.k_radps2
                 : flag == "--bl-phi"    ? &bl.phi_radps
                                         : nullptr;
  if (field == nullptr) return 0;
  if (!parse_float(value, *field)) {
    err = flag + ": '" + v + "' is not a finite number";
    return -1;
  }
  return 1;
}

const char* flag_for(law::ParamStatus s) {
  using S = law::ParamStatus;
  switch (s) {
    case S::kOk: return "";
    case S::kNonFinite: return "(parameters)";
    case S::kNNotAboveOne:
    case S::kNNotAboveTwo: return "--n";
    case S::kTNotPositive:
    case S::kTNotBeforeTf: return "--T";
    case S::kTfTooLarge: return "--tf";
    case S::kBetaP1NotPositiveOdd: return "--beta-p1";
    case S::kBetaP2NotPositiveOdd: return "--beta-p2";
    case S::kBetaNotBetweenOneAndTwo: return "--beta-p1/--beta-p2";
    case S::kKNotPositive: return "--K";
    case S::kEpsNotPositive: return "--eps";
    case S::kVNotPositive: return "--v";
    case S::kNominalModelInvalid: return "--nominal-m1/--nominal-m2";
    case S::kTauMinInvalid: return "--tau-min";
    case S::kErrorLimitInvalid: return "--max-error";
    case S::kVelocityLimitInvalid: return "(velocity limit)";
    case S::kLayerDtInvalid: return "--layer-dt";
    case S::kNtsmcLayerInvalid: return "--ntsmc-layer";
    case S::kDelayPeriodsInvalid: return "--delay-comp";
    case S::kPeriodInvalid: return "--rate-hz";
    case S::kNtsmcEpsInvalid: return "--ntsmc-eps";
    case S::kDisturbanceGainInvalid: return "--dist-gain";
  }
  return "(parameters)";
}

bool write_file_atomic(const std::string& path, const std::string& text) {
  if (path == "-") return std::fwrite(text.data(), 1, text.size(), stdout) == text.size();
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return false;
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    return std::fclose(f) == 0 && ok;
  }
  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

void install_stop_handler(void (*handler)(int)) {
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

const char* law_flags_help() {
  return "  --n X          TVSMC exponent n (> 2)                       [3]\n"
         "  --T X          alpha switching time T, 0 < T < tf [s]       [1]\n"
         "  --tf X         convergence time tf [s]                      [5]\n"
         "  --beta-p1 N    beta numerator (odd)                         [5]\n"
         "  --beta-p2 N    beta denominator (odd), p2 < p1 < 2 p2       [3]\n"
         "  --K X          NTSMC gain K (> 0)                           [10]\n"
         "  --eps X        boundary layer thickness (> 0)               [0.001]\n"
         "  --v X          switching gain v (> 0)                       [5]\n"
         "  --ntsmc-layer paper|bumpless  NTSMC boundary layer eps or eps/n [paper]\n"
         "  --layer-dt X   sampling-aware TVSMC layer: eps(t) = max(eps, X (tf-t) v); 0 off [0]\n"
         "  --ntsmc-eps X  the NTSMC phase's own layer; the TVSMC layer moves from eps at T\n"
         "                 to the matching one at tf; 0: from eps and --ntsmc-layer  [0]\n"
         "  --delay-comp N predict the state N periods ahead (0, 1, 2) from the torques\n"
         "                 already commanded and the nominal model; 0 off      [0]\n"
         "  --dist-gain X  delay compensation's disturbance estimate: the last period's\n"
         "                 prediction error, filter gain in [0, 1]; 0 off     [0]\n"
         "  --tau-min X    floor on tf - t in the TVSMC division [s]    [0.01]\n"
         "  --max-error X  largest accepted |q - q_d| [rad], <= 20      [10]\n"
         "  --nominal-m1 X controller's nominal m1 [kg]                 [0.3]\n"
         "  --nominal-m2 X controller's nominal m2 [kg]                 [0.5]\n";
}

}  // namespace ftsmc::cli
