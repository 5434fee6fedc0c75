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
// A waypoint RPDO (0x200 + own node, canopen/pdo_map.hpp) is decoded when
// it arrives and kept in an inbox of kWaypointCapacity points; the next
// cycle pushes the inbox into the supervisor's queue before its step, whose
// update then enters the points that cycle reached. A frame
// refused on arrival (malformed, out of range, the inbox full) and a point
// the queue refuses are counted and the last refusal kept (0x2003); a PDO
// gets no answer. Several points per cycle are bounded by the inbox: the
// point beyond it is refused as kQueueFull and counted with the queue's
// overflows.
//
// The configuration record (motion/config.hpp) reaches the task through
// ConfigStorage, passed to start(): loaded there, stored by 0x1010:1 and
// 0x1011:1. It is called at start and from the SDO server only, never on
// the cycle path.
#pragma once

#include <cstdint>

#include "ftsmc/canopen/pdo_map.hpp"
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
  // The supervisor takes commands: service mode, the task running or
  // parked (task/running.hpp).
  bool stepping = false;
  // The task reached running once: a fault from then on parks it instead
  // of ending the run.
  bool has_run = false;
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
  // ... or, for a hold from stopped or a fault reset, for the walk of the
  // drives and the first cycle after it.
  bool answer_walk = false;
  // The supervisor's input of the cycle, and its output: 0x2001 reads the
  // last cycle's.
  motion::Input in;
  motion::Output out;
  motion::CommandRefusal last_refusal = motion::CommandRefusal::kNone;
  motion::MoveRefusal last_move_refusal = motion::MoveRefusal::kNone;
  uint32_t last_move_detail = 0;

  // Waypoints received by RPDO, not yet pushed to the queue (in order).
  motion::Waypoint inbox[motion::kWaypointCapacity];
  int32_t inbox_count = 0;
  uint32_t inbox_overflows = 0;  // points refused because the inbox was full
  // 0x2003: the last refusal of a waypoint (on arrival or by the queue) and
  // how many were refused in all; 0x2002: the last point decoded.
  motion::WaypointRefusal last_waypoint_refusal = motion::WaypointRefusal::kNone;
  uint32_t waypoints_refused = 0;
  canopen::WaypointPdo last_waypoint;

  void note_refusal(motion::CommandRefusal r, motion::MoveRefusal m, uint32_t detail) {
    last_refusal = r;
    last_move_refusal = m;
    last_move_detail = detail;
  }
  void note_waypoint_refusal(motion::WaypointRefusal r) {
    last_waypoint_refusal = r;
    ++waypoints_refused;
  }

  // A waypoint RPDO of node `own`, on arrival: decoded and kept for the next cycle.
  void receive_waypoint(const hal::CanFrame& f, uint8_t own) {
    canopen::WaypointPdo p;
    const canopen::DecodeStatus ds = canopen::decode_waypoint_rpdo(f, own, p);
    if (ds != canopen::DecodeStatus::kOk) {
      note_waypoint_refusal(ds == canopen::DecodeStatus::kBadValue ? motion::WaypointRefusal::kTimeTooLarge
                                                                   : motion::WaypointRefusal::kMalformedFrame);
      return;
    }
    last_waypoint = p;
    if (inbox_count >= motion::kWaypointCapacity) {
      ++inbox_overflows;
      note_waypoint_refusal(motion::WaypointRefusal::kQueueFull);
      return;
    }
    inbox[inbox_count++] = waypoint_of(p);
  }

  // The cycle, before motion::step: the inbox into the supervisor's queue.
  void take_waypoints() {
    for (int32_t i = 0; i < inbox_count; ++i) {
      const motion::WaypointRefusal r = motion::push_waypoint(params, state, inbox[i]);
      if (r != motion::WaypointRefusal::kNone) note_waypoint_refusal(r);
    }
    inbox_count = 0;
  }

  // The wire point in SI units: t to within three float roundings (the
  // conversion, 1e-6f, the product: 2^-24 of t each), q exactly.
  static motion::Waypoint waypoint_of(const canopen::WaypointPdo& p) {
    motion::Waypoint w;
    w.t_s = static_cast<float>(p.t_us) * 1e-6f;
    w.q_rad = Vec2{static_cast<float>(p.q_raw[0]) * canopen::kWaypointQLsb_rad,
                   static_cast<float>(p.q_raw[1]) * canopen::kWaypointQLsb_rad};
    return w;
  }

  // 0x2003: the supervisor's queue with the inbox, and its counters.
  int32_t waypoints_queued() const { return state.reference.waypoints.queued() + inbox_count; }
  uint32_t waypoint_overflows() const { return state.reference.waypoints.overflow_count() + inbox_overflows; }
};

// The OD accessors' context: the service state (nullptr: a task without
// service mode, or the compile-time defaults of the table).
struct ServiceObjects {
  Service* service = nullptr;
};

}  // namespace ftsmc::task
