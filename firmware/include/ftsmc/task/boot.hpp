// The control task's boot (control_task.hpp): from start() to running.
//
// Drop what is queued -> NMT reset communication -> wait for the boot-up of
// every drive (timeout; a heartbeat does not count, it may predate the
// reset) -> NMT start -> per drive, one after the other, one SDO at a time
// (task/drive_setup.hpp): 0x6060 = 10 (CST), read back 0x6061, walk CiA 402
// to "operation enabled" (0x6041 read, 0x6040 write) -> running
// (task/running.hpp).
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/task/drive_setup.hpp"
#include "ftsmc/task/running.hpp"
#include "ftsmc/task/sdo_client.hpp"

namespace ftsmc::task {

template <class Port, class Clock, class Observer, class Ref, class PacingT, bool kService = false>
class Boot : public Running<Port, Clock, Observer, Ref, PacingT, kService> {
  using Base = Running<Port, Clock, Observer, Ref, PacingT, kService>;

 protected:
  using Base::cfg_;
  using Base::latch;
  using Base::ms;
  using Base::obs_;
  using Base::port_;
  using Base::send;
  using Base::state_since_us_;

  Boot(Port& port, const Clock& clock, const ControlConfig& cfg, const Ref& ref, Observer& obs)
      : Base(port, clock, cfg, ref, obs) {}

  void begin_boot(uint64_t now) {
    this->monitor_.reset(now);
    // Whatever is queued was sent before the reset below (a previous run's
    // heartbeats, a boot-up from power-on): it proves nothing about the
    // drives after it. Bounded: at most one receive queue's worth.
    hal::CanFrame stale;
    for (int n = 0; n < 1024 && port_.receive(stale) == hal::CanStatus::kOk; ++n) {
    }
    this->enter(TaskState::kWaitBoot, now);
    // Reset communication makes every drive announce itself with a boot-up
    // frame, so the wait does not depend on who started first.
    send(canopen::encode_nmt(canopen::NmtCommand::kResetCommunication, 0));
  }

  void service_boot(uint64_t now) {
    if (this->monitor_.all_seen()) {
      for (int i = 0; i < kDrives; ++i) {
        send(canopen::encode_nmt(canopen::NmtCommand::kStart, cfg_.node_id[i]));
      }
      this->enter(TaskState::kConfigure, now);
      configure_drive(0, now);
    } else if (now - state_since_us_ > ms(cfg_.boot_timeout_ms)) {
      latch(TaskFault::kBootTimeout, cfg_.node_id[this->monitor_.first_unseen()], 0);
    }
  }

  void service_configure(uint64_t now) {
    if (sdo_.expire(now, ms(cfg_.sdo_timeout_ms))) latch(TaskFault::kSdoTimeout, sdo_.node(), sdo_.index());
  }

  // A parked task (service mode, running.hpp) walks the drives again: the
  // boot's walk from the first drive, with no fault latched (a fault in it
  // latches anew) and the port's receive losses counted from now (the
  // caller's). The NMT start is not repeated: the drives' heartbeats said
  // operational throughout.
  void rewalk(uint64_t now) {
    this->fault_ = FaultReport{};
    this->enter(TaskState::kConfigure, now);
    configure_drive(0, now);
  }

  void on_sdo(const hal::CanFrame& f, int i, uint64_t now) {
    if constexpr (kService) {
      if (this->state_ != TaskState::kConfigure) return;  // parked: a late answer of a walk that faulted
    }
    const uint8_t node = cfg_.node_id[i];
    uint32_t value = 0;
    switch (sdo_.on_response(f, node, value)) {
      case SdoResult::kIgnored: return;
      case SdoResult::kAborted:
      case SdoResult::kWrongKind: latch(TaskFault::kSdoAbort, node, value); return;
      case SdoResult::kDone: break;
    }
    const SetupStep st = setup_.on_done(value, now, ms(cfg_.enable_timeout_ms));
    if (st.have_status) obs_.on_note(canopen::to_string(st.drive_state), node, st.statusword);
    switch (st.kind) {
      case SetupStep::Kind::kRequest: sdo_request(st.request, now); break;
      case SetupStep::Kind::kFault: latch(st.fault, node, st.detail); break;
      case SetupStep::Kind::kEnabled:
        if (setup_drive_ + 1 < kDrives) {
          configure_drive(setup_drive_ + 1, now);
        } else {
          this->begin_running(now);
        }
        break;
    }
  }

 private:
  void sdo_request(const SdoRequest& r, uint64_t now) { send(sdo_.begin(cfg_.node_id[setup_drive_], r, now)); }

  void configure_drive(int i, uint64_t now) {
    setup_drive_ = i;
    sdo_request(setup_.begin(now), now);
  }

  SdoClient sdo_;
  DriveSetup setup_;
  int setup_drive_ = 0;
};

}  // namespace ftsmc::task
