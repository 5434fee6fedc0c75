// NMT master side of the drives' life: which drives have announced
// themselves since the boot began (boot-up or heartbeat) and the heartbeat
// consumer (CiA 301 7.2.8.3.2.2: a node whose heartbeat stays away longer
// than the consumer time is lost).
#pragma once

#include <cstdint>

#include "ftsmc/hal/clock.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task {

class DriveMonitor {
 public:
  // Forget every drive and restart every consumer timer at now.
  void reset(uint64_t now_us) {
    for (int i = 0; i < kDrives; ++i) {
      seen_[i] = false;
      last_us_[i] = now_us;
    }
  }
  // Restart every consumer timer (entering the cyclic phase).
  void rearm(uint64_t now_us) {
    for (int i = 0; i < kDrives; ++i) last_us_[i] = now_us;
  }

  // A heartbeat or boot-up from drive i; feeds the consumer timer. Returns
  // true the first time drive i is seen since reset(). Only a frame that
  // `announces` counts as "seen": after the controller's NMT reset that is
  // the boot-up alone, since a heartbeat may have been sent before the node
  // heard the reset.
  bool on_heartbeat(int i, uint64_t now_us, bool announces = true) {
    last_us_[i] = now_us;
    if (seen_[i] || !announces) return false;
    seen_[i] = true;
    return true;
  }

  bool all_seen() const {
    for (int i = 0; i < kDrives; ++i) {
      if (!seen_[i]) return false;
    }
    return true;
  }
  // The first drive not seen yet (kDrives when all are).
  int first_unseen() const {
    for (int i = 0; i < kDrives; ++i) {
      if (!seen_[i]) return i;
    }
    return kDrives;
  }

  // The first drive whose heartbeat is older than timeout_us, or -1; its age
  // in milliseconds goes to age_ms.
  int lost(uint64_t now_us, uint64_t timeout_us, uint32_t& age_ms) const {
    for (int i = 0; i < kDrives; ++i) {
      const uint64_t age_us = now_us - last_us_[i];
      if (age_us > timeout_us) {
        age_ms = static_cast<uint32_t>(hal::div_u64_by_small(age_us, 1000u));
        return i;
      }
    }
    return -1;
  }

 private:
  bool seen_[kDrives] = {false, false};
  uint64_t last_us_[kDrives] = {0, 0};
};

}  // namespace ftsmc::task
