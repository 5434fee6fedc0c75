// The controller's task: the only firmware part that talks to hal/.
//
// Boot (task/boot.hpp): NMT reset -> boot-up of every drive -> NMT start
//          -> CST mode and the CiA 402 walk to "operation enabled" by SDO.
// Running (task/running.hpp): per cycle SYNC -> both drives' TPDO1
//          (feedback) and TPDO2 (statusword) -> task::Cycle (checks, law,
//          guard) -> RPDO1s; a cycle without both drives' frames holds the
//          previous torque, feedback_miss_limit of them in a row latch
//          feedback_missing. When SYNC goes out is the pacing's
//          (task/pacing.hpp: periodic real time or lockstep, chosen once
//          from ControlConfig::lockstep, or periodic only at compile time).
// Faults (task/task_core.hpp): latched (first one wins) with a numbered
//          code and the node; the task then commands zero torque with a
//          quick-stop controlword. Service mode parks instead of ending
//          the run, until a fault reset walks the drives again
//          (task/running.hpp).
//
// The layers, each one header: TaskCore (state, fault latch, quick stop, TX
// queue, heartbeats) <- Running (the cyclic exchange) <- Boot (the drives'
// configuration) <- ControlTask (the public interface, the receive
// dispatch). The units they sequence, each testable alone (task/):
//   types.hpp           codes, ControlConfig + validate(), reports
//   tx_queue.hpp        FIFO in front of the port; reports, never reacts
//   drive_monitor.hpp   boot presence and heartbeat consumer
//   sdo_client.hpp      one expedited SDO transfer at a time
//   drive_setup.hpp     the per-drive CiA 402 configuration sequence
//   cyclic_exchange.hpp which TPDOs the open SYNC cycle has, misses
//   cycle.hpp           one control cycle: checks, law, guard
//   pacing.hpp          when SYNC goes out; the cycle count
//   telemetry.hpp       the controller's own TPDOs (phase, S, time to tf, fault, ages)
//   service.hpp         service mode (kService): the motion supervisor's state and
//                       the own node's SDO server over controller_od.hpp
//
// Call graph: acyclic (task/task_core.hpp), so the worst-case stack of a
// cycle is bounded by static analysis (-fstack-usage over the graph, rooted
// at poll()). No 64-bit division on the cycle path (hal::div_u64_by_small).
//
// Templated on the CAN port, the clock and an observer (compile-time HAL:
// no virtual call per frame). No heap, no exceptions, float only.
#pragma once

#include <cstdint>
#include <type_traits>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/hal/clock.hpp"
#include "ftsmc/reference.hpp"
#include "ftsmc/task/boot.hpp"
#include "ftsmc/task/rx_ids.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc {

// Ref: the Reference interface (a virtual call per cycle, any trajectory
// chosen at run time) or a final implementation such as PaperReference (a
// direct call: the cycle's call graph then has no indirect call, and its
// stack is bounded by analysis; the MCU image does this).
// Pacing: task::Pacing (periodic or lockstep, from ControlConfig::lockstep)
// or task::PeriodicPacing (periodic only; lockstep refused at start).
// kService: service mode (ControlConfig::service) and the SDO server of
// the own node built in (task/running.hpp); without it, a configuration
// asking for service is refused at start and the own node's SDO requests
// are not received.
template <class Port, class Clock, class Observer = NullObserver, class Ref = Reference,
          class Pacing = task::Pacing, bool kService = false>
class ControlTask : task::Boot<Port, Clock, Observer, Ref, Pacing, kService> {
  static_assert(hal::is_can_port_v<Port>, "Port must satisfy the CanPort contract (hal/can.hpp)");
  static_assert(hal::is_clock_v<Clock>, "Clock must provide uint64_t now_us() const");
  static_assert(std::is_base_of_v<Reference, Ref>, "Ref must implement ftsmc::Reference");
  using Base = task::Boot<Port, Clock, Observer, Ref, Pacing, kService>;
  using Accept = task::CyclicExchange::Accept;
  using Base::cfg_;
  using Base::clock_;
  using Base::latch;
  using Base::port_;
  using Base::state_;

 public:
  ControlTask(Port& port, const Clock& clock, const ControlConfig& cfg, const Ref& ref, Observer& obs)
      : Base(port, clock, cfg, ref, obs) {}

  // Service mode with the configuration record (built with kService only):
  // the record is loaded first, and its law and limits replace
  // ControlConfig's, which are the defaults (used, with the reason in
  // 0x2102, when no valid record is stored); 0x1010 and 0x1011 store into
  // it; then start(). A separate overload, so that start() of a task
  // without service mode is unchanged. Without storage (start() alone)
  // ControlConfig's are used, 0x2102:1 reads 5 (backend failed) and
  // 0x1010 / 0x1011 are refused with 0x06060000.
  template <bool kS = kService, std::enable_if_t<kS, int> = 0>
  void start(const task::ConfigStorage* storage) {
    if (cfg_.service && storage != nullptr) {
      this->svc_.defaults = motion::Config{cfg_.law, cfg_.motion_limits};
      motion::Config c;
      this->svc_.boot = storage->load(storage->store, c, this->svc_.defaults);
      // A record tuned with delay compensation at another rate would
      // predict over a period that does not elapse here.
      if (this->svc_.boot.source == motion::ConfigSource::kStored && !period_fits(c.law, cfg_.rate_hz)) {
        c = this->svc_.defaults;
        this->svc_.boot.source = motion::ConfigSource::kDefaultsOtherPeriod;
      }
      cfg_.law = c.law;
      cfg_.motion_limits = c.limits;
      this->svc_.storage = storage;
    }
    start();
  }

  // Service mode, outside the cycle (built with kService only; call from the
  // context that calls poll(), never from an interrupt):
  //
  // Advances a pending move's torque check by at most max_samples samples
  // (motion::advance_admission). With ControlConfig::
  // motion_check_samples_per_cycle = 0 the cycle never runs the check: the
  // caller's idle loop does, and the next cycle activates the move or
  // answers the refusal. The cost is max_samples times one sample at most
  // (docs/motion.md). kIdle when the supervisor is not stepped.
  template <bool kS = kService, std::enable_if_t<kS, int> = 0>
  motion::CheckStatus advance_admission(int32_t max_samples) {
    if (!this->svc_.stepping) return motion::CheckStatus::kIdle;
    return motion::advance_admission(this->svc_.state, max_samples);
  }
  // Queues a timed waypoint (motion::push_waypoint): the path a board
  // without a waypoint PDO uses. kQueueFull etc. as the supervisor says.
  template <bool kS = kService, std::enable_if_t<kS, int> = 0>
  motion::WaypointRefusal push_waypoint(const motion::Waypoint& w) {
    return motion::push_waypoint(this->svc_.params, this->svc_.state, w);
  }
  // The supervisor's output of the last cycle (0x2001 reads it too).
  template <bool kS = kService, std::enable_if_t<kS, int> = 0>
  const motion::Output& motion_output() const {
    return this->svc_.out;
  }
  // Waypoints queued and not yet entered.
  template <bool kS = kService, std::enable_if_t<kS, int> = 0>
  int32_t waypoints_queued() const {
    return this->svc_.state.reference.waypoints.queued();
  }

  // Validates the configuration and starts the boot sequence.
  void start() {
    ConfigStatus cs = Pacing::can_run(this->pacing_mode()) ? validate(cfg_) : ConfigStatus::kPacingNotBuiltIn;
    if (!kService && cfg_.service) cs = ConfigStatus::kServiceNotBuiltIn;
    if (cs != ConfigStatus::kOk) {
      latch(TaskFault::kInvalidConfig, 0, static_cast<uint32_t>(cs));
      return;
    }
    this->set_limits();
    if constexpr (kService) this->svc_.params = motion_params(cfg_);
    const uint64_t now = clock_.now_us();
    this->next_heartbeat_us_ = now;
    if constexpr (hal::has_rx_lost_v<Port>) rx_lost_at_start_ = port_.rx_lost();
    this->begin_boot(now);
  }

  // Requests an orderly stop (SIGINT): drives are quick-stopped. It ends
  // the run in every state, parked included (service mode).
  void stop() {
    if (state_ == TaskState::kStopped || state_ == TaskState::kFaulted) return;
    if (state_ != TaskState::kIdle) this->quick_stop_drives();
    this->enter(TaskState::kStopped, clock_.now_us());
  }

  // Non-blocking: drains the port, advances the state machine, checks
  // timeouts. Never inlined: it is the root of the per-cycle stack analysis
  // (tests/mcu/mcu_checks.py task) and of the cycle's cost.
  __attribute__((noinline)) void poll() {
    if (state_ == TaskState::kIdle) return;
    hal::CanFrame f;
    // Bounded so that a flooded bus cannot starve the timeout checks: at
    // 1 kHz a cycle has 4 feedback frames; 64 frames is 16 cycles' worth.
    // One clock read per poll: every frame drained here was already queued
    // when the poll began.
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
    this->flush();
    service(clock_.now_us());
    if constexpr (kService) this->settle_service(clock_.now_us());
    this->flush();
  }

  TaskState state() const { return state_; }
  const FaultReport& fault() const { return this->fault_; }
  // Service mode's state (the supervisor's last output, the command the
  // last cycle took: Service::command_applied), for an observer that logs
  // the commands (ftsmc-controller --script-out). Built with kService only.
  template <bool kS = kService, std::enable_if_t<kS, int> = 0>
  const task::Service& service() const {
    return this->svc_;
  }
  bool done() const { return Base::done(); }
  uint32_t cycles_done() const { return this->count_.done; }
  uint64_t tick_misses() const { return this->pacing_.missed(); }
  uint32_t late_cycles() const { return this->stats_.late_cycles; }
  // Cycles that ended without both TPDO1s (the torque was held; see
  // ControlConfig::feedback_miss_limit). SYNC is never skipped.
  uint32_t incomplete_cycles() const { return this->stats_.incomplete_cycles; }
  // TPDO1s that replaced an earlier one of the same drive in the open cycle
  // (a late frame of the previous cycle, or a CAN retransmission).
  uint32_t replaced_feedback() const { return this->stats_.replaced_feedback; }
  // Cyclic SYNCs sent (the quick stop's SYNC not included).
  uint32_t syncs_sent() const { return this->stats_.syncs_sent; }
  uint32_t error_frames() const { return this->stats_.error_frames; }
  // Frames the TX queue dropped because it was full (all time).
  uint32_t tx_dropped() const { return this->tx_.dropped(); }
  // When poll() should run next at the latest (for the caller's wait).
  uint64_t next_deadline_us() const {
    const uint64_t coarse = clock_.now_us() + 1000;  // 1 ms: timeouts and heartbeats are coarser
    return state_ == TaskState::kRunning ? this->pacing_.deadline_us(coarse) : coarse;
  }

 private:
  // always_inline: one frame for poll + on_frame (the cycle stack budget,
  // 512 B). A cycle completes here, from whichever of its frames came last.
  __attribute__((always_inline)) void on_frame(const hal::CanFrame& f, uint64_t now) {
    if (f.error()) {
      ++this->stats_.error_frames;
      if (port_.bus_state() == hal::BusState::kBusOff) latch(TaskFault::kBusOff, 0, f.id);
      return;
    }
    if (done()) return;
    if constexpr (kService) {
      if (f.id == canopen::cob_id(canopen::kCobSdoRx, cfg_.own_node_id)) {
        this->on_sdo_request(f);
        return;
      }
      if (f.id == canopen::cob_id(canopen::kCobRpdo1, cfg_.own_node_id)) {
        this->on_waypoint_pdo(f);
        return;
      }
    }
    // The cases below are task::kRxFunctionCodes (task/rx_ids.hpp), the list
    // every receive filter is built from.
    const uint32_t fc = canopen::function_code(f.id);
    const uint8_t node = canopen::node_of(f.id);
    const int i = this->drive_index(node);
    if (i < 0 || f.id > hal::kCanStdIdMask) return;  // not ours (the filter normally drops these)
    if (fc == canopen::kCobTpdo1 || fc == canopen::kCobTpdo2) {
      const Accept a = fc == canopen::kCobTpdo1 ? this->on_tpdo(f, i) : this->on_tpdo2(f, i);
      if (a == Accept::kComplete) this->complete_cycle(now);
      return;
    }
    switch (fc) {
      case canopen::kCobHeartbeat: this->on_heartbeat(f, i, now); break;
      case canopen::kCobEmcy: this->on_emcy(f, i); break;
      case canopen::kCobSdoTx: this->on_sdo(f, i, now); break;
      default: break;
    }
  }

  // ---- timeouts, producer heartbeat, SYNC
  void service(uint64_t now) {
    if (done()) return;
    this->send_heartbeat(now);
    switch (state_) {
      case TaskState::kWaitBoot: this->service_boot(now); break;
      case TaskState::kConfigure: this->service_configure(now); break;
      case TaskState::kRunning: this->service_running(now); break;
      case TaskState::kParked:
        if constexpr (kService) {
          if (this->service_parked(now)) rewalk(now);
        }
        break;
      default: break;
    }
  }

  // Service mode: a hold from stopped or a fault reset walks the drives
  // again (task/boot.hpp), the port's losses counted afresh.
  void rewalk(uint64_t now) {
    if constexpr (hal::has_rx_lost_v<Port>) rx_lost_at_start_ = port_.rx_lost();
    Base::rewalk(now);
  }

  uint32_t rx_lost_at_start_ = 0;
};

}  // namespace ftsmc
