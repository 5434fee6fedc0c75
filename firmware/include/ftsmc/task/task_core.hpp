// What every phase of the control task shares (control_task.hpp): the port,
// the clock, the configuration, the state, the fault latch with its quick
// stop, the TX queue, the drives' heartbeats and EMCYs, and the run's cycle
// counters. The layers above it (task/running.hpp, task/boot.hpp,
// ControlTask) add the cyclic exchange, the drives' configuration and the
// public interface.
//
// Nothing below latch() calls latch() again (the TX queue returns statuses
// instead of calling back; the quick stop and the fault's telemetry are
// best effort), so the task's call graph stays acyclic and its stack is
// bounded by static analysis.
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/task/drive_monitor.hpp"
#include "ftsmc/task/pacing.hpp"
#include "ftsmc/task/telemetry.hpp"
#include "ftsmc/task/tx_queue.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task {

// How a run went, counted by the task (ControlTask's accessors).
struct RunStats {
  uint32_t late_cycles = 0;        // RPDO1s handed to the port more than a period after SYNC
  uint32_t incomplete_cycles = 0;  // cycles that ended without both drives' feedback (held)
  uint32_t replaced_feedback = 0;  // TPDO1s that replaced an earlier one in the open cycle
  uint32_t syncs_sent = 0;         // cyclic SYNCs (the quick stop's not included)
  uint32_t error_frames = 0;       // error frames the port reported
};

// kParks: the task may park (TaskState::kParked: service mode, running.hpp),
// where the drives' heartbeats and EMCYs are watched as while running.
template <class Port, class Clock, class Observer, bool kParks = false>
class TaskCore {
 protected:
  TaskCore(Port& port, const Clock& clock, const ControlConfig& cfg, Observer& obs)
      : port_(port), clock_(clock), cfg_(cfg), obs_(obs), tx_(port) {}

  static constexpr uint64_t ms(uint32_t v) { return static_cast<uint64_t>(v) * 1000u; }

  bool done() const { return state_ == TaskState::kStopped || state_ == TaskState::kFaulted; }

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
    fault_.cycle = count_.k;
    fault_.state = state_;
    obs_.on_fault(fault_);
    if (state_ == TaskState::kConfigure || state_ == TaskState::kRunning) quick_stop_drives();
    if (cfg_.telemetry_divider != 0 && state_ != TaskState::kIdle) {
      // The fault on the bus at once (best effort, like the quick stop).
      (void)tx_.push(encode_telemetry_status(cfg_.own_node_id, telemetry_status(0)));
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

  // The run ends as asked (ControlConfig::cycles, stop()): drives quick-stopped.
  void finish(uint64_t now) {
    quick_stop_drives();
    enter(TaskState::kStopped, now);
  }

  int drive_index(uint8_t node) const {
    for (int i = 0; i < kDrives; ++i) {
      if (cfg_.node_id[i] == node) return i;
    }
    return -1;
  }

  TelemetryStatus telemetry_status(uint64_t feedback_age_us) const {
    TelemetryStatus t;
    t.fault_code = static_cast<uint8_t>(fault_.fault);
    t.fault_node = fault_.node;
    t.feedback_age_us = feedback_age_us;
    t.late_cycles = stats_.late_cycles;
    t.incomplete_cycles = stats_.incomplete_cycles;
    return t;
  }

  // ---- heartbeats and EMCYs of the drives (every phase)
  void on_heartbeat(const hal::CanFrame& f, int i, uint64_t now) {
    uint8_t node = 0;
    canopen::NmtState st{};
    if (canopen::decode_heartbeat(f, node, st) != canopen::DecodeStatus::kOk) return;
    const bool first = monitor_.on_heartbeat(i, now, st == canopen::NmtState::kBootUp);
    if (state_ == TaskState::kWaitBoot && first) {
      obs_.on_note("drive present", node, static_cast<uint32_t>(st));
    }
    if (watching() && st != canopen::NmtState::kOperational) {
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
    if (watching()) {
      latch(TaskFault::kEmcyReceived, cfg_.node_id[i], e.error_code);
    } else {
      obs_.on_note("emcy during boot", cfg_.node_id[i], e.error_code);
    }
  }

  // The drives' NMT state and EMCYs are faults: running, and parked (the
  // drives quick-stopped, the run going on).
  bool watching() const { return state_ == TaskState::kRunning || (kParks && state_ == TaskState::kParked); }

  // The producer heartbeat, every heartbeat_period_ms.
  void send_heartbeat(uint64_t now) {
    if (now < next_heartbeat_us_) return;
    next_heartbeat_us_ = now + ms(cfg_.heartbeat_period_ms);
    send(canopen::encode_heartbeat(cfg_.own_node_id, canopen::NmtState::kOperational));
  }

  Port& port_;
  const Clock& clock_;
  ControlConfig cfg_;
  Observer& obs_;

  TaskState state_ = TaskState::kIdle;
  FaultReport fault_;
  uint64_t state_since_us_ = 0;

  TxQueue<Port> tx_;
  DriveMonitor monitor_;
  uint64_t next_heartbeat_us_ = 0;

  CycleCount count_;
  RunStats stats_;
};

}  // namespace ftsmc::task
