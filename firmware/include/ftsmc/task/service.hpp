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
#pragma once

#include <cstdint>

#include "ftsmc/math.hpp"
#include "ftsmc/motion/supervisor.hpp"

namespace ftsmc::task {

// What an OD write accessor returns when the SDO answer waits for the
// cycle (no CiA 301 abort code is 1).
constexpr uint32_t kSdoAnswerDeferred = 1;

struct Service {
  motion::Params params;  // the supervisor's, copied from ControlConfig at start and on each configuration write
  motion::State state;
  // The supervisor is stepped: service mode, the task running.
  bool stepping = false;
  // 0x2000: the last controlword written and the arguments of the next one.
  uint16_t controlword = 0;
  Vec2 q_target_rad;
  float D_s = 0.0f;
  // A command queued for the next cycle.
  bool has_command = false;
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
