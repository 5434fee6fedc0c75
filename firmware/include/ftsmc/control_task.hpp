// The controller's task: the only firmware part that talks to hal/.
//
// Boot:    drop what is queued -> NMT reset communication -> wait for the
//          boot-up of every drive (timeout; a heartbeat does not count, it
//          may predate the reset) -> NMT start -> SDO 0x6060 = 10 (CST), read back
//          0x6061 -> walk CiA 402 to "operation enabled" by SDO (0x6041 read,
//          0x6040 write) -> running.
// Cycle k: SYNC -> both TPDO1 (feedback sampled at SYNC k) and both TPDO2
//          (statusword: still operation enabled?) -> decode -> validate -> law::step(t_k = k * dt_s) -> guard -> RPDO1 to each
//          drive (applied by the drive at SYNC k+1). The law is armed on the
//          feedback of cycle 0. A cycle without both TPDO1s by the next SYNC
//          (real time: the next tick; lockstep: the feedback timeout) holds
//          the previous torque; feedback_miss_limit such cycles in a row for
//          one drive latch feedback_missing.
// Faults:  latched (first one wins) with a numbered code and the node; the
//          task then commands zero torque with a quick-stop controlword.
//
// The parts, each testable alone (firmware/include/ftsmc/task/):
//   types.hpp           codes, ControlConfig + validate(), reports
//   tx_queue.hpp        FIFO in front of the port; reports, never reacts
//   drive_monitor.hpp   boot presence and heartbeat consumer
//   sdo_client.hpp      one expedited SDO transfer at a time
//   drive_setup.hpp     the per-drive CiA 402 configuration sequence
//   cyclic_exchange.hpp which TPDO1s the open SYNC cycle has, misses
//   feedback_check.hpp  plausibility of the feedback
//   output_guard.hpp    non-finite -> 0, clamp
//   telemetry.hpp       the controller's own TPDOs (phase, S, time to tf, fault, ages)
// This class only sequences them and owns the fault latch.
//
// Call graph: acyclic. Nothing below latch() can call latch() again (the TX
// queue returns statuses instead of calling back), so the worst-case stack
// of a cycle is bounded by static analysis (-fstack-usage over the graph).
// No 64-bit division on the cycle path (hal::div_u64_by_small).
//
// Templated on the CAN port, the clock and an observer (compile-time HAL:
// no virtual call per frame). No heap, no exceptions, float only.
#pragma once

#include <cstdint>
#include <type_traits>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/hal/clock.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/reference.hpp"
#include "ftsmc/task/cycle.hpp"
#include "ftsmc/task/cyclic_exchange.hpp"
#include "ftsmc/task/drive_monitor.hpp"
#include "ftsmc/task/drive_setup.hpp"
#include "ftsmc/task/rx_ids.hpp"
#include "ftsmc/task/sdo_client.hpp"
#include "ftsmc/task/telemetry.hpp"
#include "ftsmc/task/tx_queue.hpp"
#include "ftsmc/task/types.hpp"
#include "ftsmc/wire_units.hpp"

namespace ftsmc {

// Ref: the Reference interface (a virtual call per cycle, any trajectory
// chosen at run time) or a final implementation such as PaperReference (a
// direct call: the cycle's call graph then has no indirect call, and its
// stack is bounded by analysis; the MCU image does this).
template <class Port, class Clock, class Observer = NullObserver, class Ref = Reference>
class ControlTask {
  static_assert(hal::is_can_port_v<Port>, "Port must satisfy the CanPort contract (hal/can.hpp)");
  static_assert(hal::is_clock_v<Clock>, "Clock must provide uint64_t now_us() const");
  static_assert(std::is_base_of_v<Reference, Ref>, "Ref must implement ftsmc::Reference");

 public:
  ControlTask(Port& port, const Clock& clock, const ControlConfig& cfg, const Ref& ref,
              Observer& obs)
      : port_(port), clock_(clock), cfg_(cfg), ref_(ref), obs_(obs), tx_(port), control_(cfg_.law) {}

  // Validates the configuration and starts the boot sequence.
  void start() {
    const ConfigStatus cs = validate(cfg_);
    if (cs != ConfigStatus::kOk) {
      latch(TaskFault::kInvalidConfig, 0, static_cast<uint32_t>(cs));
      return;
    }
    const float dt_s = 1.0f / static_cast<float>(cfg_.rate_hz);
    task::CycleLimits lim;
    lim.feedback = task::FeedbackLimits{cfg_.law.max_abs_velocity_radps, dt_s,
                                        counts_lsb_rad(cfg_.wire.encoder_cpr)};
    lim.torque_limit_Nm = cfg_.torque_limit_Nm;
    control_.reset(lim);
    period_us_ = 1000000u / cfg_.rate_hz;
    const uint64_t now = clock_.now_us();
    next_heartbeat_us_ = now;
    if constexpr (hal::has_rx_lost_v<Port>) rx_lost_at_start_ = port_.rx_lost();
    monitor_.reset(now);
    // Whatever is queued was sent before the reset below (a previous run's
    // heartbeats, a boot-up from power-on): it proves nothing about the
    // drives after it. Bounded: at most one receive queue's worth.
    hal::CanFrame stale;
    for (int n = 0; n < 1024 && port_.receive(stale) == hal::CanStatus::kOk; ++n) {
    }
    enter(TaskState::kWaitBoot, now);
    // Reset communication makes every drive announce itself with a boot-up
    // frame, so the wait does not depend on who started first.
    send(canopen::encode_nmt(canopen::NmtCommand::kResetCommunication, 0));
  }

  // Requests an orderly stop (SIGINT): drives are quick-stopped.
  void stop() {
    if (state_ == TaskState::kStopped || state_ == TaskState::kFaulted) return;
    if (state_ != TaskState::kIdle) quick_stop_drives();
    enter(TaskState::kStopped, clock_.now_us());
  }

  // Non-blocking: drains the port, advances the state machine, checks timeouts.
  // Never inlined: it is the root of the per-cycle stack analysis
  // (tests/mcu/mcu_checks.py task) and of the cycle's cost.
  __attribute__((noinline)) void poll() {
    if (state_ == TaskState::kIdle) return;
    hal::CanFrame f;
    // Bounded so that a flooded bus cannot starve the timeout checks: at
    // 1 kHz a cycle has 2 TPDOs; 64 frames is 30 cycles' worth.
    // One clock read per poll: every frame drained here was already queued
    // when the poll began (and a cycle now has 4 feedback frames, not 2).
    const uint64_t rx_us = clock_.now_us();
    for (int n = 0; n < 64; ++n) {
      const hal::CanStatus s = port_.receive(f);
      if (s != hal::CanStatus::kOk) break;
      on_frame(f, rx_us);
    }
    if constexpr (hal::has_rx_lost_v<Port>) {
      // A frame the port dropped is a gap in the protocol (a TPDO1, an EMCY,
      // a boot-up) that no later frame repairs: the port is overloaded.
      const uint32_t lost = port_.rx_lost() - rx_lost_at_start_;
      if (lost > cfg_.frames_lost_limit && !done()) latch(TaskFault::kFramesLost, 0, lost);
    }
    flush();
    service(clock_.now_us());
    flush();
  }

  TaskState state() const { return state_; }
  const FaultReport& fault() const { return fault_; }
  bool done() const { return state_ == TaskState::kStopped || state_ == TaskState::kFaulted; }
  uint32_t cycles_done() const { return cycles_done_; }
  uint64_t tick_misses() const { return tick_.missed(); }
  uint32_t late_cycles() const { return late_cycles_; }
  // Cycles that ended without both TPDO1s (the torque was held; see
  // ControlConfig::feedback_miss_limit). SYNC is never skipped.
  uint32_t incomplete_cycles() const { return incomplete_cycles_; }
  // TPDO1s that replaced an earlier one of the same drive in the open cycle
  // (a late frame of the previous cycle, or a CAN retransmission).
  uint32_t replaced_feedback() const { return replaced_feedback_; }
  // Cyclic SYNCs sent (the quick stop's SYNC not included).
  uint32_t syncs_sent() const { return syncs_sent_; }
  uint32_t error_frames() const { return error_frames_; }
  // Frames the TX queue dropped because it was full (all time).
  uint32_t tx_dropped() const { return tx_.dropped(); }
  // When poll() should run next at the latest (for the caller's wait).
  uint64_t next_deadline_us() const {
    const uint64_t now = clock_.now_us();
    uint64_t d = now + 1000;  // 1 ms: timeouts and heartbeats are coarser
    if (state_ == TaskState::kRunning && !cfg_.lockstep && tick_.next_deadline_us() < d) {
      d = tick_.next_deadline_us();
    }
    return d;
  }

 private:
  static constexpr uint64_t ms(uint32_t v) { return static_cast<uint64_t>(v) * 1000u; }

  // ---- transmit: a refused frame is a fault (first fault wins).
  void send(const hal::CanFrame& f) {
    const hal::CanStatus s = tx_.push(f);
    if (s != hal::CanStatus::kOk) latch(TaskFault::kSendFailed, 0, static_cast<uint32_t>(s));
  }
  void flush() {
    const hal::CanStatus s = tx_.flush();
    if (s != hal::CanStatus::kOk) latch(TaskFault::kSendFailed, 0, static_cast<uint32_t>(s));
  }

  // ---- state and faults
  void enter(TaskState s, uint64_t now) {
    state_ = s;
    state_since_us_ = now;
    obs_.on_state(s);
  }

  void latch(TaskFault f, uint8_t node, uint32_t detail) {
    if (fault_.fault != TaskFault::kNone) return;  // first fault wins
    fault_.fault = f;
    fault_.node = node;
    fault_.detail = detail;
    fault_.cycle = cycle_;
    fault_.state = state_;
    obs_.on_fault(fault_);
    if (state_ == TaskState::kConfigure || state_ == TaskState::kRunning) quick_stop_drives();
    if (cfg_.telemetry_divider != 0 && state_ != TaskState::kIdle) {
      // The fault on the bus at once (best effort, like the quick stop).
      (void)tx_.push(task::encode_telemetry_status(cfg_.own_node_id, telemetry_status(0)));
      (void)tx_.flush();
    }
    enter(TaskState::kFaulted, clock_.now_us());
  }

  // Zero torque with a quick-stop controlword to every drive, then a SYNC so
  // that the synchronous RPDO takes effect now rather than never. Best
  // effort: a frame the port refuses here is not a new fault (the task is
  // stopping or already faulted), and the drives' own watchdogs remain.
  void quick_stop_drives() {
    for (int i = 0; i < kDrives; ++i) {
      (void)tx_.push(canopen::encode_rpdo1(cfg_.node_id[i], canopen::CommandPdo{0, canopen::kCwQuickStop}));
    }
    (void)tx_.push(canopen::encode_sync());
    (void)tx_.flush();
  }

  int drive_index(uint8_t node) const {
    for (int i = 0; i < kDrives; ++i) {
      if (cfg_.node_id[i] == node) return i;
    }
    return -1;
  }

  // ---- receive side
  // always_inline: one frame for poll + on_frame, as before TPDO2 made it
  // too big for the inliner (the cycle stack budget, 512 B).
  __attribute__((always_inline)) void on_frame(const hal::CanFrame& f, uint64_t now) {
    if (f.error()) {
      ++error_frames_;
      if (port_.bus_state() == hal::BusState::kBusOff) latch(TaskFault::kBusOff, 0, f.id);
      return;
    }
    if (done()) return;
    // The cases below are task::kRxFunctionCodes (task/rx_ids.hpp), the list
    // every receive filter is built from.
    const uint32_t fc = canopen::function_code(f.id);
    const uint8_t node = canopen::node_of(f.id);
    const int i = drive_index(node);
    if (i < 0 || f.id > hal::kCanStdIdMask) return;  // not ours (the filter normally drops these)
    switch (fc) {
      case canopen::kCobHeartbeat: on_heartbeat(f, i, now); break;
      case canopen::kCobEmcy: on_emcy(f, i); break;
      case canopen::kCobSdoTx: on_sdo(f, i, now); break;
      case canopen::kCobTpdo1: on_tpdo(f, i, now); break;
      case canopen::kCobTpdo2: on_tpdo2(f, i, now); break;
      default: break;
    }
  }

  void on_heartbeat(const hal::CanFrame& f, int i, uint64_t now) {
    uint8_t node = 0;
    canopen::NmtState st{};
    if (canopen::decode_heartbeat(f, node, st) != canopen::DecodeStatus::kOk) return;
    const bool first = monitor_.on_heartbeat(i, now, st == canopen::NmtState::kBootUp);
    if (state_ == TaskState::kWaitBoot && first) {
      obs_.on_note("drive present", node, static_cast<uint32_t>(st));
    }
    if (state_ == TaskState::kRunning && st != canopen::NmtState::kOperational) {
      latch(TaskFault::kDriveNotOperational, node, static_cast<uint32_t>(st));
    }
  }

  void on_emcy(const hal::CanFrame& f, int i) {
    uint8_t node = 0;
    canopen::Emcy e;
    if (canopen::decode_emcy(f, node, e) != canopen::DecodeStatus::kOk) return;
    if (e.error_code == canopen::kEmcyNoError) return;  // "error reset": informational
    // During boot a drive may report a fault left over from a previous run;
    // the 402 walk resets it. While running any EMCY is a fault.
    if (state_ == TaskState::kRunning) {
      latch(TaskFault::kEmcyReceived, cfg_.node_id[i], e.error_code);
    } else {
      obs_.on_note("emcy during boot", cfg_.node_id[i], e.error_code);
    }
  }

  // ---- configuration: one drive after the other, one SDO at a time.
  void sdo_request(const task::SdoRequest& r, uint64_t now) {
    send(sdo_.begin(cfg_.node_id[setup_drive_], r, now));
  }

  void configure_drive(int i, uint64_t now) {
    setup_drive_ = i;
    sdo_request(setup_.begin(now), now);
  }

  void on_sdo(const hal::CanFrame& f, int i, uint64_t now) {
    const uint8_t node = cfg_.node_id[i];
    uint32_t value = 0;
    switch (sdo_.on_response(f, node, value)) {
      case task::SdoResult::kIgnored: return;
      case task::SdoResult::kAborted:
      case task::SdoResult::kWrongKind: latch(TaskFault::kSdoAbort, node, value); return;
      case task::SdoResult::kDone: break;
    }
    const task::SetupStep st = setup_.on_done(value, now, ms(cfg_.enable_timeout_ms));
    if (st.have_status) obs_.on_note(canopen::to_string(st.drive_state), node, st.statusword);
    switch (st.kind) {
      case task::SetupStep::Kind::kRequest: sdo_request(st.request, now); break;
      case task::SetupStep::Kind::kFault: latch(st.fault, node, st.detail); break;
      case task::SetupStep::Kind::kEnabled:
        if (setup_drive_ + 1 < kDrives) {
          configure_drive(setup_drive_ + 1, now);
        } else {
          begin_running(now);
        }
        break;
    }
  }

  // ---- cyclic exchange
  void begin_running(uint64_t now) {
    enter(TaskState::kRunning, now);
    cycle_ = 0;
    cycles_done_ = 0;
    cyc_.reset(/*require_status=*/true);
    tel_phase_ = 0;
    control_.reset();
    for (int i = 0; i < kDrives; ++i) last_raw_[i] = 0;
    monitor_.rearm(now);
    tick_ = hal::PeriodicTick(now, period_us_);
    first_sync_ = true;
    if (cfg_.lockstep) send_sync(now);
  }

  void send_sync(uint64_t now) {
    ++syncs_sent_;
    cyc_.open(now);
    send(canopen::encode_sync());
  }

  void on_tpdo(const hal::CanFrame& f, int i, uint64_t now) {
    if (state_ != TaskState::kRunning) return;
    canopen::FeedbackPdo p;
    const canopen::DecodeStatus ds = canopen::decode_tpdo1(f, cfg_.node_id[i], p);
    if (ds != canopen::DecodeStatus::kOk) {
      latch(TaskFault::kMalformedFeedback, cfg_.node_id[i], static_cast<uint32_t>(ds));
      return;
    }
    // A frame that starts this drive's feedback of the open cycle is checked
    // with the pair in complete_cycle(); any other (no cycle open, or a
    // second frame that replaces the first) is checked here, and so is the
    // frame it replaces: each frame is checked once, none twice on the
    // normal path (the cycle's instruction budget).
    if (control_.armed() && !(cyc_.is_open() && !cyc_.have(i)) && !other_frame_plausible(i, p)) return;
    switch (cyc_.on_feedback(i, p)) {
      case task::CyclicExchange::Accept::kComplete: complete_cycle(now); break;
      case task::CyclicExchange::Accept::kReplaced: ++replaced_feedback_; break;
      default: break;
    }
  }

  // Every TPDO1 is checked, also one that no cycle will use (late,
  // duplicate, replaced, after the cycle completed, in a cycle that ended
  // incomplete): a drive reporting a jump or an impossible speed is faulty
  // whether or not this frame would have reached the law. The allowance has
  // one period more than the cycle check, for a frame that is one SYNC
  // stale. Out of line: its locals are gone before complete_cycle() runs the
  // law (the cycle's stack budget).
  __attribute__((noinline)) bool arrival_plausible(int i, const canopen::FeedbackPdo& p) {
    const task::FeedbackCheck fc =
        control_.check_arrival(i, canopen::position_rad(p.position_counts, cfg_.wire),
                               canopen::velocity_radps(p.velocity_raw, cfg_.wire), cycle_);
    if (fc.verdict == task::FeedbackVerdict::kOk) return true;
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

  void on_tpdo2(const hal::CanFrame& f, int i, uint64_t now) {
    if (state_ != TaskState::kRunning) return;
    uint16_t sw = 0;
    const canopen::DecodeStatus ds = canopen::decode_tpdo2(f, cfg_.node_id[i], sw);
    if (ds != canopen::DecodeStatus::kOk) {
      latch(TaskFault::kMalformedFeedback, cfg_.node_id[i], static_cast<uint32_t>(ds));
      return;
    }
    if (cyc_.on_status(i, sw) == task::CyclicExchange::Accept::kComplete) complete_cycle(now);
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
    r.k = cycle_;
    r.t_s = static_cast<float>(cycle_) * control_.limits().feedback.dt_s;
    r.sync_us = cyc_.sync_us();
    for (int i = 0; i < kDrives; ++i) {
      r.m.q_rad[i] = canopen::position_rad(cyc_.feedback(i).position_counts, cfg_.wire);
      r.m.dq_radps[i] = canopen::velocity_radps(cyc_.feedback(i).velocity_raw, cfg_.wire);
      r.statusword[i] = cyc_.statusword(i);
    }
    control_.step(r, ref_, r);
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
    if (r.command_us - r.sync_us > period_us_) ++late_cycles_;
    send_telemetry(r, now);
    ++cycles_done_;
    if (cfg_.lockstep) ++cycle_;  // real time: set from the tick at the next SYNC
    obs_.on_cycle(r);
    if (state_ != TaskState::kRunning) return;  // the observer may have stopped us
    // Lockstep: `cycles` SYNCs (each advances the drives' plant by one
    // period, missed or not). Real time: `cycles` periods of wall time
    // (cycles lost on a slow host do not lengthen the run).
    const uint32_t progress = cfg_.lockstep ? cycle_ : cycle_ + 1u;
    if (cfg_.cycles != 0 && progress >= cfg_.cycles) {
      quick_stop_drives();
      enter(TaskState::kStopped, now);
      return;
    }
    if (cfg_.lockstep) send_sync(clock_.now_us());
  }

  // ---- telemetry (task/telemetry.hpp)
  task::TelemetryStatus telemetry_status(uint64_t feedback_age_us) const {
    task::TelemetryStatus t;
    t.fault_code = static_cast<uint8_t>(fault_.fault);
    t.fault_node = fault_.node;
    t.feedback_age_us = feedback_age_us;
    t.late_cycles = late_cycles_;
    t.incomplete_cycles = incomplete_cycles_;
    return t;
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
      task::TelemetryCycle t;
      t.phase = r.cmd.phase;
      t.s = r.cmd.s;
      t.time_to_tf_s = cfg_.law.tf_s - r.t_s;
      t.bus = port_.bus_state();
      (void)tx_.push(task::encode_telemetry_cycle(cfg_.own_node_id, t));
    } else if (phase == d / 2) {
      (void)tx_.push(task::encode_telemetry_status(cfg_.own_node_id, telemetry_status(now - r.sync_us)));
    }
  }

  // ---- timeouts, producer heartbeat, period tick
  void service(uint64_t now) {
    if (done()) return;
    if (now >= next_heartbeat_us_) {
      next_heartbeat_us_ = now + ms(cfg_.heartbeat_period_ms);
      send(canopen::encode_heartbeat(cfg_.own_node_id, canopen::NmtState::kOperational));
    }
    switch (state_) {
      case TaskState::kWaitBoot: service_boot(now); break;
      case TaskState::kConfigure:
        if (sdo_.expire(now, ms(cfg_.sdo_timeout_ms))) {
          latch(TaskFault::kSdoTimeout, sdo_.node(), sdo_.index());
        }
        break;
      case TaskState::kRunning: service_running(now); break;
      default: break;
    }
  }

  void service_boot(uint64_t now) {
    if (monitor_.all_seen()) {
      for (int i = 0; i < kDrives; ++i) {
        send(canopen::encode_nmt(canopen::NmtCommand::kStart, cfg_.node_id[i]));
      }
      enter(TaskState::kConfigure, now);
      configure_drive(0, now);
    } else if (now - state_since_us_ > ms(cfg_.boot_timeout_ms)) {
      latch(TaskFault::kBootTimeout, cfg_.node_id[monitor_.first_unseen()], 0);
    }
  }

  void service_running(uint64_t now) {
    uint32_t age_ms = 0;
    const int lost = monitor_.lost(now, ms(cfg_.heartbeat_timeout_ms), age_ms);
    if (lost >= 0) {
      latch(TaskFault::kHeartbeatLost, cfg_.node_id[lost], age_ms);
      return;
    }
    if (cfg_.lockstep) {
      if (cyc_.is_open() && now - cyc_.sync_us() > ms(cfg_.lockstep_feedback_timeout_ms)) {
        // The drives advanced their plant at this SYNC whether or not we
        // heard from them: the next SYNC is the next cycle.
        if (!end_incomplete_cycle()) return;
        // Law time starts (t = 0, arming) at the first completed cycle.
        if (control_.armed()) ++cycle_;
        if (cfg_.cycles != 0 && cycle_ >= cfg_.cycles) {
          quick_stop_drives();
          enter(TaskState::kStopped, now);
          return;
        }
        send_sync(now);
      }
      return;
    }
    if (!tick_.due(now)) return;
    // SYNC goes out on every tick, also when the previous cycle is still
    // open: a lost TPDO1 can only be made up by the next SYNC (issue 7).
    if (cyc_.is_open() && !end_incomplete_cycle()) return;
    // Law time follows the period grid (t = k dt with k the tick index), so
    // skipped ticks do not slow the reference down. Cycle 0 (t = 0, arming)
    // is the first cycle that completes, even when the first tick came late
    // or the first SYNCs went unanswered.
    if (first_sync_ || !control_.armed()) {
      tick_base_ = tick_.count() - 1u;
      first_sync_ = false;
    }
    const uint64_t k = tick_.count() - 1u - tick_base_;
    if (cfg_.cycles != 0 && k >= cfg_.cycles) {
      quick_stop_drives();
      enter(TaskState::kStopped, now);
      return;
    }
    cycle_ = static_cast<uint32_t>(k);
    send_sync(now);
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
    ++incomplete_cycles_;
    for (int d = 0; d < kDrives; ++d) {
      send(canopen::encode_rpdo1(cfg_.node_id[d],
                                 canopen::CommandPdo{last_raw_[d], canopen::kCwEnableOperation}));
    }
    return !done();
  }

  Port& port_;
  const Clock& clock_;
  ControlConfig cfg_;
  const Ref& ref_;
  Observer& obs_;

  TaskState state_ = TaskState::kIdle;
  FaultReport fault_;
  uint64_t state_since_us_ = 0;
  uint64_t period_us_ = 1000;
  hal::PeriodicTick tick_;

  task::TxQueue<Port> tx_;
  task::DriveMonitor monitor_;
  uint64_t next_heartbeat_us_ = 0;

  task::SdoClient sdo_;
  task::DriveSetup setup_;
  int setup_drive_ = 0;

  task::CyclicExchange cyc_;
  uint32_t tel_phase_ = 0;  // cycles since the last telemetry TPDO1, mod divider
  task::Cycle control_;
  CycleRecord rec_;
  uint32_t cycle_ = 0;
  uint32_t cycles_done_ = 0;
  uint32_t late_cycles_ = 0;
  uint32_t incomplete_cycles_ = 0;
  uint32_t replaced_feedback_ = 0;
  uint32_t syncs_sent_ = 0;
  int16_t last_raw_[kDrives] = {0, 0};
  bool first_sync_ = true;
  uint64_t tick_base_ = 0;
  uint32_t error_frames_ = 0;
  uint32_t rx_lost_at_start_ = 0;
};

}  // namespace ftsmc
