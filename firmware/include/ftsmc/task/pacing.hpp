// When the control task sends SYNC, and which cycle a SYNC opens.
//
// The pacing is chosen once, when the task starts running
// (ControlConfig::lockstep; an image may build in the periodic one only,
// PeriodicPacing), and the task asks it the same three questions in
// either mode:
//                          periodic (real time)        lockstep
//   SYNC when running      on the first tick           at once
//   begins?
//   SYNC right after a     no: on the next tick        yes
//   completed cycle?
//   SYNC due now?          a tick of the period grid   the open cycle waited
//                          came                        longer than the feedback
//                                                      timeout (it is missed)
// and how many periods the SYNC that is due advances the law time: the
// ticks passed since the previous SYNC (skipped ticks included, so that a
// slow host does not slow the reference down), or one.
//
// CycleCount is the cycle bookkeeping of a run, the same for both: which
// cycle is the current one (law time k * dt_s), how many completed, which
// cycle a SYNC opens and the one "stop after N cycles" rule.
#pragma once

#include <cstdint>

#include "ftsmc/hal/clock.hpp"

namespace ftsmc::task {

struct CycleCount {
  uint32_t k = 0;     // the current cycle: law time k * dt_s, FaultReport::cycle
  uint32_t done = 0;  // cycles completed in this run

  // The cycle that a SYNC advancing `periods` opens. Law time starts
  // (t = 0, the law armed) at the first cycle that completes: until then
  // every SYNC opens cycle 0, however many were missed or came late.
  uint64_t next(bool armed, uint64_t periods) const { return armed ? uint64_t{k} + periods : 0u; }
  // A run of `cycles` cycles (ControlConfig::cycles; 0 = until stop()) ends
  // before cycle `index` would begin. Index: uint32_t for the cycle after k
  // (k < cycles <= 2^24 while limited), uint64_t after a SYNC that may
  // advance any number of periods.
  template <class Index>
  static bool ends_before(Index index, uint32_t cycles) {
    return cycles != 0 && index >= cycles;
  }
};

// Which modes a task's pacing can run: chosen at start from
// ControlConfig::lockstep (the host's controller, the tests), or periodic
// only (an image that never runs lockstep carries no lockstep code; a
// configuration asking for lockstep is refused at start).
enum class PacingModes : uint8_t {
  kChosenAtStart = 0,
  kPeriodicOnly = 1,
};

template <PacingModes kModes>
class BasicPacing {
 public:
  // Numbered, never renumbered.
  enum class Mode : uint8_t {
    kPeriodic = 0,  // SYNC on the period tick (real time)
    kLockstep = 1,  // SYNC k+1 as soon as cycle k is done (deterministic)
  };
  static constexpr bool can_run(Mode m) { return kModes == PacingModes::kChosenAtStart || m == Mode::kPeriodic; }

  // Running begins at now_us, in a mode that can_run().
  void start(Mode mode, uint64_t now_us, uint64_t period_us) {
    mode_ = mode;
    tick_ = hal::PeriodicTick(now_us, period_us);
    last_count_ = 0;
  }

  // The first SYNC goes out when running begins, and the next one as soon
  // as a cycle completes.
  bool syncs_on_completion() const { return lockstep(); }

  // Whether a SYNC is due at now_us: 0 if not, else the periods of law
  // time it advances (>= 1). The cycle the previous SYNC opened (if still
  // open, since sync_us) ends first. feedback_timeout_us: lockstep's wait
  // (ControlConfig::lockstep_feedback_timeout_ms).
  uint64_t due(uint64_t now_us, bool cycle_open, uint64_t sync_us, uint64_t feedback_timeout_us) {
    if (lockstep()) {
      // The drives advanced their plant at this SYNC whether or not we
      // heard from them: the next SYNC is the next cycle.
      return cycle_open && now_us - sync_us > feedback_timeout_us ? 1u : 0u;
    }
    // SYNC goes out on every tick, also when the previous cycle is still
    // open: a lost TPDO1 can only be made up by the next SYNC.
    if (!tick_.due(now_us)) return 0;
    const uint64_t periods = tick_.count() - last_count_;
    last_count_ = tick_.count();
    return periods;
  }

  // The latest time the task must be polled for the next SYNC, if sooner
  // than `otherwise`.
  uint64_t deadline_us(uint64_t otherwise) const {
    if (lockstep() || tick_.next_deadline_us() >= otherwise) return otherwise;
    return tick_.next_deadline_us();
  }
  // Ticks that passed without a SYNC (periodic; 0 in lockstep).
  uint64_t missed() const { return tick_.missed(); }
  uint64_t period_us() const { return tick_.period_us(); }

 private:
  bool lockstep() const { return kModes == PacingModes::kChosenAtStart && mode_ == Mode::kLockstep; }

  Mode mode_ = Mode::kPeriodic;
  hal::PeriodicTick tick_;
  uint64_t last_count_ = 0;  // tick_.count() at the previous SYNC
};

using Pacing = BasicPacing<PacingModes::kChosenAtStart>;
using PeriodicPacing = BasicPacing<PacingModes::kPeriodicOnly>;

}  // namespace ftsmc::task
