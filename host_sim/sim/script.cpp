#include "script.hpp"

#include <cctype>
#include <cstring>
#include <limits>
#include <sstream>

#include "cli.hpp"
#include "ftsmc/task/controller_od.hpp"

namespace ftsmc::sim {

namespace {

// The client's slug (host_sim/client/ftsmc_client/eds.py): lower case, each
// run of other characters one '-', none at the ends.
std::string slug(const char* text) {
  std::string out;
  bool dash = false;
  for (const char* p = text; *p != '\0'; ++p) {
    const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(*p)));
    if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9')) {
      if (dash && !out.empty()) out += '-';
      dash = false;
      out += c;
    } else {
      dash = true;
    }
  }
  return out;
}

bool is_config_index(uint16_t index) {
  return index == task::od::kLawParametersIndex || index == task::od::kLimitsIndex;
}

bool parse_u32(const std::string& s, uint32_t& out) {
  if (s.empty() || s.size() > 10) return false;
  uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10u + static_cast<uint64_t>(c - '0');
  }
  if (v > std::numeric_limits<uint32_t>::max()) return false;
  out = static_cast<uint32_t>(v);
  return true;
}

bool parse_value(canopen::od::DataType type, const std::string& s, uint32_t& raw, std::string& why) {
  using canopen::od::DataType;
  if (type == DataType::kReal32) {
    float f = 0.0f;
    if (!cli::parse_float(s.c_str(), f)) {
      why = "value '" + s + "': expected a finite float32";
      return false;
    }
    raw = task::od::bits_of(f);
    return true;
  }
  int64_t n = 0;
  if (!cli::parse_int(s.c_str(), n)) {
    why = "value '" + s + "': expected an integer";
    return false;
  }
  const int64_t lo = canopen::od::type_min(type), hi = canopen::od::type_max(type);
  if (n < lo || n > hi) {
    why = "value " + s + ": outside the object's type range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return false;
  }
  raw = static_cast<uint32_t>(n) & canopen::od::mask_of(type);
  return true;
}

}  // namespace

bool config_object(const std::string& name, uint16_t& index, uint8_t& sub, canopen::od::DataType& type) {
  for (const auto& e : task::od::kDictionary) {
    if (!is_config_index(e.index) || e.sub == 0 || !canopen::od::writable(e.access)) continue;
    if (slug(e.object_name) + "." + slug(e.name) != name) continue;
    index = e.index;
    sub = e.sub;
    type = e.type;
    return true;
  }
  return false;
}

std::string config_name(uint16_t index, uint8_t sub) {
  const auto* e = task::od::kDictionary.find(index, sub);
  if (e == nullptr || !is_config_index(index)) return "";
  return slug(e->object_name) + "." + slug(e->name);
}

std::string format_value(canopen::od::DataType type, uint32_t raw) {
  if (type == canopen::od::DataType::kReal32) return cli::shortest_float(task::od::float_of(raw));
  return std::to_string(canopen::od::value_of(type, raw));
}

std::string format_command(const ScriptCommand& c) {
  std::string s = std::to_string(c.k) + " ";
  switch (c.op) {
    case ScriptOp::kMove:
      return s + "move " + cli::shortest_float(c.q_rad[0]) + " " + cli::shortest_float(c.q_rad[1]) + " " +
             cli::shortest_float(c.D_s);
    case ScriptOp::kHold: return s + "hold";
    case ScriptOp::kStop: return s + "stop";
    case ScriptOp::kFaultReset: return s + "reset";
    case ScriptOp::kEnd: return s + "end";
    case ScriptOp::kSet: {
      const auto* e = task::od::kDictionary.find(c.index, c.sub);
      return s + "set " + config_name(c.index, c.sub) + " " +
             (e == nullptr ? std::to_string(c.raw) : format_value(e->type, c.raw));
    }
  }
  return s;
}

bool parse_script(const std::string& text, Script& out, ScriptError& err) {
  out = Script{};
  std::istringstream in(text);
  std::string line;
  int n = 0;
  uint32_t last_k = 0;
  const auto fail = [&](const std::string& why) {
    err.line = n;
    err.reason = why;
    return false;
  };
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string x; words >> x;) w.push_back(x);
    if (w.empty()) continue;
    if (out.has_end) return fail("a command after the end line");
    ScriptCommand c;
    c.line = n;
    if (!parse_u32(w[0], c.k)) return fail("cycle index '" + w[0] + "': expected an integer in [0, 4294967295]");
    if (c.k < last_k) {
      return fail("cycle index " + w[0] + " is before the previous line's " + std::to_string(last_k) +
                  " (the cycle indices must not decrease)");
    }
    if (w.size() < 2) return fail("a cycle index without a command");
    const std::string& op = w[1];
    const auto args = [&](size_t count) {
      return w.size() == count + 2 ? std::string()
                                   : op + ": expected " + std::to_string(count) + " argument" +
                                         (count == 1 ? "" : "s") + ", got " + std::to_string(w.size() - 2);
    };
    std::string bad;
    if (op == "move") {
      if (!(bad = args(3)).empty()) return fail(bad + " (move Q1 Q2 D)");
      float* dst[3] = {&c.q_rad[0], &c.q_rad[1], &c.D_s};
      for (int i = 0; i < 3; ++i) {
        if (!cli::parse_float(w[2 + i].c_str(), *dst[i])) {
          return fail("move: '" + w[2 + i] + "': expected a finite float32");
        }
      }
      c.op = ScriptOp::kMove;
    } else if (op == "hold" || op == "stop" || op == "reset" || op == "end") {
      if (!(bad = args(0)).empty()) return fail(bad);
      c.op = op == "hold" ? ScriptOp::kHold : op == "stop" ? ScriptOp::kStop : op == "reset" ? ScriptOp::kFaultReset
                                                                                          : ScriptOp::kEnd;
    } else if (op == "set") {
      if (!(bad = args(2)).empty()) return fail(bad + " (set NAME VALUE)");
      canopen::od::DataType type{};
      if (!config_object(w[2], c.index, c.sub, type)) {
        return fail("set: '" + w[2] + "' is no writable object of 0x2100 / 0x2101 (names as ftsmc-client's)");
      }
      std::string why;
      if (!parse_value(type, w[3], c.raw, why)) return fail("set " + w[2] + ": " + why);
      c.name = w[2];
      c.op = ScriptOp::kSet;
    } else if (op == "waypoint") {
      return fail("waypoint: reserved for the waypoint RPDO (K waypoint T_US Q1_RAW Q2_RAW), not in this build");
    } else {
      return fail("unknown command '" + op + "' (move, hold, stop, reset, set, end)");
    }
    last_k = c.k;
    if (c.op == ScriptOp::kEnd) {
      if (!out.commands.empty() && out.commands.back().k >= c.k) {
        return fail("end at cycle " + w[0] + ": the run ends before cycle " + w[0] +
                    ", so a command at that cycle is never applied");
      }
      out.has_end = true;
      out.end_k = c.k;
      if (c.k == 0) return fail("end at cycle 0: a run has at least one cycle");
      continue;
    }
    out.commands.push_back(c);
  }
  return true;
}

}  // namespace ftsmc::sim
