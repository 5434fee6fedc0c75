// The control task's running phase (control_task.hpp): the cyclic exchange.
//
// Cycle k: SYNC -> both TPDO1 (feedback sampled at SYNC k) and both TPDO2
// (statusword: still operation enabled?) -> decode -> task::Cycle
// (statuswords, plausibility, law::step(t_k = k * dt_s), guard) -> RPDO1 to
// each drive (applied by the drive at SYNC k+1). The law is armed on the
// feedback of cycle 0. When a SYNC goes out is the pacing's
// (task/pacing.hpp); a cycle without both drives' frames by the next SYNC
// holds the previous torque, and feedback_miss_limit such cycles in a row
// for one drive latch feedback_missing.
//
// Service mode (ControlConfig::service, built in with kService): each
// cycle runs the motion supervisor between the cycle's checks and the law
// (service_cycle()); the supervisor decides when the law is armed, with
// which Params and on which reference. The SDO server of the task's own
// node (on_sdo_request()) serves the controller's object dictionary. Only
// stop() ends the run, or a fault before the first cycle (the boot). A stop
// command, and a fault once the task has run, park it instead
// (TaskState::kParked): the drives quick-stopped (the fault latched as in
// every mode), no SYNC and no torque, the SDO server and the heartbeat
// watch going on, the supervisor stopped or faulted (code, node). A hold
// from stopped, or a fault reset from faulted, walks the drives again
// (the boot's walk, task/boot.hpp: the drives sit in quick stop active or
// fault) and the first cycle after it is a fresh start (begin_running: law
// time 0, the plausibility and pacing state new, the supervisor idle): the
// law arms on the measured pose. The command's SDO answer waits for that
// first cycle, or for the fault that ends the walk (kResetAbortWalkFailed).
// A fault the walk cannot clear (bus-off while the port still is) refuses
// the reset (CommandRefusal::kNotResettable) and changes nothing.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/reference.hpp"
#include "ftsmc/task/cycle.hpp"
#include "ftsmc/task/cyclic_exchange.hpp"
#include "ftsmc/task/pacing.hpp"
#include "ftsmc/task/controller_od.hpp"
#include "ftsmc/task/motion_aborts.hpp"
#include "ftsmc/task/service.hpp"
#include "ftsmc/task/service_step.hpp"
#include "ftsmc/task/task_core.hpp"
#include "ftsmc/wire_units.hpp"

namespace ftsmc::task {

// What a task built without service mode keeps of it: nothing.
struct NoService {};

// An observer that wants the configuration writes the SDO server applied
// (0x2100 / 0x2101: index, sub-index, the value's bits) has
// on_config_write(uint16_t, uint8_t, uint32_t); others need not.
template <class O, class = void>
struct HasConfigWriteHook : std::false_type {};
template <class O>
struct HasConfigWriteHook<O, std::void_t<decltype(std::declval<O&>().on_config_write(uint16_t{}, uint8_t{},
                                                                                        uint32_t{}))>>
    : std::true_type {};

template <class Port, class Clock, class Observer, class Ref, class PacingT, bool kService = false>
class Running : public TaskCore<Port, Clock, Observer, kService> {
  using Core = TaskCore<Port, Clock, Observer, kService>;

 protected:
  using Accept = CyclicExchange::Accept;
  using Core::cfg_;
  using Core::clock_;
  using Core::count_;
  using Core::latch;
  using Core::monitor_;
  using Core::ms;
  using Core::obs_;
  using Core::port_;
  using Core::send;
  using Core::state_;
  using Core::stats_;
  using Core::tx_;

  Running(Port& port, const Clock& clock, const ControlConfig& cfg, const Ref& ref, Observer& obs)
      : Core(port, clock, cfg, obs), ref_(ref), control_(cfg_.law) {}

  // The cycle's limits, from a configuration that validate() accepted.
  void set_limits() {
    const float dt_s = 1.0f / static_cast<float>(cfg_.rate_hz);
    CycleLimits lim;
    lim.feedback = FeedbackLimits{cfg_.law.max_abs_velocity_radps, dt_s, counts_lsb_rad(cfg_.wire.encoder_cpr)};
    lim.torque_limit_Nm = cfg_.torque_limit_Nm;
    control_.reset(lim);
  }

  void begin_running(uint64_t now) {
    this->enter(TaskState::kRunning, now);
    if constexpr (kService) {
      const uint32_t done = count_.done;  // service mode: the process's cycles, across walks
      count_ = CycleCount{};
      if (cfg_.service) count_.done = done;
    } else {
      count_ = CycleCount{};
    }
    cyc_.reset(/*require_status=*/true);
    tel_phase_ = 0;
    control_.reset();
    for (int i = 0; i < kDrives; ++i) last_raw_[i] = 0;
    monitor_.rearm(now);
    if constexpr (kService) {
      svc_.stepping = cfg_.service;
      svc_.has_run = cfg_.service;
    }
    pacing_.start(pacing_mode(), now, 1000000u / cfg_.rate_hz);
    if (pacing_.syncs_on_completion()) send_sync(now);
  }

  typename PacingT::Mode pacing_mode() const {
    return cfg_.lockstep ? PacingT::Mode::kLockstep : PacingT::Mode::kPeriodic;
  }

  void send_sync(uint64_t now) {
    ++stats_.syncs_sent;
    cyc_.open(now);
    send(canopen::encode_sync());
  }

  // The next SYNC, advancing the law time by `periods` (task/pacing.hpp), or
  // the end of the run if the cycle it would open is past ControlConfig::cycles.
  void open_next_cycle(uint64_t now, uint64_t periods) {
    const uint64_t k = count_.next(control_.armed(), periods);
    if (CycleCount::ends_before(k, cfg_.cycles)) {
      this->finish(now);
      return;
    }
    count_.k = static_cast<uint32_t>(k);
    send_sync(now);
  }

  // ---- receive: what a drive's frame does to the open cycle (kComplete:
  // the caller completes it).
  Accept on_tpdo(const hal::CanFrame& f, int i) {
    if (state_ != TaskState::kRunning) return Accept::kIgnored;
    canopen::FeedbackPdo p;
    const canopen::DecodeStatus ds = canopen::decode_tpdo1(f, cfg_.node_id[i], p);
    if (ds != canopen::DecodeStatus::kOk) {
      latch(TaskFault::kMalformedFeedback, cfg_.node_id[i], static_cast<uint32_t>(ds));
      return Accept::kIgnored;
    }
    // A frame that starts this drive's feedback of the open cycle is checked
    // with the pair in complete_cycle(); any other (no cycle open, or a
    // second frame that replaces the first) is checked here, and so is the
    // frame it replaces: each frame is checked once, none twice on the
    // normal path (the cycle's instruction budget).
    if (control_.armed() && !(cyc_.is_open() && !cyc_.have(i)) && !other_frame_plausible(i, p)) {
      return Accept::kIgnored;
    }
    const Accept a = cyc_.on_feedback(i, p);
    if (a == Accept::kReplaced) ++stats_.replaced_feedback;
    return a;
  }

  Accept on_tpdo2(const hal::CanFrame& f, int i) {
    if (state_ != TaskState::kRunning) return Accept::kIgnored;
    uint16_t sw = 0;
    const canopen::DecodeStatus ds = canopen::decode_tpdo2(f, cfg_.node_id[i], sw);
    if (ds != canopen::DecodeStatus::kOk) {
      latch(TaskFault::kMalformedFeedback, cfg_.node_id[i], static_cast<uint32_t>(ds));
      return Accept::kIgnored;
    }
    return cyc_.on_status(i, sw);
  }

  // Every TPDO1 is checked, also one that no cycle will use (late,
  // duplicate, replaced, after the cycle completed, in a cycle that ended
  // incomplete): a drive reporting a jump or an impossible speed is faulty
  // whether or not this frame would have reached the law. The allowance has
  // one period more than the cycle check, for a frame that is one SYNC
  // stale. Out of line: its locals are gone before complete_cycle() runs the
  // law (the cycle's stack budget).
  __attribute__((noinline)) bool arrival_plausible(int i, const canopen::FeedbackPdo& p) {
    const FeedbackCheck fc =
        control_.check_arrival(i, canopen::position_rad(p.position_counts, cfg_.wire),
                               canopen::velocity_radps(p.velocity_raw, cfg_.wire), count_.k);
    if (fc.verdict == FeedbackVerdict::kOk) return true;
    latch(TaskFault::kImplausibleFeedback, cfg_.node_id[i], static_cast<uint32_t>(fc.verdict));
    return false;
  }

  // A frame that will not start the open cycle's feedback of drive i, and
  // the frame it replaces if any. Out of line: on_tpdo()'s frame stays small
  // (complete_cycle() and the law run below it).
  __attribute__((noinline)) bool other_frame_plausible(int i, const canopen::FeedbackPdo& p) {
    if (cyc_.is_open() && !arrival_plausible(i, cyc_.feedback(i))) return false;
    return arrival_plausible(i, p);
  }

  // Both drives' frames -> the cycle's input -> task::Cycle (statuswords,
  // plausibility, law, guard) -> RPDO1s. A drive that left operation
  // enabled (a third party's controlword, a drive-side stop) is a fault
  // before the law runs: the cyclic 0x000F must not silently re-enable it.
  // The record is a member, not a local: it keeps this frame small (the
  // law's step runs below it) and costs RAM once.
  void complete_cycle(uint64_t now) {
    cyc_.close();
    CycleRecord& r = rec_;
    r.k = count_.k;
    r.t_s = static_cast<float>(count_.k) * control_.limits().feedback.dt_s;
    r.sync_us = cyc_.sync_us();
    for (int i = 0; i < kDrives; ++i) {
      r.m.q_rad[i] = canopen::position_rad(cyc_.feedback(i).position_counts, cfg_.wire);
      r.m.dq_radps[i] = canopen::velocity_radps(cyc_.feedback(i).velocity_raw, cfg_.wire);
      r.statusword[i] = cyc_.statusword(i);
    }
    if constexpr (kService) {
      if (!cfg_.service) {
        control_.step(r, ref_, r);
      } else if (service_cycle(r, now)) {
        return;  // a stop command: the drives quick-stopped, the task parked
      }
    } else {
      control_.step(r, ref_, r);
    }
    if (r.fault != TaskFault::kNone) {
      latch(r.fault, r.drive < 0 ? uint8_t{0} : cfg_.node_id[r.drive], r.detail);
      return;
    }
    for (int i = 0; i < kDrives; ++i) {
      canopen::torque_to_raw(r.torque_Nm[i], cfg_.wire, r.torque_raw[i]);
      send(canopen::encode_rpdo1(cfg_.node_id[i],
                                 canopen::CommandPdo{r.torque_raw[i], canopen::kCwEnableOperation}));
      last_raw_[i] = r.torque_raw[i];
    }
    r.command_us = clock_.now_us();
    if (r.command_us - r.sync_us > pacing_.period_us()) ++stats_.late_cycles;
    send_telemetry(r, now);
    ++count_.done;
    obs_.on_cycle(r);
    if (state_ != TaskState::kRunning) return;  // the observer may have stopped us
    // `cycles` cycles of law time: in lockstep `cycles` SYNCs (each advances
    // the drives' plant by one period, missed or not); in real time
    // `cycles` periods of wall time (cycles lost on a slow host do not
    // lengthen the run).
    if (CycleCount::ends_before(count_.k + 1u, cfg_.cycles)) {
      this->finish(now);
      return;
    }
    if (pacing_.syncs_on_completion()) open_next_cycle(clock_.now_us(), 1);
  }

  // Best effort, like the quick stop: telemetry never latches a fault itself
  // (a full TX queue shows up as send_failed on the next control frame), so
  // nothing below it can call latch() and the cycle's stack stays bounded.
  // A countdown instead of k % divider: no division on the cycle path.
  // noinline: its frames' locals stay out of complete_cycle's frame, which
  // the law's step sits below (the cycle's stack budget).
  __attribute__((noinline)) void send_telemetry(const CycleRecord& r, uint64_t now) {
    const uint32_t d = cfg_.telemetry_divider;
    if (d == 0) return;
    const uint32_t phase = tel_phase_;
    tel_phase_ = phase + 1u == d ? 0u : phase + 1u;
    if (phase == 0) {
      TelemetryCycle t;
      t.phase = r.cmd.phase;
      t.s = r.cmd.s;
      t.time_to_tf_s = cfg_.law.tf_s - r.t_s;
      if constexpr (kService) {
        if (cfg_.service) {
          t.time_to_tf_s = svc_.out.time_to_tf_s;  // the active move's tf, 0 unless moving
          t.motion_state = static_cast<uint8_t>(svc_.out.state);
        }
      }
      t.bus = port_.bus_state();
      (void)tx_.push(encode_telemetry_cycle(cfg_.own_node_id, t));
    } else if (phase == d / 2) {
      (void)tx_.push(encode_telemetry_status(cfg_.own_node_id, this->telemetry_status(now - r.sync_us)));
    }
  }

  // ---- timeouts and SYNC while running
  void service_running(uint64_t now) {
    uint32_t age_ms = 0;
    const int lost = monitor_.lost(now, ms(cfg_.heartbeat_timeout_ms), age_ms);
    if (lost >= 0) {
      latch(TaskFault::kHeartbeatLost, cfg_.node_id[lost], age_ms);
      return;
    }
    const uint64_t periods =
        pacing_.due(now, cyc_.is_open(), cyc_.sync_us(), ms(cfg_.lockstep_feedback_timeout_ms));
    if (periods == 0) return;
    if (cyc_.is_open() && !end_incomplete_cycle()) return;
    open_next_cycle(now, periods);
  }

  // The open cycle ends without both TPDO1s: one more miss for each drive
  // that did not answer (fault at the limit); otherwise hold: the previous
  // torque again, before the SYNC that applies it. False if faulted.
  bool end_incomplete_cycle() {
    // What the cycle got is discarded, but it is feedback all the same.
    for (int d = 0; d < kDrives; ++d) {
      if (control_.armed() && cyc_.have(d) && !arrival_plausible(d, cyc_.feedback(d))) return false;
    }
    const int i = cyc_.count_misses(cfg_.feedback_miss_limit);
    cyc_.close();
    if (i >= 0) {
      latch(TaskFault::kFeedbackMissing, cfg_.node_id[i], cyc_.missed(i));
      return false;
    }
    ++stats_.incomplete_cycles;
    for (int d = 0; d < kDrives; ++d) {
      send(canopen::encode_rpdo1(cfg_.node_id[d], canopen::CommandPdo{last_raw_[d], canopen::kCwEnableOperation}));
    }
    return !this->done();
  }

  // ---- service mode
  // The service step (task/service_step.hpp), then the SDO answers it
  // makes due. True: the supervisor stopped (the drives quick-stopped, the
  // task parked); r.fault is then kNone (the checks passed).
  bool service_cycle(CycleRecord& r, uint64_t now) {
    const ServiceStepResult st = service_step(control_, svc_, r, r);
    if (st == ServiceStepResult::kChecksFailed) return false;
    Service& s = svc_;
    if (s.answer_walk) {  // the first cycle after a walk: the hold or fault reset took effect
      s.answer_walk = false;
      sdo_answer(od::kMotionCommandIndex, od::kMotionControlwordSub, 0);
    }
    if (st == ServiceStepResult::kQuickStop) {
      // Answered once the quick stop is on the bus.
      this->quick_stop_drives();
      this->enter(TaskState::kParked, now);
      answer_command(s.command_applied, s.out);
      return true;
    }
    answer_command(s.command_applied, s.out);
    return false;
  }

  // The waiting answer to 0x2000:1 once the cycle decided (service.hpp).
  void answer_command(bool applied, const motion::Output& o) {
    uint32_t abort = 0;
    if (command_answer(applied, o, svc_.answer_queued, svc_.answer_checking, abort)) {
      sdo_answer(od::kMotionCommandIndex, od::kMotionControlwordSub, abort);
    }
  }

  // Best effort, like telemetry: a lost answer is the client's timeout.
  void sdo_answer(uint16_t index, uint8_t sub, uint32_t abort) {
    const uint8_t own = cfg_.own_node_id;
    (void)tx_.push(abort == 0 ? canopen::encode_sdo_download_response(own, index, sub)
                              : canopen::encode_sdo_abort(own, canopen::kCobSdoTx, index, sub, abort));
  }

  // An SDO request to the task's own node: expedited upload and download
  // over the controller's table (task/controller_od.hpp). A frame that is
  // no valid request (length, command specifier, segmented or block
  // transfer) is answered 0x05040001 with whatever index and sub-index it
  // carries; an RTR or error frame is not answered.
  __attribute__((noinline)) void on_sdo_request(const hal::CanFrame& f) {
    const uint8_t own = cfg_.own_node_id;
    canopen::SdoMessage m;
    const canopen::DecodeStatus ds = canopen::decode_sdo_request(f, own, m);
    if (ds == canopen::DecodeStatus::kBadFlags) return;
    svc_.answer_queued = false;  // a new request supersedes a waiting answer
    svc_.answer_checking = false;
    svc_.answer_walk = false;
    if (ds != canopen::DecodeStatus::kOk) {
      const uint16_t index = f.dlc >= 3 ? canopen::get_u16(&f.data[1]) : uint16_t{0};
      const uint8_t sub = f.dlc >= 4 ? f.data[3] : uint8_t{0};
      sdo_answer(index, sub, canopen::kSdoAbortCommand);
      return;
    }
    if (m.kind == canopen::SdoKind::kAbort) return;
    ServiceObjects ctx{&svc_};
    if (m.kind == canopen::SdoKind::kDownload) {
      const uint32_t code = canopen::od::download(od::kDictionary, ctx, cfg_, m.index, m.subindex, m.value, m.size);
      if (code != kSdoAnswerDeferred) sdo_answer(m.index, m.subindex, code);
      if constexpr (HasConfigWriteHook<Observer>::value) {
        if (code == 0 && (m.index == od::kLawParametersIndex || m.index == od::kLimitsIndex)) {
          obs_.on_config_write(m.index, m.subindex, m.value);
        }
      }
      return;
    }
    const canopen::od::UploadResult u = canopen::od::upload(od::kDictionary, ctx, cfg_, own, m.index, m.subindex);
    (void)tx_.push(u.abort != 0 ? canopen::encode_sdo_abort(own, canopen::kCobSdoTx, m.index, m.subindex, u.abort)
                                : canopen::encode_sdo_upload_response(own, m.index, m.subindex, u.value, u.size));
  }

  // A waypoint RPDO: decoded and kept for the next cycle (service.hpp).
  // Out of line: the cycle's stack stays what it is without waypoints.
  __attribute__((noinline)) void on_waypoint_pdo(const hal::CanFrame& f) {
    svc_.receive_waypoint(f, cfg_.own_node_id);
  }

  // After each poll: a fault latched once the task has run parks it (the
  // supervisor faulted); the run ended (stop(), or a fault at boot): the
  // supervisor stops. Either way a waiting answer is refused. Out of
  // line: the supervisor's Input and Output of park_on_fault() stay out of
  // poll()'s frame, which the cycle and the SDO server run below.
  __attribute__((noinline)) void settle_service(uint64_t now) {
    if (state_ == TaskState::kFaulted && svc_.has_run) {
      park_on_fault(now);
    } else if (this->done()) {
      refuse_waiting_answer(canopen::kSdoAbortState);
      svc_.has_command = false;
      svc_.stepping = false;
    }
  }

  void refuse_waiting_answer(uint32_t abort) {
    if (svc_.answer_queued || svc_.answer_checking || svc_.answer_walk) {
      sdo_answer(od::kMotionCommandIndex, od::kMotionControlwordSub, abort);
    }
    svc_.answer_queued = false;
    svc_.answer_checking = false;
    svc_.answer_walk = false;
  }

  // The latched fault to the supervisor (faulted: code, node; torque off),
  // the task parked. A command that was waiting did not take effect: a
  // hold or fault reset whose walk faulted answers kResetAbortWalkFailed.
  void park_on_fault(uint64_t now) {
    Service& s = svc_;
    refuse_waiting_answer(s.answer_walk ? kResetAbortWalkFailed : canopen::kSdoAbortState);
    s.has_command = false;
    motion::Input in;
    in.k = count_.k;
    in.m = rec_.m;
    in.fault_code = static_cast<uint32_t>(this->fault_.fault);
    in.fault_node = this->fault_.node == 0 ? int32_t{-1} : int32_t{this->fault_.node};
    s.out = motion::step(s.params, s.state, in);
    s.stepping = true;  // commands are taken while parked
    this->enter(TaskState::kParked, now);
  }

  // Parked: the drives' heartbeats, then a queued command. True: a hold
  // from stopped or a fault reset was accepted; the caller walks the
  // drives (Boot::rewalk) and the first cycle after it answers.
  __attribute__((noinline)) bool service_parked(uint64_t now) {
    uint32_t age_ms = 0;
    const int lost = monitor_.lost(now, ms(cfg_.heartbeat_timeout_ms), age_ms);
    if (lost >= 0) {
      latch(TaskFault::kHeartbeatLost, cfg_.node_id[lost], age_ms);
      return false;
    }
    Service& s = svc_;
    if (!s.has_command) return false;
    s.has_command = false;
    const bool answer = s.answer_queued;
    s.answer_queued = false;
    uint32_t refused = 0;
    const bool reset = s.command.controlword == static_cast<uint16_t>(motion::Command::kFaultReset);
    if (reset && s.state.state == motion::MotionState::kFaulted && !resettable()) {
      s.note_refusal(motion::CommandRefusal::kNotResettable, motion::MoveRefusal::kNone, 0);
      refused = command_abort(motion::CommandRefusal::kNotResettable, motion::MoveRefusal::kNone, 0);
    } else {
      // The supervisor decides what the command may do (its refusals
      // change nothing); the measurement is the last cycle's, used by
      // nothing that is kept: an accepted hold or reset starts afresh.
      motion::Input in;
      in.k = count_.k;
      in.m = rec_.m;
      in.has_command = true;
      in.command = s.command;
      const motion::Output o = motion::step(s.params, s.state, in);
      if (o.refusal != motion::CommandRefusal::kNone) {
        s.note_refusal(o.refusal, o.move_refusal, o.move_detail);
        refused = command_abort(o.refusal, o.move_refusal, o.move_detail);
      } else if (o.state == motion::MotionState::kHolding) {
        motion::restart(s.state);  // idle: the first cycle after the walk holds the measured pose
        s.out = motion::Output{};
        s.stepping = false;         // as during the boot's walk
        s.answer_walk = answer;
        return true;
      } else {
        s.out = o;  // a stop while stopped
      }
    }
    if (answer) sdo_answer(od::kMotionCommandIndex, od::kMotionControlwordSub, refused);
    return false;
  }

  // What a new walk of the drives can clear: not a bus-off while the port
  // still is (the walk's SDOs could not leave it).
  bool resettable() const {
    return !(this->fault_.fault == TaskFault::kBusOff && port_.bus_state() == hal::BusState::kBusOff);
  }

  const Ref& ref_;
  std::conditional_t<kService, Service, NoService> svc_;
  PacingT pacing_;
  CyclicExchange cyc_;
  uint32_t tel_phase_ = 0;  // cycles since the last telemetry TPDO1, mod divider
  Cycle control_;
  CycleRecord rec_;
  int16_t last_raw_[kDrives] = {0, 0};
};

}  // namespace ftsmc::task
