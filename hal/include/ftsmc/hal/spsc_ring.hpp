// A single-producer / single-consumer ring of CAN frames for ports whose
// frames arrive in an interrupt handler: the ISR pushes, the control task
// pops. Static storage, fixed capacity (a power of two), no lock, no heap,
// never blocks.
//
// Memory ordering. Each index has one writer: `head_` (next slot to write)
// only the producer, `tail_` (next slot to read) only the consumer. The
// producer writes the slot, then publishes it with head_.store(release); the
// consumer reads head_ with acquire before it reads the slot, and frees the
// slot with tail_.store(release) after copying it, which the producer reads
// with acquire before it reuses the slot. On Cortex-M4 a 32-bit aligned
// load/store is single-copy atomic, so std::atomic<uint32_t> load/store are
// lock-free (plain LDR/STR; GCC adds DMB for acquire/release, which also
// orders the slot accesses against the index on a multi-core host). No
// read-modify-write is used, so no LDREX/STREX and no libatomic.
//
// Indices run freely over uint32_t and wrap at 2^32: the fill level is
// head - tail in modular arithmetic and the slot is index & (kCapacity - 1);
// both stay right across the wrap because kCapacity divides 2^32.
//
// Overflow (decision). When the ring is full, push() drops the NEW frame,
// keeps the older ones and counts the drop in overflow_count(). Dropping the
// oldest instead would need the producer to move tail_, i.e. two writers of
// one index, which an SPSC ring without a lock cannot allow. The counter is
// written by the producer only and read by anyone; it is monotonic (it wraps
// at 2^32, so compare two readings by their difference). A port exposes it
// (rx_overflows()) and the control task is expected to latch a fault when it
// changes: a lost TPDO/EMCY/heartbeat is a gap in the protocol, not a frame
// to be recovered later.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "ftsmc/hal/can.hpp"

namespace ftsmc::hal {

static_assert(std::atomic<uint32_t>::is_always_lock_free,
              "the ring needs lock-free 32-bit atomics (true on Cortex-M3/M4/M7 and x86-64)");

// Points between the consumer's memory operations in pop(). A test passes a
// Hook type whose static `at(RingStep)` runs the producer there, which is
// what an interrupt arriving at that instruction does (docs/fdcan.md,
// "Ring"). The default hook is empty and compiles away.
enum class RingStep : uint8_t {
  kBeforeHeadLoad = 0,   // consumer has loaded its own tail
  kAfterHeadLoad = 1,    // consumer has seen head (acquire), slot not read yet
  kMidCopy = 2,          // half of the slot copied
  kAfterCopy = 3,        // slot copied, tail not yet released
  kAfterTailStore = 4,   // slot released
};
struct NoRingHook {
  static void at(RingStep) {}
};

template <size_t kCapacity, class Hook = NoRingHook>
class SpscRing {
  static_assert(kCapacity >= 2 && (kCapacity & (kCapacity - 1)) == 0,
                "capacity must be a power of two (slot = index & (capacity - 1) across the 2^32 wrap)");
  static_assert(kCapacity <= (size_t{1} << 31), "capacity must fit the 32-bit index difference");

 public:
  static constexpr uint32_t kMask = static_cast<uint32_t>(kCapacity - 1);

  constexpr SpscRing() = default;
  // Starts both indices at `start_index` (tests of the 2^32 wrap).
  constexpr explicit SpscRing(uint32_t start_index) : head_(start_index), tail_(start_index) {}
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  static constexpr size_t capacity() { return kCapacity; }

  // Producer side (the ISR). False when full: the frame is dropped and
  // counted; the frames already queued are kept.
  bool push(const CanFrame& f) {
    const uint32_t h = head_.load(std::memory_order_relaxed);  // own index
    const uint32_t t = tail_.load(std::memory_order_acquire);  // slot freed before reuse
    if (h - t >= kCapacity) {
      overflows_.store(overflows_.load(std::memory_order_relaxed) + 1u, std::memory_order_relaxed);
      return false;
    }
    slots_[h & kMask] = f;
    head_.store(h + 1u, std::memory_order_release);  // publish the slot
    return true;
  }

  // Consumer side (the task). False when empty.
  bool pop(CanFrame& out) {
    const uint32_t t = tail_.load(std::memory_order_relaxed);  // own index
    Hook::at(RingStep::kBeforeHeadLoad);
    const uint32_t h = head_.load(std::memory_order_acquire);
    Hook::at(RingStep::kAfterHeadLoad);
    if (h == t) return false;
    const CanFrame& s = slots_[t & kMask];
    CanFrame f;
    f.id = s.id;
    f.flags = s.flags;
    f.dlc = s.dlc;
    f.data[0] = s.data[0];
    f.data[1] = s.data[1];
    f.data[2] = s.data[2];
    f.data[3] = s.data[3];
    Hook::at(RingStep::kMidCopy);
    f.data[4] = s.data[4];
    f.data[5] = s.data[5];
    f.data[6] = s.data[6];
    f.data[7] = s.data[7];
    Hook::at(RingStep::kAfterCopy);
    tail_.store(t + 1u, std::memory_order_release);  // free the slot
    Hook::at(RingStep::kAfterTailStore);
    out = f;
    return true;
  }

  // Frames queued now (exact for the consumer; a lower bound for anyone
  // else while the producer runs).
  uint32_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  bool empty() const { return size() == 0; }
  // Frames dropped because the ring was full, since construction.
  uint32_t overflow_count() const { return overflows_.load(std::memory_order_relaxed); }

 private:
  CanFrame slots_[kCapacity];
  std::atomic<uint32_t> head_{0};
  std::atomic<uint32_t> tail_{0};
  std::atomic<uint32_t> overflows_{0};
};

// A CanPort whose received frames arrive in an interrupt handler: the ISR
// calls push_from_isr(), the control task's receive() pops the ring. send()
// and bus_state() go to `Tx` (any type with `CanStatus send(const CanFrame&)`
// and `BusState bus_state() const`, e.g. a transmit-only driver).
template <class Tx, size_t kRxDepth>
class IsrCanPort {
 public:
  explicit IsrCanPort(Tx& tx) : tx_(tx) {}

  CanStatus send(const CanFrame& f) { return tx_.send(f); }
  CanStatus receive(CanFrame& f) { return rx_.pop(f) ? CanStatus::kOk : CanStatus::kWouldBlock; }
  BusState bus_state() const { return tx_.bus_state(); }

  // Interrupt handler only (the single producer).
  bool push_from_isr(const CanFrame& f) { return rx_.push(f); }
  // Received frames dropped because the task did not drain the ring in time.
  uint32_t rx_overflows() const { return rx_.overflow_count(); }
  // hal/can.hpp's optional rx_lost(): what the control task watches.
  uint32_t rx_lost() const { return rx_overflows(); }
  uint32_t rx_pending() const { return rx_.size(); }

 private:
  Tx& tx_;
  SpscRing<kRxDepth> rx_;
};

}  // namespace ftsmc::hal
