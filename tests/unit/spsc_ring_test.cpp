// SpscRing / IsrCanPort (hal/spsc_ring.hpp): FIFO order, full/empty,
// overflow (newest dropped, counted), the 2^32 index wrap, a producer (the
// ISR) interrupting the consumer between each of its memory operations, and
// a bounded two-thread stress run.
#include "ftsmc/hal/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "ftsmc/hal/loopback_can.hpp"

namespace {

using ftsmc::hal::CanFrame;
using ftsmc::hal::CanStatus;
using ftsmc::hal::RingStep;
using ftsmc::hal::SpscRing;

// A frame that carries its sequence number in the id and in every data byte
// (each byte a different function of it), so that a torn copy (half of one
// frame, half of another) or a stale slot is detected.
CanFrame seq_frame(uint32_t seq) {
  CanFrame f;
  f.id = seq & 0x7FFu;
  f.dlc = 8;
  for (int i = 0; i < 8; ++i) f.data[i] = static_cast<uint8_t>((seq >> (i % 4 * 8)) + 31u * static_cast<uint32_t>(i));
  return f;
}
uint32_t seq_of(const CanFrame& f) {
  return static_cast<uint32_t>(f.data[0]) | (static_cast<uint32_t>(static_cast<uint8_t>(f.data[1] - 31u)) << 8) |
         (static_cast<uint32_t>(static_cast<uint8_t>(f.data[2] - 62u)) << 16) |
         (static_cast<uint32_t>(static_cast<uint8_t>(f.data[3] - 93u)) << 24);
}
bool frame_is_consistent(const CanFrame& f) {
  const CanFrame e = seq_frame(seq_of(f));
  if (f.id != e.id || f.dlc != e.dlc || f.flags != e.flags) return false;
  for (int i = 0; i < 8; ++i)
    if (f.data[i] != e.data[i]) return false;
  return true;
}

TEST(SpscRing, FramesComeOutInTheOrderTheyWentIn) {
  SpscRing<8> r;
  for (uint32_t i = 0; i < 5; ++i) ASSERT_TRUE(r.push(seq_frame(i)));
  EXPECT_EQ(r.size(), 5u);
  CanFrame f;
  for (uint32_t i = 0; i < 5; ++i) {
    ASSERT_TRUE(r.pop(f));
    EXPECT_EQ(seq_of(f), i);
    EXPECT_TRUE(frame_is_consistent(f));
  }
  EXPECT_FALSE(r.pop(f));
}

TEST(SpscRing, HoldsExactlyCapacityFramesAndReportsEmpty) {
  SpscRing<8> r;
  CanFrame f;
  EXPECT_TRUE(r.empty());
  EXPECT_FALSE(r.pop(f));
  for (uint32_t i = 0; i < 8; ++i) ASSERT_TRUE(r.push(seq_frame(i))) << i;
  EXPECT_EQ(r.size(), 8u);
  EXPECT_FALSE(r.push(seq_frame(8)));  // the 9th does not fit
  for (uint32_t i = 0; i < 8; ++i) ASSERT_TRUE(r.pop(f));
  EXPECT_TRUE(r.empty());
  EXPECT_FALSE(r.pop(f));
}

TEST(SpscRing, OverflowKeepsTheOldestFramesAndCountsEachDroppedOne) {
  SpscRing<8> r;
  for (uint32_t i = 0; i < 8; ++i) ASSERT_TRUE(r.push(seq_frame(i)));
  EXPECT_EQ(r.overflow_count(), 0u);
  for (uint32_t i = 100; i < 103; ++i) EXPECT_FALSE(r.push(seq_frame(i)));
  EXPECT_EQ(r.overflow_count(), 3u);
  CanFrame f;
  for (uint32_t i = 0; i < 8; ++i) {
    ASSERT_TRUE(r.pop(f));
    EXPECT_EQ(seq_of(f), i);  // the queued ones, untouched by the dropped ones
  }
  EXPECT_FALSE(r.pop(f));
  // After a drop the ring works again and the counter stays (monotonic).
  ASSERT_TRUE(r.push(seq_frame(200)));
  ASSERT_TRUE(r.pop(f));
  EXPECT_EQ(seq_of(f), 200u);
  EXPECT_EQ(r.overflow_count(), 3u);
}

TEST(SpscRing, IndicesWrapPast2To32WithoutLosingFullOrEmpty) {
  // Start 3 below 2^32: head and tail cross the wrap while the ring is
  // partly full, full and empty.
  SpscRing<8> r(0xFFFFFFFDu);
  CanFrame f;
  uint32_t in = 0, out = 0;
  for (int round = 0; round < 40; ++round) {
    const int n = round % 9;  // 0..8 frames per round: every fill level incl. full
    for (int k = 0; k < n; ++k) ASSERT_TRUE(r.push(seq_frame(in++)));
    EXPECT_EQ(r.size(), static_cast<uint32_t>(n));
    if (n == 8) {
      EXPECT_FALSE(r.push(seq_frame(9999)));  // full across the wrap
    }
    for (int k = 0; k < n; ++k) {
      ASSERT_TRUE(r.pop(f));
      ASSERT_EQ(seq_of(f), out++);
    }
    EXPECT_FALSE(r.pop(f));
  }
  EXPECT_EQ(r.overflow_count(), 1u * 4u);  // rounds 8, 17, 26, 35
  EXPECT_EQ(in, out);
}

// ---- a producer interrupting the consumer at every point ----
// The hook runs `burst` pushes when pop() reaches `fire_at`, once: what a
// CAN interrupt arriving at that instruction does (it runs to completion
// before the task resumes; the task never interrupts the ISR).
constexpr size_t kCap = 4;
struct IsrHook;
using HookedRing = SpscRing<kCap, IsrHook>;
struct IsrHook {
  static inline HookedRing* ring = nullptr;
  static inline int fire_at = -1;
  static inline uint32_t burst = 0;
  static inline uint32_t next_seq = 0;
  static inline uint32_t fired = 0;
  static void at(RingStep s) {
    if (ring == nullptr || static_cast<int>(s) != fire_at) return;
    fire_at = -1;  // once
    ++fired;
    for (uint32_t k = 0; k < burst; ++k) ring->push(seq_frame(next_seq++));
  }
};

TEST(SpscRing, AProducerInterruptingThePopAtEveryStepLosesDuplicatesAndTearsNothing) {
  int cases = 0;
  for (int step = 0; step <= static_cast<int>(RingStep::kAfterTailStore); ++step) {
    for (uint32_t prefill = 0; prefill <= kCap; ++prefill) {
      // Past the emptiness check the pop needs a frame to reach the point.
      if (prefill == 0 && step >= static_cast<int>(RingStep::kMidCopy)) continue;
      for (uint32_t burst = 1; burst <= kCap + 1; ++burst) {
        HookedRing r(0xFFFFFFFEu);  // and across the index wrap
        IsrHook::ring = nullptr;
        IsrHook::next_seq = 0;
        IsrHook::fired = 0;
        for (uint32_t k = 0; k < prefill; ++k) ASSERT_TRUE(r.push(seq_frame(IsrHook::next_seq++)));
        IsrHook::ring = &r;
        IsrHook::fire_at = step;
        IsrHook::burst = burst;
        // Occupied slots while the interrupt runs: the frame being popped
        // holds its slot until tail is released (kAfterTailStore).
        const auto st = static_cast<RingStep>(step);
        const uint32_t held = (prefill > 0 && st == RingStep::kAfterTailStore) ? prefill - 1 : prefill;
        const uint32_t room = static_cast<uint32_t>(kCap) - held;
        const uint32_t expect_dropped = burst > room ? burst - room : 0;

        std::vector<uint32_t> got;
        CanFrame f;
        for (int guard = 0; guard < 64; ++guard) {
          const bool ok = r.pop(f);
          if (ok) {
            ASSERT_TRUE(frame_is_consistent(f)) << "torn frame, step " << step << " prefill " << prefill;
            got.push_back(seq_of(f));
          } else if (IsrHook::fired > 0) {
            if (r.empty()) break;
          }
        }
        IsrHook::ring = nullptr;
        ASSERT_EQ(IsrHook::fired, 1u) << "hook point " << step << " not reached";
        const uint32_t produced = prefill + burst;
        EXPECT_EQ(r.overflow_count(), expect_dropped) << "step " << step << " prefill " << prefill << " burst " << burst;
        // No loss beyond the counted drops, no duplicate, order kept: the
        // accepted frames are exactly 0 .. produced - dropped - 1 (drops
        // are the newest, at the end of the burst).
        ASSERT_EQ(got.size() + r.overflow_count(), produced);
        for (size_t k = 0; k < got.size(); ++k) ASSERT_EQ(got[k], k) << "step " << step;
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, (5 * 5 - 3) * 5);  // steps x prefill (minus unreachable) x bursts
}

TEST(SpscRing, TwoThreadsStressedShareFramesWithoutLossDuplicateOrTear) {
  // Bounded: 200 000 frames (a few tens of ms). Drops happen when the
  // consumer falls behind; they must be counted, not lost silently.
  constexpr uint32_t kFrames = 200000;
  SpscRing<64> r;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (uint32_t i = 0; i < kFrames; ++i) r.push(seq_frame(i));
    done.store(true, std::memory_order_release);
  });
  uint32_t received = 0, last = 0, bad = 0, non_increasing = 0;
  bool first = true;
  CanFrame f;
  for (;;) {
    if (r.pop(f)) {
      if (!frame_is_consistent(f)) ++bad;
      const uint32_t s = seq_of(f);
      if (!first && s <= last) ++non_increasing;
      last = s;
      first = false;
      ++received;
    } else if (done.load(std::memory_order_acquire) && r.empty()) {
      break;
    }
  }
  producer.join();
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(non_increasing, 0u);
  EXPECT_EQ(received + r.overflow_count(), kFrames);
}

// ---- IsrCanPort ----
struct TxOnly {
  ftsmc::hal::LoopbackBus<2> bus;
  CanStatus send(const CanFrame& f) { return bus.port(0).send(f); }
  ftsmc::hal::BusState bus_state() const { return ftsmc::hal::BusState::kErrorPassive; }
};
static_assert(ftsmc::hal::is_can_port_v<ftsmc::hal::IsrCanPort<TxOnly, 8>>);

TEST(IsrCanPort, ReceivePopsWhatTheIsrPushedAndSendGoesToTheTransmitter) {
  TxOnly tx;
  ftsmc::hal::IsrCanPort<TxOnly, 4> port(tx);
  CanFrame f;
  EXPECT_EQ(port.receive(f), CanStatus::kWouldBlock);
  for (uint32_t i = 0; i < 5; ++i) port.push_from_isr(seq_frame(i));  // one too many
  EXPECT_EQ(port.rx_overflows(), 1u);
  for (uint32_t i = 0; i < 4; ++i) {
    ASSERT_EQ(port.receive(f), CanStatus::kOk);
    EXPECT_EQ(seq_of(f), i);
  }
  EXPECT_EQ(port.receive(f), CanStatus::kWouldBlock);
  EXPECT_EQ(port.send(seq_frame(7)), CanStatus::kOk);
  ASSERT_EQ(tx.bus.port(1).receive(f), CanStatus::kOk);
  EXPECT_EQ(seq_of(f), 7u);
  EXPECT_EQ(port.bus_state(), ftsmc::hal::BusState::kErrorPassive);
}

}  // namespace
