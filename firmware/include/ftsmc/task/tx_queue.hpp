// Transmit side of the control task: a small FIFO in front of the CAN port
// that absorbs kWouldBlock (socket buffer or TX mailboxes full) and keeps
// frame order.
//
// It reports, it does not react: push() and flush() return the port's
// status and the task decides what a failure means. A call back into the
// task's fault latch would send a quick stop through the queue again: a
// cycle in the call graph that no stack analysis can bound.
#pragma once

#include <cstdint>

#include "ftsmc/hal/can.hpp"

namespace ftsmc::task {

template <class Port, uint32_t kDepth = 32>
class TxQueue {
  // 32 frames are more than 6 cycles of traffic (5 frames per cycle).
  static_assert(kDepth >= 2 && (kDepth & (kDepth - 1u)) == 0, "depth must be a power of two");

 public:
  explicit TxQueue(Port& port) : port_(port) {}

  // Sends f now if nothing is waiting, else queues it behind the waiting
  // frames. kOk: sent or queued. kWouldBlock: the queue is full and f is
  // dropped. Any other status: the port refused f (dropped).
  hal::CanStatus push(const hal::CanFrame& f) {
    if (count_ == 0) {
      const hal::CanStatus s = port_.send(f);
      if (s != hal::CanStatus::kWouldBlock) return s;
    }
    if (count_ == kDepth) {
      ++dropped_;
      return hal::CanStatus::kWouldBlock;
    }
    q_[(head_ + count_) & (kDepth - 1u)] = f;
    ++count_;
    return hal::CanStatus::kOk;
  }

  // Hands queued frames to the port until it blocks. A frame the port
  // refuses with a hard error is dropped and the rest still go; the first
  // such status is returned (kOk when there was none).
  hal::CanStatus flush() {
    hal::CanStatus first = hal::CanStatus::kOk;
    while (count_ > 0) {
      const hal::CanStatus s = port_.send(q_[head_]);
      if (s == hal::CanStatus::kWouldBlock) break;
      head_ = (head_ + 1u) & (kDepth - 1u);
      --count_;
      if (s != hal::CanStatus::kOk && first == hal::CanStatus::kOk) first = s;
    }
    return first;
  }

  uint32_t pending() const { return count_; }
  // Frames dropped because the queue was full (all time).
  uint32_t dropped() const { return dropped_; }
  static constexpr uint32_t depth() { return kDepth; }

 private:
  Port& port_;
  hal::CanFrame q_[kDepth];
  uint32_t head_ = 0;
  uint32_t count_ = 0;
  uint32_t dropped_ = 0;
};

}  // namespace ftsmc::task
