// Bookkeeping of one SYNC cycle: which drives' TPDO1 has arrived for the
// open cycle, and how many consecutive cycles each drive has missed.
//
// Pairing (issue 7): SYNC carries no counter and TPDO1 no timestamp, so a
// TPDO1 that comes after the next SYNC cannot be told from that SYNC's own.
// The rules: a new SYNC discards whatever the previous cycle had (a cycle
// that did not complete is a miss for each drive that had not answered);
// while a cycle is open, a second TPDO1 of the same drive replaces the first
// (a late frame of the previous cycle is followed by the on-time one: the
// drive answers SYNCs in order on one bus); once the cycle has completed,
// further frames are ignored. What remains: if the other drive completes
// the cycle between a late frame and the on-time one, that cycle runs on
// feedback one period old (one extra sample of delay, once; the jump check
// still bounds it).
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
    kReplaced = 3,   // a second TPDO1 of this drive in the open cycle replaced the first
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
    if (!open_) return Accept::kIgnored;
    if (have_[i]) {
      fb_[i] = p;
      return Accept::kReplaced;
    }
    fb_[i] = p;
    have_[i] = true;
    missed_[i] = 0;
    for (int j = 0; j < kDrives; ++j) {
      if (!have_[j]) return Accept::kStored;
    }
    return Accept::kComplete;
  }

  // The cycle ends without having completed (a new SYNC is due, or the
  // lockstep wait ran out): each drive that has not answered misses one
  // more cycle in a row. Returns the first drive whose count reached
  // `limit`, or -1.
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
