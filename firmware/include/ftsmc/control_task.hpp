// The controller's task: the only firmware part that talks to hal/.
//
// Boot:    NMT reset communication -> wait for boot-up/heartbeat of every
//          drive (timeout) -> NMT start -> SDO 0x6060 = 10 (CST), read back
//          0x6061 -> walk CiA 402 to "operation enabled" by SDO (0x6041 read,
//          0x6040 write) -> running.
// Cycle k: SYNC -> both TPDO1 (feedback sampled at SYNC k) -> decode ->
//          validate -> law::step(t_k = k * dt_s) -> guard -> RPDO1 to each
//          drive (applied by the drive at SYNC k+1). The law is armed on the
//          feedback of cycle 0.
// Faults:  latched (first one wins) with a numbered code and the node; the
//          task then commands zero torque with a quick-stop controlword.
//
// Templated on the CAN port, the clock and an observer (compile-time HAL:
// no virtual call per frame). No heap, no exceptions, float only.
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/hal/clock.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/reference.hpp"
#include "ftsmc/wire_units.hpp"

namespace ftsmc {

constexpr int kDrives = 2;

// Why the task stopped commanding torque. Numbered: printed, logged and
// returned by ftsmc-controller; never renumber.
enum class TaskFault : uint8_t {
  kNone = 0,
  kInvalidConfig = 1,        // detail: ConfigStatus
  kBootTimeout = 2,          // no boot-up/heartbeat from `node` within boot_timeout_ms
  kSdoTimeout = 3,           // no SDO answer from `node` within sdo_timeout_ms; detail: index
  kSdoAbort = 4,             // `node` aborted an SDO; detail: abort code
  kModeNotAccepted = 5,      // 0x6061 read back != 10; detail: value read
  kEnableTimeout = 6,        // `node` not operation enabled within enable_timeout_ms; detail: statusword
  kFeedbackMissing = 7,      // no TPDO1 from `node` for feedback_miss_limit cycles (or the lockstep timeout)
  kHeartbeatLost = 8,        // no heartbeat from `node` within heartbeat_timeout_ms
  kEmcyReceived = 9,         // EMCY from `node`; detail: error code
  kMalformedFeedback = 10,   // TPDO1-id frame from `node` that does not decode; detail: DecodeStatus
  kImplausibleFeedback = 11, // feedback of `node` non-finite or jumping; detail: 1 jump, 2 speed, 3 non-finite
  kLawFault = 12,            // law::arm/step failed; detail: law::Fault
  kBusOff = 13,              // CAN controller bus-off
  kSendFailed = 14,          // the port refused a frame (hard error or TX queue full); detail: CanStatus
  kDriveNotOperational = 15, // `node` left NMT operational (heartbeat/boot-up); detail: NMT state
};
const char* to_string(TaskFault f);

// Numbered, never renumbered.
enum class TaskState : uint8_t {
  kIdle = 0,        // before start()
  kWaitBoot = 1,    // waiting for boot-up or heartbeat of all drives
  kConfigure = 2,   // SDO: mode of operation, 402 walk
  kRunning = 3,     // cyclic exchange
  kStopped = 4,     // finished or stopped on request: drives quick-stopped
  kFaulted = 5,     // fault latched: zero torque, quick stop
};
const char* to_string(TaskState s);

// Numbered configuration check results.
enum class ConfigStatus : uint8_t {
  kOk = 0,
  kInvalidLawParams = 1,
  kRateOutOfRange = 2,       // 1 <= rate_hz <= 10000
  kNodeIdInvalid = 3,        // 1..127, distinct, not the controller's own id
  kTorqueLimitInvalid = 4,   // finite, > 0
  kTimeoutInvalid = 5,       // every timeout > 0
  kTooManyCycles = 6,        // cycles <= 2^24: float(k) stays exact
};
const char* to_string(ConfigStatus s);

struct ControlConfig {
  uint8_t node_id[kDrives] = {1, 2};
  // The controller's own heartbeat id (consumed by the drives' watchdog).
  uint8_t own_node_id = 0x7F;
  uint32_t rate_hz = 1000;
  // Cycles to run; 0 = until stop(). 2^24 max so that float(k) * dt is exact in k.
  uint32_t cycles = 0;
  // Lockstep: SYNC k+1 goes out as soon as cycle k's RPDOs are sent
  // (deterministic, as fast as the bus allows); otherwise on the period tick.
  bool lockstep = false;
  uint32_t boot_timeout_ms = 3000;
  uint32_t sdo_timeout_ms = 500;
  uint32_t enable_timeout_ms = 3000;
  uint32_t heartbeat_period_ms = 50;    // producer
  // Consumer: 10 producer periods of the drive (100 ms); generous because
  // the HIL rig runs under software emulation, about 10x slower.
  uint32_t heartbeat_timeout_ms = 1000;
  // Real-time mode: consecutive cycles without a TPDO1 of a drive -> fault.
  uint32_t feedback_miss_limit = 20;
  // Lockstep mode: SYNC without both TPDO1 for this long -> fault.
  uint32_t lockstep_feedback_timeout_ms = 1000;
  // Output guard, applied after the law and before the wire. 300 N m is
  // below the int16 wire range (327.67 N m) and above what the paper's run
  // needs.
  float torque_limit_Nm = 300.0f;
  law::Params law = law::kPaperParams;
  WireUnits wire = kDefaultWireUnits;
};

inline ConfigStatus validate(const ControlConfig& c) {
  if (law::validate(c.law) != law::ParamStatus::kOk) return ConfigStatus::kInvalidLawParams;
  if (c.rate_hz < 1 || c.rate_hz > 10000) return ConfigStatus::kRateOutOfRange;
  for (int i = 0; i < kDrives; ++i) {
    if (!canopen::node_id_valid(c.node_id[i]) || c.node_id[i] == c.own_node_id) {
      return ConfigStatus::kNodeIdInvalid;
    }
  }
  if (c.node_id[0] == c.node_id[1] || !canopen::node_id_valid(c.own_node_id)) {
    return ConfigStatus::kNodeIdInvalid;
  }
  if (!is_finite(c.torque_limit_Nm) || !(c.torque_limit_Nm > 0.0f)) {
    return ConfigStatus::kTorqueLimitInvalid;
  }
  if (c.boot_timeout_ms == 0 || c.sdo_timeout_ms == 0 || c.enable_timeout_ms == 0 ||
      c.heartbeat_period_ms == 0 || c.heartbeat_timeout_ms == 0 || c.feedback_miss_limit == 0 ||
      c.lockstep_feedback_timeout_ms == 0) {
    return ConfigStatus::kTimeoutInvalid;
  }
  if (c.cycles > (1u << 24)) return ConfigStatus::kTooManyCycles;
  return ConfigStatus::kOk;
}

struct FaultReport {
  TaskFault fault = TaskFault::kNone;
  uint8_t node = 0;       // 0 = not node specific
  uint32_t detail = 0;    // see TaskFault
  uint32_t cycle = 0;     // cycle index when latched
  TaskState state = TaskState::kIdle;  // state in which it happened
};

struct CycleRecord {
  uint32_t k = 0;
  float t_s = 0.0f;
  law::Measurement m;
  RefSample ref;
  law::Command cmd;
  Vec2 torque_Nm;            // after the guard (what is encoded)
  int16_t torque_raw[kDrives] = {0, 0};
  uint64_t sync_us = 0;      // SYNC sent
  uint64_t command_us = 0;   // both RPDO1 handed to the port
};

// Observer: what the task tells its caller. All calls happen inside poll().
struct NullObserver {
  void on_cycle(const CycleRecord&) {}
  void on_state(TaskState) {}
  void on_fault(const FaultReport&) {}
  // Boot progress: a static string, the node (0 = all) and a value.
  void on_note(const char*, uint8_t, uint32_t) {}
};

template <class Port, class Clock, class Observer = NullObserver>
class ControlTask {
  static_assert(hal::is_can_port_v<Port>, "Port must satisfy the CanPort contract (hal/can.hpp)");
  static_assert(hal::is_clock_v<Clock>, "Clock must provide uint64_t now_us() const");

 public:
  ControlTask(Port& port, const Clock& clock, const ControlConfig& cfg, const Reference& ref,
              Observer& obs)
      : port_(port), clock_(clock), cfg_(cfg), ref_(ref), obs_(obs) {}

  // Validates the configuration and starts the boot sequence.
  void start() {
    const ConfigStatus cs = validate(cfg_);
    if (cs != ConfigStatus::kOk) {
      latch(TaskFault::kInvalidConfig, 0, static_cast<uint32_t>(cs));
      return;
    }
    dt_s_ = 1.0f / static_cast<float>(cfg_.rate_hz);
    period_us_ = 1000000u / cfg_.rate_hz;
    const uint64_t now = clock_.now_us();
    next_heartbeat_us_ = now;
    for (int i = 0; i < kDrives; ++i) {
      seen_[i] = false;
      last_heartbeat_us_[i] = now;
    }
    enter(TaskState::kWaitBoot, now);
    // Reset communication makes every drive announce itself with a boot-up
    // frame, so the wait does not depend on who started first.
    send(canopen::encode_nmt(canopen::NmtCommand::kResetCommunication, 0));
  }

  // Requests an orderly stop (SIGINT): drives are quick-stopped.
  void stop() {
    if (state_ == TaskState::kStopped || state_ == TaskState::kFaulted) return;
    if (state_ == TaskState::kIdle) {
      enter(TaskState::kStopped, clock_.now_us());
      return;
    }
    quick_stop_drives();
    enter(TaskState::kStopped, clock_.now_us());
  }

  // Non-blocking: drains the port, advances the state machine, checks timeouts.
  void poll() {
    if (state_ == TaskState::kIdle) return;
    hal::CanFrame f;
    // Bounded so that a flooded bus cannot starve the timeout checks: at
    // 1 kHz a cycle has 2 TPDOs; 64 frames is 30 cycles' worth.
    for (int n = 0; n < 64; ++n) {
      const hal::CanStatus s = port_.receive(f);
      if (s != hal::CanStatus::kOk) break;
      on_frame(f, clock_.now_us());
    }
    flush_tx();
    service(clock_.now_us());
    flush_tx();
  }

  TaskState state() const { return state_; }
  const FaultReport& fault() const { return fault_; }
  bool done() const { return state_ == TaskState::kStopped || state_ == TaskState::kFaulted; }
  uint32_t cycles_done() const { return cycles_done_; }
  uint64_t tick_misses() const { return tick_.missed(); }
  uint32_t late_cycles() const { return late_cycles_; }
  // Real time: period ticks without a SYNC because the previous cycle was open.
  uint32_t skipped_syncs() const { return skipped_syncs_; }
  uint32_t error_frames() const { return error_frames_; }
  float dt_s() const { return dt_s_; }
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
  // ---- transmit side: a small queue absorbs kWouldBlock (socket buffer
  // full); 32 frames are more than 6 cycles of traffic.
  static constexpr int kTxDepth = 32;

  void send(const hal::CanFrame& f) {
    if (tx_count_ == 0) {
      const hal::CanStatus s = port_.send(f);
      if (s == hal::CanStatus::kOk) return;
      if (s != hal::CanStatus::kWouldBlock) {
        send_failed(s);
        return;
      }
    }
    if (tx_count_ == kTxDepth) {
      send_failed(hal::CanStatus::kWouldBlock);
      return;
    }
    tx_[(tx_head_ + tx_count_) % kTxDepth] = f;
    ++tx_count_;
  }

  void flush_tx() {
    while (tx_count_ > 0) {
      const hal::CanStatus s = port_.send(tx_[tx_head_]);
      if (s == hal::CanStatus::kWouldBlock) return;
      tx_head_ = (tx_head_ + 1) % kTxDepth;
      --tx_count_;
      if (s != hal::CanStatus::kOk) send_failed(s);
    }
  }

  void send_failed(hal::CanStatus s) {
    // A fault while stopping must not recurse into another quick stop.
    if (fault_.fault == TaskFault::kNone && !in_quick_stop_) {
      latch(TaskFault::kSendFailed, 0, static_cast<uint32_t>(s));
    }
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
    enter(TaskState::kFaulted, clock_.now_us());
  }

  // Zero torque with a quick-stop controlword to every drive, then a SYNC so
  // that the synchronous RPDO takes effect now rather than never.
  void quick_stop_drives() {
    in_quick_stop_ = true;
    for (int i = 0; i < kDrives; ++i) {
      send(canopen::encode_rpdo1(cfg_.node_id[i], canopen::CommandPdo{0, canopen::kCwQuickStop}));
    }
    send(canopen::encode_sync());
    flush_tx();
    in_quick_stop_ = false;
  }

  int drive_index(uint8_t node) const {
    for (int i = 0; i < kDrives; ++i) {
      if (cfg_.node_id[i] == node) return i;
    }
    return -1;
  }

  // ---- receive side
  void on_frame(const hal::CanFrame& f, uint64_t now) {
    if (f.error()) {
      ++error_frames_;
      if (port_.bus_state() == hal::BusState::kBusOff) latch(TaskFault::kBusOff, 0, f.id);
      return;
    }
    if (done()) return;
    const uint32_t fc = f.id & 0x780u;
    const uint8_t node = static_cast<uint8_t>(f.id & 0x7Fu);
    const int i = drive_index(node);
    if (i < 0 || f.id > hal::kCanStdIdMask) return;  // not ours (the filter normally drops these)
    switch (fc) {
      case canopen::kCobHeartbeat: on_heartbeat(f, i, now); break;
      case canopen::kCobEmcy: on_emcy(f, i); break;
      case canopen::kCobSdoTx: on_sdo(f, i, now); break;
      case canopen::kCobTpdo1: on_tpdo(f, i, now); break;
      default: break;
    }
  }

  void on_heartbeat(const hal::CanFrame& f, int i, uint64_t now) {
    uint8_t node = 0;
    canopen::NmtState st{};
    if (canopen::decode_heartbeat(f, node, st) != canopen::DecodeStatus::kOk) return;
    last_heartbeat_us_[i] = now;
    if (state_ == TaskState::kWaitBoot && !seen_[i]) {
      seen_[i] = true;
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

  // ---- SDO client: one transfer outstanding at a time.
  void sdo_start(int i, bool write, uint16_t index, uint8_t sub, uint32_t value, uint8_t size,
                 uint64_t now) {
    sdo_busy_ = true;
    sdo_node_ = i;
    sdo_write_ = write;
    sdo_index_ = index;
    sdo_sub_ = sub;
    sdo_sent_us_ = now;
    send(write ? canopen::encode_sdo_download(cfg_.node_id[i], index, sub, value, size)
               : canopen::encode_sdo_upload_request(cfg_.node_id[i], index, sub));
  }

  void on_sdo(const hal::CanFrame& f, int i, uint64_t now) {
    if (!sdo_busy_ || i != sdo_node_) return;
    canopen::SdoMessage m;
    if (canopen::decode_sdo_response(f, cfg_.node_id[i], m) != canopen::DecodeStatus::kOk) return;
    if (m.index != sdo_index_ || m.subindex != sdo_sub_) return;  // stale answer
    sdo_busy_ = false;
    if (m.kind == canopen::SdoKind::kAbort) {
      latch(TaskFault::kSdoAbort, cfg_.node_id[i], m.value);
      return;
    }
    if ((m.kind == canopen::SdoKind::kDownload) != sdo_write_) {
      latch(TaskFault::kSdoAbort, cfg_.node_id[i], canopen::kSdoAbortCommand);
      return;
    }
    on_sdo_done(m.value, now);
  }

  // Configuration steps per drive.
  enum class Step : uint8_t { kSetMode, kReadMode, kReadStatus, kWriteControl };

  void configure_begin(uint64_t now) {
    cfg_drive_ = 0;
    step_ = Step::kSetMode;
    drive_since_us_ = now;
    last_cw_ = 0;
    sdo_start(0, true, canopen::kObjModesOfOperation, 0,
              static_cast<uint8_t>(canopen::kModeCyclicSyncTorque), 1, now);
  }

  void on_sdo_done(uint32_t value, uint64_t now) {
    const int i = cfg_drive_;
    const uint8_t node = cfg_.node_id[i];
    switch (step_) {
      case Step::kSetMode:
        step_ = Step::kReadMode;
        sdo_start(i, false, canopen::kObjModesDisplay, 0, 0, 0, now);
        break;
      case Step::kReadMode:
        if (static_cast<int8_t>(value & 0xFFu) != canopen::kModeCyclicSyncTorque) {
          latch(TaskFault::kModeNotAccepted, node, value);
          return;
        }
        step_ = Step::kReadStatus;
        sdo_start(i, false, canopen::kObjStatusword, 0, 0, 0, now);
        break;
      case Step::kReadStatus: {
        last_sw_ = static_cast<uint16_t>(value);
        const canopen::DriveState ds = canopen::decode_statusword(last_sw_);
        obs_.on_note(canopen::to_string(ds), node, last_sw_);
        if (ds == canopen::DriveState::kOperationEnabled) {
          if (i + 1 < kDrives) {
            cfg_drive_ = i + 1;
            step_ = Step::kSetMode;
            drive_since_us_ = now;
            last_cw_ = 0;
            sdo_start(cfg_drive_, true, canopen::kObjModesOfOperation, 0,
                      static_cast<uint8_t>(canopen::kModeCyclicSyncTorque), 1, now);
          } else {
            begin_running(now);
          }
          return;
        }
        if (now - drive_since_us_ > ms(cfg_.enable_timeout_ms)) {
          latch(TaskFault::kEnableTimeout, node, last_sw_);
          return;
        }
        last_cw_ = canopen::next_controlword_towards_enabled(ds, last_cw_);
        step_ = Step::kWriteControl;
        sdo_start(i, true, canopen::kObjControlword, 0, last_cw_, 2, now);
        break;
      }
      case Step::kWriteControl:
        step_ = Step::kReadStatus;
        sdo_start(i, false, canopen::kObjStatusword, 0, 0, 0, now);
        break;
    }
  }

  // ---- cyclic exchange
  void begin_running(uint64_t now) {
    enter(TaskState::kRunning, now);
    cycle_ = 0;
    cycles_done_ = 0;
    for (int i = 0; i < kDrives; ++i) {
      missed_[i] = 0;
      last_heartbeat_us_[i] = now;
    }
    tick_ = hal::PeriodicTick(now, period_us_);
    first_sync_ = true;
    if (cfg_.lockstep) send_sync(now);
  }

  void send_sync(uint64_t now) {
    have_[0] = have_[1] = false;
    cycle_open_ = true;
    sync_us_ = now;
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
    if (!cycle_open_ || have_[i]) return;  // late or duplicate: belongs to no open cycle
    fb_[i] = p;
    have_[i] = true;
    missed_[i] = 0;
    if (have_[0] && have_[1]) complete_cycle(now);
  }

  void complete_cycle(uint64_t now) {
    cycle_open_ = false;
    CycleRecord r;
    r.k = cycle_;
    r.t_s = static_cast<float>(cycle_) * dt_s_;
    r.sync_us = sync_us_;
    for (int i = 0; i < kDrives; ++i) {
      r.m.q_rad[i] = canopen::position_rad(fb_[i].position_counts, cfg_.wire);
      r.m.dq_radps[i] = canopen::velocity_radps(fb_[i].velocity_raw, cfg_.wire);
    }
    // Plausibility before the law sees the values: finite, speed within the
    // law's limit, and no position jump larger than twice what that speed
    // covers in one period plus one count.
    for (int i = 0; i < kDrives; ++i) {
      const uint8_t node = cfg_.node_id[i];
      if (!is_finite(r.m.q_rad[i]) || !is_finite(r.m.dq_radps[i])) {
        latch(TaskFault::kImplausibleFeedback, node, 3);
        return;
      }
      if (abs_f(r.m.dq_radps[i]) > cfg_.law.max_abs_velocity_radps) {
        latch(TaskFault::kImplausibleFeedback, node, 2);
        return;
      }
      const float periods = static_cast<float>(cycle_ - last_cycle_);
      const float max_jump = 2.0f * cfg_.law.max_abs_velocity_radps * dt_s_ * periods +
                             counts_lsb_rad(cfg_.wire.encoder_cpr);
      if (cycle_ > 0 && abs_f(r.m.q_rad[i] - last_q_[i]) > max_jump) {
        latch(TaskFault::kImplausibleFeedback, node, 1);
        return;
      }
    }
    last_q_ = r.m.q_rad;
    last_cycle_ = cycle_;
    r.ref = ref_.sample(r.t_s);
    if (cycle_ == 0) {
      const law::Fault af = law::arm(cfg_.law, law_state_, r.m, r.ref);
      if (af != law::Fault::kNone) {
        latch(TaskFault::kLawFault, 0, static_cast<uint32_t>(af));
        return;
      }
    }
    r.cmd = law::step(cfg_.law, law_state_, r.t_s, r.m, r.ref);
    if (r.cmd.fault != law::Fault::kNone) {
      latch(TaskFault::kLawFault, 0, static_cast<uint32_t>(r.cmd.fault));
      return;
    }
    // Output guard: non-finite -> 0, clamp to the torque limit.
    for (int i = 0; i < kDrives; ++i) {
      float u = r.cmd.torque_Nm[i];
      if (!is_finite(u)) u = 0.0f;
      if (u > cfg_.torque_limit_Nm) u = cfg_.torque_limit_Nm;
      if (u < -cfg_.torque_limit_Nm) u = -cfg_.torque_limit_Nm;
      r.torque_Nm[i] = u;
      canopen::torque_to_raw(u, cfg_.wire, r.torque_raw[i]);
      send(canopen::encode_rpdo1(cfg_.node_id[i],
                                 canopen::CommandPdo{r.torque_raw[i], canopen::kCwEnableOperation}));
    }
    r.command_us = clock_.now_us();
    if (r.command_us - r.sync_us > period_us_) ++late_cycles_;
    ++cycles_done_;
    if (cfg_.lockstep) ++cycle_;  // real time: set from the tick at the next SYNC
    obs_.on_cycle(r);
    if (state_ != TaskState::kRunning) return;  // the observer may have stopped us
    // Lockstep: `cycles` completed cycles. Real time: `cycles` periods of
    // wall time (cycles skipped on a slow host do not lengthen the run).
    const uint32_t progress = cfg_.lockstep ? cycles_done_ : cycle_ + 1u;
    if (cfg_.cycles != 0 && progress >= cfg_.cycles) {
      quick_stop_drives();
      enter(TaskState::kStopped, now);
      return;
    }
    if (cfg_.lockstep) send_sync(clock_.now_us());
  }

  // ---- timeouts, producer heartbeat, period tick
  static constexpr uint64_t ms(uint32_t v) { return static_cast<uint64_t>(v) * 1000u; }

  void service(uint64_t now) {
    if (done()) return;
    if (now >= next_heartbeat_us_) {
      next_heartbeat_us_ = now + ms(cfg_.heartbeat_period_ms);
      send(canopen::encode_heartbeat(cfg_.own_node_id, canopen::NmtState::kOperational));
    }
    switch (state_) {
      case TaskState::kWaitBoot:
        if (seen_[0] && seen_[1]) {
          for (int i = 0; i < kDrives; ++i) {
            send(canopen::encode_nmt(canopen::NmtCommand::kStart, cfg_.node_id[i]));
          }
          enter(TaskState::kConfigure, now);
          configure_begin(now);
        } else if (now - state_since_us_ > ms(cfg_.boot_timeout_ms)) {
          latch(TaskFault::kBootTimeout, cfg_.node_id[seen_[0] ? 1 : 0], 0);
        }
        break;
      case TaskState::kConfigure:
        if (sdo_busy_ && now - sdo_sent_us_ > ms(cfg_.sdo_timeout_ms)) {
          sdo_busy_ = false;
          latch(TaskFault::kSdoTimeout, cfg_.node_id[sdo_node_], sdo_index_);
        }
        break;
      case TaskState::kRunning:
        check_heartbeats(now);
        if (done()) return;
        if (cfg_.lockstep) {
          if (cycle_open_ && now - sync_us_ > ms(cfg_.lockstep_feedback_timeout_ms)) {
            latch(TaskFault::kFeedbackMissing, cfg_.node_id[have_[0] ? 1 : 0], cycle_);
          }
        } else if (tick_.due(now)) {
          if (cycle_open_) {
            // The previous cycle is still waiting for feedback: skip this
            // SYNC rather than pair a late TPDO with the wrong SYNC.
            for (int i = 0; i < kDrives; ++i) {
              if (!have_[i] && ++missed_[i] >= cfg_.feedback_miss_limit) {
                latch(TaskFault::kFeedbackMissing, cfg_.node_id[i], missed_[i]);
                return;
              }
            }
            ++skipped_syncs_;
          } else {
            // Law time follows the period grid (t = k dt with k the tick
            // index), so skipped ticks do not slow the reference down.
            // The first SYNC is cycle 0 even when the first tick came late.
            if (first_sync_) {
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
        }
        break;
      default:
        break;
    }
  }

  void check_heartbeats(uint64_t now) {
    for (int i = 0; i < kDrives; ++i) {
      if (now - last_heartbeat_us_[i] > ms(cfg_.heartbeat_timeout_ms)) {
        latch(TaskFault::kHeartbeatLost, cfg_.node_id[i],
              static_cast<uint32_t>((now - last_heartbeat_us_[i]) / 1000u));
        return;
      }
    }
  }

  Port& port_;
  const Clock& clock_;
  ControlConfig cfg_;
  const Reference& ref_;
  Observer& obs_;

  TaskState state_ = TaskState::kIdle;
  FaultReport fault_;
  uint64_t state_since_us_ = 0;
  float dt_s_ = 1e-3f;
  uint64_t period_us_ = 1000;
  hal::PeriodicTick tick_;

  hal::CanFrame tx_[kTxDepth];
  int tx_head_ = 0;
  int tx_count_ = 0;
  bool in_quick_stop_ = false;

  bool seen_[kDrives] = {false, false};
  uint64_t last_heartbeat_us_[kDrives] = {0, 0};
  uint64_t next_heartbeat_us_ = 0;

  bool sdo_busy_ = false;
  int sdo_node_ = 0;
  bool sdo_write_ = false;
  uint16_t sdo_index_ = 0;
  uint8_t sdo_sub_ = 0;
  uint64_t sdo_sent_us_ = 0;
  int cfg_drive_ = 0;
  Step step_ = Step::kSetMode;
  uint64_t drive_since_us_ = 0;
  uint16_t last_cw_ = 0;
  uint16_t last_sw_ = 0;

  uint32_t cycle_ = 0;
  uint32_t cycles_done_ = 0;
  bool cycle_open_ = false;
  bool have_[kDrives] = {false, false};
  canopen::FeedbackPdo fb_[kDrives];
  uint32_t missed_[kDrives] = {0, 0};
  uint64_t sync_us_ = 0;
  Vec2 last_q_;
  law::State law_state_;
  uint32_t late_cycles_ = 0;
  uint32_t skipped_syncs_ = 0;
  uint32_t last_cycle_ = 0;
  bool first_sync_ = true;
  uint64_t tick_base_ = 0;
  uint32_t error_frames_ = 0;
};

}  // namespace ftsmc
