// Command scripts: the timed commands of a service-mode run (docs/ftsmc-sim.md,
// "Command scripts"), one per line, keyed by the cycle index k at which the
// motion supervisor takes the command. ftsmc-sim --script runs one
// in-process; ftsmc-controller --service --script-out writes the commands
// it applied in the same format, so that a run driven over the bus replays
// in-process with the same flags.
//
//   K move Q1 Q2 D      move to (Q1, Q2) rad in D s (0x2000:2..4, then 0x2000:1 = 1)
//   K hold              0x2000:1 = 2
//   K stop              0x2000:1 = 3 (the run ends: quick stop)
//   K reset             0x2000:1 = 4 (fault reset)
//   K set NAME VALUE    a configuration write by its client name (0x2100 / 0x2101)
//   K end               the run ends before cycle K (K cycles: 0 .. K-1)
//   # ...               a comment, also after a command
// K is non-decreasing down the file; commands of one K are applied in file
// order. Values are float32 as on the wire (REAL32; INTEGER32 / UNSIGNED8
// objects take integers). `waypoint` lines are reserved for the waypoint
// RPDO (K waypoint T_US Q1_RAW Q2_RAW) and refused until it exists.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ftsmc/canopen/od_types.hpp"

namespace ftsmc::sim {

enum class ScriptOp : uint8_t { kMove, kHold, kStop, kFaultReset, kSet, kEnd };

struct ScriptCommand {
  uint32_t k = 0;
  ScriptOp op = ScriptOp::kHold;
  float q_rad[2] = {0.0f, 0.0f};  // move
  float D_s = 0.0f;               // move
  std::string name;               // set: the client's name of the object
  uint16_t index = 0;             // set: the object
  uint8_t sub = 0;
  uint32_t raw = 0;               // set: the value's bits as on the wire
  int line = 0;                   // in the file, from 1 (0: not from a file)
};

struct Script {
  std::vector<ScriptCommand> commands;  // without the end line
  bool has_end = false;
  uint32_t end_k = 0;
};

struct ScriptError {
  int line = 0;
  std::string reason;
};

// Strict: false with the first error's line and reason.
bool parse_script(const std::string& text, Script& out, ScriptError& err);

// One line of the format (no newline); floats in the fewest digits that
// parse back to the same float.
std::string format_command(const ScriptCommand& c);

// The configuration object of a client name (slug(object) "." slug(name),
// as host_sim/client reads the EDS), e.g. law-parameters.v: false when no
// writable object of 0x2100 / 0x2101 has that name.
bool config_object(const std::string& name, uint16_t& index, uint8_t& sub, canopen::od::DataType& type);
// The client name of a configuration object ("" when none).
std::string config_name(uint16_t index, uint8_t sub);
// The value of raw bits of an object's type, as the format writes it.
std::string format_value(canopen::od::DataType type, uint32_t raw);

}  // namespace ftsmc::sim
