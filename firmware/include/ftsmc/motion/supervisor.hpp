// The motion state machine: commands in (a controlword-like value and its
// arguments), a statusword-like state out, the reference the cycle follows,
// and when the law must be re-armed with which Params. Pure: no bus, no
// clock (time is the cycle index times the period), no heap.
//
// States and transitions (docs/motion.md draws them):
//   idle     -> holding      the first step (called once the drives are enabled):
//                            hold the measured pose
//   holding, arrived, deadline missed, moving, following
//            -> (check)      move: admission begins; what runs keeps running
//   (check)  -> moving       accepted: re-arm from the measured state with
//                            move_params(), reference q* at rest
//   moving   -> arrived      at the first cycle with t >= tf, |q - q*| <= tolerance
//            -> deadline missed   otherwise (the error at tf is reported)
//   any but idle, faulted -> holding   hold: the reference frozen where it is
//   any but idle, faulted -> stopped   stop (quick stop, torque off; not a fault)
//   stopped  -> holding      hold: hold the measured pose
//   any but faulted -> faulted   a fault reported by the caller (code, node), latched
//   faulted  -> holding      fault reset: hold the measured pose
//   holding, arrived, deadline missed -> following   waypoints start
// A command that is malformed or not allowed in the state is refused with
// its code and changes nothing.
#pragma once

#include <cstdint>

#include "ftsmc/law.hpp"
#include "ftsmc/motion/limits.hpp"
#include "ftsmc/motion/move.hpp"
#include "ftsmc/motion/waypoints.hpp"

namespace ftsmc::motion {

// The controlword-like command code. Numbered, never renumbered.
enum class Command : uint16_t {
  kNone = 0,
  kMove = 1,            // move to q_target_rad in D_s seconds
  kHold = 2,
  kStop = 3,
  kFaultReset = 4,
  kWaypointsStart = 5,  // follow the queued waypoints from the current pose
};
constexpr uint16_t kCommandCount = 6;

struct CommandFrame {
  uint16_t controlword = 0;  // a Command
  Vec2 q_target_rad;         // kMove only
  float D_s = 0.0f;          // kMove only
};

// The statusword-like state. Numbered, never renumbered.
enum class MotionState : uint8_t {
  kIdle = 0,
  kHolding = 1,
  kMoving = 2,
  kArrived = 3,         // a move ended with |e(tf)| <= arrival tolerance; holding q*
  kDeadlineMissed = 4,  // a move ended with |e(tf)| above it; holding q*
  kFaulted = 5,         // latched (fault_code, fault_node), torque off
  kStopped = 6,         // quick stop, torque off
  kFollowing = 7,       // following timed waypoints
};

const char* to_string(MotionState s);

// Why a command (or a configuration write) is refused. Numbered.
enum class CommandRefusal : uint8_t {
  kNone = 0,
  kUnknownCommand = 1,     // controlword is no Command
  kNonFiniteValue = 2,     // a move's q* or D is NaN or Inf
  kNotAllowedInState = 3,  // e.g. a move while faulted, a fault reset while not faulted
  kMoveRefused = 4,        // admission refused it (move_refusal, move_detail)
  kBusyMoving = 5,         // a configuration write while moving, following or checking a move
  kNotResettable = 6,      // a fault reset of a fault the caller cannot clear (the control task: bus-off)
};

const char* to_string(CommandRefusal r);

struct Params {
  law::Params law = law::kPaperParams;  // the configured law (hold, waypoints; moves derive from it)
  Limits limits = kDefaultLimits;
  float period_s = 1e-3f;               // the cycle's period
  // Samples of a pending admission check that step() computes (0: none;
  // then advance_admission() does it outside the cycle). On the M4F one
  // sample costs more than the cycle's budget leaves (docs/motion.md,
  // toolchain/bench-motion.sh), so the MCU runs the check from its idle
  // loop; the host simulations may use it.
  int32_t check_samples_per_cycle = 8;
};

// The law's time since arming counts cycles, saturated at kMaxLawCycles
// (step() slides State::k_arm forward): after tf the law needs t only to
// tell the phases apart, and an unsaturated 32-bit count would wrap after
// 2^32 cycles (49.7 days at 1 kHz) to t near 0, the TVSMC of an old arming.
// kMinPeriod_s keeps the saturated time past every valid tf.
constexpr uint32_t kMaxLawCycles = 1u << 31;
constexpr float kMinPeriod_s = 1e-6f;
static_assert(static_cast<float>(kMaxLawCycles) * kMinPeriod_s > law::kMaxTf_s,
              "the saturated law time is past every tf");

// Why a supervisor Params is rejected. Numbered, never renumbered. The
// caller validates once before the first step(); step() assumes it.
enum class ParamsStatus : uint8_t {
  kOk = 0,
  kLawInvalid = 1,      // law::validate(law) fails
  kLimitsInvalid = 2,   // validate(limits) fails
  kPeriodInvalid = 3,   // period_s not finite in [kMinPeriod_s, law::kMaxPeriod_s]
  kSliceInvalid = 4,    // check_samples_per_cycle outside [0, AdmissionChecker::kSamples + 1]
};

constexpr ParamsStatus validate(const Params& p) {
  if (law::validate(p.law) != law::ParamStatus::kOk) return ParamsStatus::kLawInvalid;
  if (validate(p.limits) != LimitsStatus::kOk) return ParamsStatus::kLimitsInvalid;
  if (!(p.period_s >= kMinPeriod_s && p.period_s <= law::kMaxPeriod_s)) return ParamsStatus::kPeriodInvalid;
  if (p.check_samples_per_cycle < 0 || p.check_samples_per_cycle > AdmissionChecker::kSamples + 1) {
    return ParamsStatus::kSliceInvalid;
  }
  return ParamsStatus::kOk;
}
static_assert(validate(Params{}) == ParamsStatus::kOk, "the default supervisor Params are valid");

struct Input {
  uint32_t k = 0;  // cycle index
  law::Measurement m;
  bool has_command = false;
  CommandFrame command;
  // A fault the cycle reported in the previous cycle (0 = none; e.g. a
  // task::TaskFault value) and the node concerned (-1: none).
  uint32_t fault_code = 0;
  int32_t fault_node = -1;
};

struct Output {
  MotionState state = MotionState::kIdle;
  // This cycle's command, or the admission that ended this cycle.
  CommandRefusal refusal = CommandRefusal::kNone;
  MoveRefusal move_refusal = MoveRefusal::kNone;
  uint32_t move_detail = 0;
  bool check_pending = false;
  // Re-arm the law this cycle: law::arm(*law_params, ..., m, reference.sample(0)).
  bool arm = false;
  const law::Params* law_params = nullptr;  // the Params to step (and arm) with
  float law_t_s = 0.0f;                     // time since arming
  bool torque_enabled = false;              // false: send zero torque (idle, stopped, faulted)
  bool quick_stop = false;                  // stopped: the drives' quick stop
  float time_to_tf_s = 0.0f;                // moving: tf - t (>= 0), else 0
  Vec2 e_at_tf_rad;                         // arrived / deadline missed: q - q* at tf
  uint32_t fault_code = 0;
  int32_t fault_node = -1;
  bool waypoint_underflow = false;
};

// The reference the cycle follows: a pose at rest, or the waypoints.
class MotionReference final : public Reference {
 public:
  RefSample sample(float t_s) const override {
    return following ? waypoints.sample(t_s) : RefSample{pose_rad, {}, {}};
  }
  bool following = false;
  Vec2 pose_rad;
  WaypointReference waypoints;
};

struct State {
  MotionState state = MotionState::kIdle;
  MotionReference reference;
  law::Params active;   // what the law is armed with
  uint32_t k_arm = 0;   // cycle of the last arming
  AdmissionChecker checker;
  bool check_pending = false;
  MoveRequest move;     // the active move
  bool tf_reached = false;
  Vec2 e_at_tf_rad;
  uint32_t fault_code = 0;
  int32_t fault_node = -1;
  bool rearm_on_next_step = false;  // a configuration write while holding
};

// Back to idle, as a State{} would be, in place (a State{} temporary would
// sit on the caller's stack: the waypoint queue and the admission checker
// are most of a kilobyte). The next step() holds the measured pose. The
// waypoint queue's counters (overflow, underflow) are kept: they count
// for the life of the controller.
void restart(State& s);

// One cycle: `out` is overwritten (the control task passes the Output it
// keeps, so that no temporary sits on the cycle's stack).
void step(const Params& p, State& s, const Input& in, Output& out);
inline Output step(const Params& p, State& s, const Input& in) {
  Output out;
  step(p, s, in, out);
  return out;
}

// Advances a pending admission check by at most max_samples samples,
// outside the cycle (the idle loop): the next step() activates or reports
// it. Call it from the context that calls step(), or with step()'s
// interrupt masked: both touch the checker.
CheckStatus advance_admission(State& s, int32_t max_samples);

// Configuration writes: allowed unless moving, following or checking a move.
CommandRefusal may_configure(const State& s);
// After a configuration write was applied to Params: the next step re-arms
// the hold with the new law Params.
void configuration_changed(State& s);

// Queues a waypoint (any state; it is followed after a waypoints start).
inline WaypointRefusal push_waypoint(const Params& p, State& s, const Waypoint& w) {
  return s.reference.waypoints.push(p.limits, w);
}

}  // namespace ftsmc::motion
