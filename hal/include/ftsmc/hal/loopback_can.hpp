// An in-memory CAN bus: N ports sharing one bus, no heap. Every frame sent on
// one port is queued at every other port (like SocketCAN's default loopback:
// the sender does not see its own frame). For unit tests and in-process
// rigs; it is not used on the MCU.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/hal/can.hpp"

namespace ftsmc::hal {

template <size_t kPorts, size_t kDepth = 64>
class LoopbackBus {
 public:
  class Port {
   public:
    CanStatus send(const CanFrame& f) {
      if (bus_ == nullptr) return CanStatus::kNotOpen;
      if (!frame_is_valid(f)) return CanStatus::kInvalidFrame;
      if (bus_->drop_tx_) return CanStatus::kOk;  // frame lost on the wire
      return bus_->broadcast(index_, f);
    }
    CanStatus receive(CanFrame& f) {
      if (bus_ == nullptr) return CanStatus::kNotOpen;
      if (count_ == 0) return CanStatus::kWouldBlock;
      f = q_[head_];
      head_ = (head_ + 1) % kDepth;
      --count_;
      return CanStatus::kOk;
    }
    BusState bus_state() const { return state_; }
    void set_bus_state(BusState s) { state_ = s; }
    size_t pending() const { return count_; }
    size_t overruns() const { return overruns_; }

   private:
    friend class LoopbackBus;
    bool push(const CanFrame& f) {
      if (count_ == kDepth) {
        ++overruns_;
        return false;
      }
      q_[(head_ + count_) % kDepth] = f;
      ++count_;
      return true;
    }
    LoopbackBus* bus_ = nullptr;
    size_t index_ = 0;
    CanFrame q_[kDepth];
    size_t head_ = 0;
    size_t count_ = 0;
    size_t overruns_ = 0;
    BusState state_ = BusState::kErrorActive;
  };

  LoopbackBus() {
    for (size_t i = 0; i < kPorts; ++i) {
      ports_[i].bus_ = this;
      ports_[i].index_ = i;
    }
  }
  LoopbackBus(const LoopbackBus&) = delete;
  LoopbackBus& operator=(const LoopbackBus&) = delete;

  Port& port(size_t i) { return ports_[i]; }
  // Simulates a cut cable: frames are accepted and vanish.
  void set_drop(bool drop) { drop_tx_ = drop; }

 private:
  CanStatus broadcast(size_t from, const CanFrame& f) {
    for (size_t i = 0; i < kPorts; ++i) {
      if (i != from) ports_[i].push(f);
    }
    return CanStatus::kOk;
  }
  Port ports_[kPorts];
  bool drop_tx_ = false;
};

}  // namespace ftsmc::hal
