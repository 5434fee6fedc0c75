// Service mode (ControlConfig::service): what the control task keeps for
// the motion supervisor (motion/supervisor.hpp) and for the SDO server of
// its own node, whose objects (0x2000, 0x2001, 0x2100, 0x2101:
// task/controller_od.hpp) read and write this state.
//
// A write of 0x2000:1 (the motion controlword) queues the command with the
// arguments of 0x2000:2..4; the next cycle's motion::step applies it, and
// the SDO answer waits for its verdict: a refusal answers with its abort
// code (task/motion_aborts.hpp), an accepted move once its torque check
// ends (the check's refusal, or the move active), any other command at
// once. A new request to the server drops a waiting answer (the client has
// given up on it); the command itself goes on.
//
// The configuration record (motion/config.hpp) reaches the task through
// ConfigStorage, passed to start(): loaded there, stored by 0x1010:1 and
// 0x1011:1. It is called at start and from the SDO server only, never on
// the cycle path.
#pragma once

#include <cstdint>

#include "ftsmc/hal/storage.hpp"
#include "ftsmc/math.hpp"
#include "ftsmc/motion/config.hpp"
#include "ftsmc/motion/supervisor.hpp"

namespace ftsmc::task {

// What an OD write accessor returns when the SDO answer waits for the
// cycle (no CiA 301 abort code is 1).
constexpr uint32_t kSdoAnswerDeferred = 1;

// A hal::RecordStore of any backend behind three plain function pointers
// (no virtual call; the store's type stays out of the task's type). The
// defaults are the caller's: the task passes its ControlConfig's law and
// limits.
struct ConfigStorage {
  void* store = nullptr;
  motion::LoadReport (*load)(void*, motion::Config& out, const motion::Config& defaults) = nullptr;
  motion::StoreReport (*save)(void*, const motion::Config&) = nullptr;
  motion::StoreReport (*restore_defaults)(void*, const motion::Config& defaults) = nullptr;
};

// The ConfigStorage of `store`, which must outlive every task given it.
template <class Slots>
ConfigStorage config_storage(hal::RecordStore<Slots>& store) {
  using S = hal::RecordStore<Slots>;
  ConfigStorage c;
  c.store = &store;
  c.load = [](void* s, motion::Config& out, const motion::Config& d) { return motion::load(*static_cast<S*>(s), out, d); };
  c.save = [](void* s, const motion::Config& in) { return motion::store(*static_cast<S*>(s), in); };
  c.restore_defaults = [](void* s, const motion::Config& d) { return motion::restore_defaults(*static_cast<S*>(s), d); };
  return c;
}

struct Service {
  // The configuration record's storage (nullptr: none; 0x1010 and 0x1011
  // are then refused) and what start() loaded from it (0x2102).
  const ConfigStorage* storage = nullptr;
  motion::LoadReport boot{motion::ConfigSource::kDefaultsBackendFailed, hal::StorageStatus::kBackendFailed, {}};
  // ControlConfig's law and limits as start() found them: what a missing or
  // unusable record falls back to and what 0x1011 stores.
  motion::Config defaults;
  motion::Params params;  // the supervisor's, copied from ControlConfig at start and on each configuration write
  motion::State state;
  // The supervisor is stepped: service mode, the task running.
  bool stepping = false;
  // 0x2000: the last controlword written and the arguments of the next one.
  uint16_t controlword = 0;
  Vec2 q_target_rad;
  float D_s = 0.0f;
  // A command queued for the next cycle; command_applied: the last cycle's
  // step took it (command is then what it took).
  bool has_command = false;
  bool command_applied = false;
  motion::CommandFrame command;
  // The SDO answer to 0x2000:1 waits: for the cycle that applies the
  // command (queued), then for the end of a move's torque check (checking).
  bool answer_queued = false;
  bool answer_checking = false;
  // 0x2001, from the last cycle.
  motion::Output out;
  motion::CommandRefusal last_refusal = motion::CommandRefusal::kNone;
  motion::MoveRefusal last_move_refusal = motion::MoveRefusal::kNone;
  uint32_t last_move_detail = 0;

  void note_refusal(motion::CommandRefusal r, motion::MoveRefusal m, uint32_t detail) {
    last_refusal = r;
    last_move_refusal = m;
    last_move_detail = detail;
  }
};

// The OD accessors' context: the service state (nullptr: a task without
// service mode, or the compile-time defaults of the table).
struct ServiceObjects {
  Service* service = nullptr;
};

}  // namespace ftsmc::task
