// Command-line parsing shared by ftsmc-sim and ftsmc-controller: the law's
// parameters as flags, validated before anything is written.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ftsmc/baselines.hpp"
#include "ftsmc/law.hpp"

namespace ftsmc::cli {

// Parses a finite float / an integer; false on trailing garbage, overflow
// or a non-finite value.
bool parse_float(const char* s, float& out);
bool parse_double(const char* s, double& out);
bool parse_int(const char* s, int64_t& out);

// If `flag` is one of the law's flags (--n --T --tf --beta-p1 --beta-p2 --K
// --eps --v --tau-min --nominal-m1 --nominal-m2), consumes its value into
// `p` and returns 1; returns 0 if the flag is not a law flag; returns -1 and
// fills `err` if the value does not parse.
int parse_law_flag(const std::string& flag, const char* value, law::Params& p, std::string& err);

// The controller choice and the baselines' gains: --law NAME, --ctc-wn,
// --ctc-zeta, --bl-lambda, --bl-k, --bl-phi. Returns as parse_law_flag.
int parse_controller_flag(const std::string& flag, const char* value, baselines::Kind& kind,
                          baselines::CtcPdParams& ctc, baselines::BlSmcParams& bl, std::string& err);

// The flag to blame for a validation status, e.g. "--n" for kNNotAboveOne.
const char* flag_for(law::ParamStatus s);

// Writes `text` to `path`: "-" is stdout; a regular or new file is
// replaced atomically (temporary file + rename, so no partial file is ever
// left); anything else (/dev/null, a FIFO) is written in place, never
// renamed over (as root that would replace the device node).
bool write_file_atomic(const std::string& path, const std::string& text);

// Routes SIGINT and SIGTERM to `handler` (which should only set a flag),
// without SA_RESTART so that blocking calls return EINTR and loops see it.
void install_stop_handler(void (*handler)(int));

// Usage text for the law's flags.
const char* law_flags_help();

// The law flags (flag, value, flag, value, ...) that parse_law_flag needs to
// take `base` to `p`, in a fixed order (--v, --ntsmc-layer, then the other
// floats, --delay-comp, beta, the nominal masses); a float is printed with the fewest
// digits that parse back to the same float. Fields without a flag (the
// velocity limit, the period) are not compared.
std::vector<std::string> law_flags_from(const law::Params& base, const law::Params& p);

// The shortest %g text that parse_float reads back as `x`.
std::string shortest_float(float x);

}  // namespace ftsmc::cli
