// Bookkeeping of one SYNC cycle: which drives' TPDO1 has arrived for the
// open cycle, and how many consecutive cycles each drive has missed.
// Late or duplicate feedback belongs to no open cycle and is ignored.
#pragma once

#include <cstdint>

#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task {

class CyclicExchange {
 public:
  // Numbered, never renumbered.
  enum class Accept : uint8_t {
    kIgnored = 0,    // no open cycle, or this drive already answered it
    kStored = 1,     // stored; waiting for the other drive
    kComplete = 2,   // both drives have answered: the cycle can run
  };

  void reset() {
    open_ = false;
    for (int i = 0; i < kDrives; ++i) {
      have_[i] = false;
      missed_[i] = 0;
    }
  }

  // A SYNC went out at now_us: a new cycle is open.
  void open(uint64_t now_us) {
    for (int i = 0; i < kDrives; ++i) have_[i] = false;
    open_ = true;
    sync_us_ = now_us;
  }
  void close() { open_ = false; }

  Accept on_feedback(int i, const canopen::FeedbackPdo& p) {
    if (!open_ || have_[i]) return Accept::kIgnored;
    fb_[i] = p;
    have_[i] = true;
    missed_[i] = 0;
    for (int j = 0; j < kDrives; ++j) {
      if (!have_[j]) return Accept::kStored;
    }
    return Accept::kComplete;
  }

  // A period tick found the cycle still open: each drive that has not
  // answered misses one more cycle. Returns the first drive whose count
  // reached `limit`, or -1.
  int count_misses(uint32_t limit) {
    for (int i = 0; i < kDrives; ++i) {
      if (!have_[i] && ++missed_[i] >= limit) return i;
    }
    return -1;
  }

  bool is_open() const { return open_; }
  bool have(int i) const { return have_[i]; }
  // The first drive that has not answered the open cycle (kDrives if none).
  int first_missing() const {
    for (int i = 0; i < kDrives; ++i) {
      if (!have_[i]) return i;
    }
    return kDrives;
  }
  uint32_t missed(int i) const { return missed_[i]; }
  const canopen::FeedbackPdo& feedback(int i) const { return fb_[i]; }
  uint64_t sync_us() const { return sync_us_; }

 private:
  bool open_ = false;
  bool have_[kDrives] = {false, false};
  uint32_t missed_[kDrives] = {0, 0};
  canopen::FeedbackPdo fb_[kDrives];
  uint64_t sync_us_ = 0;
};

}  // namespace ftsmc::task
