// Monotonic time and a periodic tick.
//
// A Clock is any type with `uint64_t now_us() const`: microseconds since an
// arbitrary origin, never going backwards. 64 bits of microseconds wrap after
// 584 000 years; a 32-bit millisecond counter would wrap after 49.7 days,
// shorter than a machine's uptime.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

namespace ftsmc::hal {

// n / d for a divisor below 2^20 (periods and unit conversions: at most
// 1 000 000 us), with 32-bit divides only. A plain 64-bit `/` compiles to
// __aeabi_uldivmod on Cortex-M, a software loop of ~100+ cycles; this is six
// hardware UDIVs. Long division in 12-bit digits: the running remainder is
// below d < 2^20, so (remainder << 12 | digit) stays below 2^32.
constexpr uint64_t div_u64_by_small(uint64_t n, uint32_t d) {
  if (d == 0 || d >= (1u << 20)) return 0;  // outside the contract: defined, not UB
  uint64_t q = 0;
  uint32_t r = 0;
  for (int shift = 60; shift >= 0; shift -= 12) {
    const uint32_t cur = (r << 12) | static_cast<uint32_t>((n >> shift) & 0xFFFu);
    q = (q << 12) | (cur / d);
    r = cur % d;
  }
  return q;
}

template <class C, class = void>
struct is_clock : std::false_type {};
template <class C>
struct is_clock<C, std::void_t<decltype(std::declval<const C&>().now_us())>>
    : std::is_same<decltype(std::declval<const C&>().now_us()), uint64_t> {};
template <class C>
inline constexpr bool is_clock_v = is_clock<C>::value;

// A manually advanced clock for tests and for deterministic replays.
class ManualClock {
 public:
  uint64_t now_us() const { return now_us_; }
  void advance_us(uint64_t d_us) { now_us_ += d_us; }
  void set_us(uint64_t t_us) { now_us_ = t_us > now_us_ ? t_us : now_us_; }

 private:
  uint64_t now_us_ = 0;
};

// Fixed-period tick on absolute deadlines: deadline_k = start + k * period,
// so jitter does not accumulate. When the caller is late by more than one
// period the missed ticks are counted and skipped (catching up with a burst
// of cycles would put a burst of frames on the bus).
class PeriodicTick {
 public:
  constexpr PeriodicTick() = default;
  // period_us in [1, 2^20 - 1] (1 Hz .. 10 kHz is 100 .. 1 000 000);
  // outside, it is clamped.
  constexpr PeriodicTick(uint64_t start_us, uint64_t period_us)
      : next_us_(start_us),
        period_us_(period_us == 0 ? 1 : (period_us >= (1u << 20) ? (1u << 20) - 1u : period_us)) {}

  // True once per period when now has reached the current deadline.
  bool due(uint64_t now_us) {
    if (now_us < next_us_) return false;
    // On time (the usual case) needs no divide at all.
    const uint64_t behind_us = now_us - next_us_;
    const uint64_t late =
        behind_us < period_us_ ? 0 : div_u64_by_small(behind_us, static_cast<uint32_t>(period_us_));
    missed_ += late;
    count_ += late + 1;
    next_us_ += (late + 1) * period_us_;
    return true;
  }
  uint64_t next_deadline_us() const { return next_us_; }
  uint64_t period_us() const { return period_us_; }
  uint64_t missed() const { return missed_; }
  // Deadlines passed so far (due ones plus skipped ones): the index of the
  // tick just reported by due() is count() - 1.
  uint64_t count() const { return count_; }

 private:
  uint64_t next_us_ = 0;
  uint64_t period_us_ = 1000;
  uint64_t missed_ = 0;
  uint64_t count_ = 0;
};

}  // namespace ftsmc::hal
