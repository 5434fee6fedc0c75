// Bookkeeping of one SYNC cycle: which drives' TPDO1 (feedback) and, when
// required, TPDO2 (statusword) have arrived for the open cycle, and how many
// consecutive cycles each drive has missed.
//
// Pairing: SYNC carries no counter and TPDO1 no timestamp, so a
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
// A duplicate TPDO2 in an open cycle is ignored (the statusword only gates
// the cycle; a period-old one is as good).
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

  // With the statusword required, a cycle is complete only when every drive
  // has sent both TPDO1 and TPDO2 for it (the control task requires it; the
  // default keeps the unit usable for feedback-only exchanges).
  void reset(bool require_status = false) {
    open_ = false;
    require_status_ = require_status;
    for (int i = 0; i < kDrives; ++i) {
      have_[i] = false;
      have_sw_[i] = false;
      missed_[i] = 0;
    }
  }

  // A SYNC went out at now_us: a new cycle is open.
  void open(uint64_t now_us) {
    for (int i = 0; i < kDrives; ++i) have_[i] = have_sw_[i] = false;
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
    return progress(i);
  }
  Accept on_status(int i, uint16_t statusword) {
    if (!open_ || !require_status_ || have_sw_[i]) return Accept::kIgnored;
    sw_[i] = statusword;
    have_sw_[i] = true;
    return progress(i);
  }

  // The cycle ends without having completed (a new SYNC is due, or the
  // lockstep wait ran out): each drive that has not answered misses one
  // more cycle in a row. Returns the first drive whose count reached
  // `limit`, or -1.
  int count_misses(uint32_t limit) {
    for (int i = 0; i < kDrives; ++i) {
      if (!answered(i) && ++missed_[i] >= limit) return i;
    }
    return -1;
  }

  bool is_open() const { return open_; }
  bool have(int i) const { return have_[i]; }
  // Drive i has sent everything the open cycle needs from it.
  bool answered(int i) const { return have_[i] && (have_sw_[i] || !require_status_); }
  uint16_t statusword(int i) const { return sw_[i]; }
  uint32_t missed(int i) const { return missed_[i]; }
  const canopen::FeedbackPdo& feedback(int i) const { return fb_[i]; }
  uint64_t sync_us() const { return sync_us_; }

 private:
  Accept progress(int i) {
    if (!answered(i)) return Accept::kStored;
    missed_[i] = 0;
    for (int j = 0; j < kDrives; ++j) {
      if (!answered(j)) return Accept::kStored;
    }
    return Accept::kComplete;
  }

  bool open_ = false;
  bool require_status_ = false;
  bool have_[kDrives] = {false, false};
  bool have_sw_[kDrives] = {false, false};
  uint16_t sw_[kDrives] = {0, 0};
  uint32_t missed_[kDrives] = {0, 0};
  canopen::FeedbackPdo fb_[kDrives];
  uint64_t sync_us_ = 0;
};

}  // namespace ftsmc::task
