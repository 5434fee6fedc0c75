#include "ftsmc/motion/supervisor.hpp"

namespace ftsmc::motion {

const char* to_string(MotionState s) {
  switch (s) {
    case MotionState::kIdle: return "idle";
    case MotionState::kHolding: return "holding";
    case MotionState::kMoving: return "moving";
    case MotionState::kArrived: return "arrived";
    case MotionState::kDeadlineMissed: return "deadline_missed";
    case MotionState::kFaulted: return "faulted";
    case MotionState::kStopped: return "stopped";
    case MotionState::kFollowing: return "following";
  }
  return "unknown";
}

const char* to_string(CommandRefusal r) {
  switch (r) {
    case CommandRefusal::kNone: return "none";
    case CommandRefusal::kUnknownCommand: return "unknown command";
    case CommandRefusal::kNonFiniteValue: return "a command value is not finite";
    case CommandRefusal::kNotAllowedInState: return "the command is not allowed in this state";
    case CommandRefusal::kMoveRefused: return "the move was refused by admission";
    case CommandRefusal::kBusyMoving: return "configuration cannot change while moving";
    case CommandRefusal::kNotResettable: return "the fault cannot be reset";
  }
  return "unknown";
}

namespace {

// Hold `pose` at rest with the configured law, armed this cycle.
void arm_hold(const Params& p, State& s, const Vec2& pose, uint32_t k, Output& out) {
  s.reference.following = false;
  s.reference.pose_rad = pose;
  s.active = p.law;
  s.k_arm = k;
  s.state = MotionState::kHolding;
  s.check_pending = false;
  s.rearm_on_next_step = false;
  out.arm = true;
}

// Time since arming, from the cycles since s.k_arm saturated at
// kMaxLawCycles (supervisor.hpp): k_arm slides so that k - k_arm never
// wraps, and the time never decreases.
float law_time(const Params& p, State& s, uint32_t k) {
  uint32_t n = k - s.k_arm;
  if (n > kMaxLawCycles) {
    s.k_arm = k - kMaxLawCycles;
    n = kMaxLawCycles;
  }
  return static_cast<float>(n) * p.period_s;
}

bool torque_on(MotionState st) {
  return st != MotionState::kIdle && st != MotionState::kStopped && st != MotionState::kFaulted;
}

// Applies one command; on a refusal nothing in s has changed.
CommandRefusal apply(const Params& p, State& s, const Input& in, Output& out) {
  const CommandFrame& c = in.command;
  if (c.controlword >= kCommandCount) return CommandRefusal::kUnknownCommand;
  const MotionState st = s.state;
  const float law_t = law_time(p, s, in.k);
  switch (static_cast<Command>(c.controlword)) {
    case Command::kNone:
      return CommandRefusal::kNone;
    case Command::kMove: {
      if (!is_finite(c.q_target_rad) || !is_finite(c.D_s)) return CommandRefusal::kNonFiniteValue;
      if (!torque_on(st)) return CommandRefusal::kNotAllowedInState;
      // screen() first: a move refused at once changes nothing (a pending
      // check goes on); an admissible one replaces a pending check.
      const MoveRequest req{c.q_target_rad, c.D_s};
      uint32_t detail = 0;
      const MoveRefusal r = AdmissionChecker::screen(p.limits, p.law, req, in.m, detail);
      if (r != MoveRefusal::kNone) {
        out.move_refusal = r;
        out.move_detail = detail;
        return CommandRefusal::kMoveRefused;
      }
      // Checked outside the cycle (check_samples_per_cycle = 0): the rest of
      // begin() runs there too, with the first samples.
      if (p.check_samples_per_cycle == 0) {
        s.checker.defer(p.limits, p.law, req, in.m);
      } else {
        s.checker.begin(p.limits, p.law, req, in.m);
      }
      s.check_pending = true;
      return CommandRefusal::kNone;
    }
    case Command::kHold:
      if (st == MotionState::kIdle || st == MotionState::kFaulted) return CommandRefusal::kNotAllowedInState;
      if (st == MotionState::kFollowing) {
        arm_hold(p, s, s.reference.waypoints.sample(law_t).q_rad, in.k, out);
      } else if (st == MotionState::kMoving || st == MotionState::kStopped) {
        arm_hold(p, s, in.m.q_rad, in.k, out);
      } else {  // holding, arrived, deadline missed: the reference is a pose already
        s.state = MotionState::kHolding;
        s.check_pending = false;
      }
      s.reference.waypoints.clear();
      return CommandRefusal::kNone;
    case Command::kStop:
      // Not while faulted: the fault stays readable until a fault reset.
      if (st == MotionState::kIdle || st == MotionState::kFaulted) return CommandRefusal::kNotAllowedInState;
      s.state = MotionState::kStopped;
      s.check_pending = false;
      s.reference.following = false;
      s.reference.waypoints.clear();
      return CommandRefusal::kNone;
    case Command::kFaultReset:
      if (st != MotionState::kFaulted) return CommandRefusal::kNotAllowedInState;
      s.fault_code = 0;
      s.fault_node = -1;
      arm_hold(p, s, in.m.q_rad, in.k, out);
      return CommandRefusal::kNone;
    case Command::kWaypointsStart:
      if (st != MotionState::kHolding && st != MotionState::kArrived && st != MotionState::kDeadlineMissed) {
        return CommandRefusal::kNotAllowedInState;
      }
      arm_hold(p, s, s.reference.pose_rad, in.k, out);
      s.reference.following = true;
      s.reference.waypoints.start(s.reference.pose_rad);
      s.state = MotionState::kFollowing;
      return CommandRefusal::kNone;
  }
  return CommandRefusal::kUnknownCommand;
}

}  // namespace

CheckStatus advance_admission(State& s, int32_t max_samples) {
  if (!s.check_pending) return s.checker.status();
  return s.checker.advance(max_samples);
}

CommandRefusal may_configure(const State& s) {
  if (s.state == MotionState::kMoving || s.state == MotionState::kFollowing || s.check_pending) {
    return CommandRefusal::kBusyMoving;
  }
  return CommandRefusal::kNone;
}

void configuration_changed(State& s) { s.rearm_on_next_step = true; }

void restart(State& s) {
  s.state = MotionState::kIdle;
  s.reference.following = false;
  s.reference.pose_rad = Vec2{};
  s.reference.waypoints.clear();
  s.k_arm = 0;
  s.check_pending = false;
  s.move = MoveRequest{};
  s.tf_reached = false;
  s.e_at_tf_rad = Vec2{};
  s.fault_code = 0;
  s.fault_node = -1;
  s.rearm_on_next_step = false;
}

void step(const Params& p, State& s, const Input& in, Output& out) {
  // The fields set only on some paths; every other one is written below.
  out.refusal = CommandRefusal::kNone;
  out.move_refusal = MoveRefusal::kNone;
  out.move_detail = 0;
  out.arm = false;
  out.time_to_tf_s = 0.0f;
  // A fault first: one reported before the first hold (the control task's
  // walk of the drives after a fault reset) latches without arming.
  if (in.fault_code != 0 && s.state != MotionState::kFaulted) {
    s.state = MotionState::kFaulted;
    s.fault_code = in.fault_code;
    s.fault_node = in.fault_node;
    s.check_pending = false;
    s.reference.following = false;
    s.reference.waypoints.clear();
  } else if (s.state == MotionState::kIdle) {
    arm_hold(p, s, in.m.q_rad, in.k, out);
  }
  if (in.has_command) out.refusal = apply(p, s, in, out);
  if (s.rearm_on_next_step && (s.state == MotionState::kHolding || s.state == MotionState::kArrived ||
                               s.state == MotionState::kDeadlineMissed)) {
    arm_hold(p, s, s.reference.pose_rad, in.k, out);
  }
  if (s.check_pending) {
    if (p.check_samples_per_cycle > 0) s.checker.advance(p.check_samples_per_cycle);
    const CheckStatus cs = s.checker.status();
    if (cs == CheckStatus::kAccepted) {
      s.check_pending = false;
      s.move = s.checker.request();
      s.active = s.checker.params();
      s.reference.following = false;
      s.reference.pose_rad = s.move.q_target_rad;
      s.reference.waypoints.clear();
      s.k_arm = in.k;
      s.tf_reached = false;
      s.state = MotionState::kMoving;
      out.arm = true;
    } else if (cs == CheckStatus::kRefused) {
      s.check_pending = false;
      out.refusal = CommandRefusal::kMoveRefused;
      out.move_refusal = s.checker.refusal();
      out.move_detail = s.checker.detail();
    }
  }
  const float law_t = law_time(p, s, in.k);
  if (s.state == MotionState::kMoving && law_t >= s.active.tf_s) {
    s.e_at_tf_rad = in.m.q_rad - s.move.q_target_rad;
    s.tf_reached = true;
    s.state = max_abs(s.e_at_tf_rad) <= p.limits.arrival_tolerance_rad ? MotionState::kArrived
                                                                       : MotionState::kDeadlineMissed;
  }
  if (s.state == MotionState::kFollowing) s.reference.waypoints.update(law_t);
  out.state = s.state;
  out.check_pending = s.check_pending;
  out.law_params = &s.active;
  out.law_t_s = law_t;
  out.torque_enabled = torque_on(s.state);
  out.quick_stop = s.state == MotionState::kStopped;
  if (s.state == MotionState::kMoving) out.time_to_tf_s = s.active.tf_s - law_t;
  out.e_at_tf_rad = s.e_at_tf_rad;
  out.fault_code = s.fault_code;
  out.fault_node = s.fault_node;
  out.waypoint_underflow = s.state == MotionState::kFollowing && s.reference.waypoints.underflow();
}

}  // namespace ftsmc::motion
