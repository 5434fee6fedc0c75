// Seeded, reproducible fault injection on the drive simulator's TX path.
//
// InjectingPort wraps the port that DriveSim talks through: frames the drives
// send pass through it and may be dropped, held back, duplicated or
// corrupted; it can also add frames (EMCY) and trigger drive-side events
// (reboot, NMT pre-operational, process exit). Nothing of the drive's own
// logic changes: the faults are what a controller would see on a real bus.
//
// A fault is "NODE:CYCLE:KIND[:ARG]" (ftsmc-drive-sim --inject, repeatable).
// CYCLE is the index of the node's TPDO1 (0 = the first TPDO1 the node sends,
// i.e. the first cyclic SYNC): the fault acts on that TPDO1 or right when it
// is sent. Kinds (docs/hil.md, "Fault injection"):
//   drop[:N]       TPDO1 CYCLE .. CYCLE+N-1 are not sent (N = 1)
//   delay:D        TPDO1 CYCLE is held and sent just before TPDO1 CYCLE+D
//   dup            TPDO1 CYCLE is sent twice
//   dlc:L          TPDO1 CYCLE with DLC L (0..7) instead of 8
//   garbage        TPDO1 CYCLE with 8 pseudo-random bytes (--seed)
//   jump:COUNTS    TPDO1 CYCLE with COUNTS added to the position
//   cobid:NODE     TPDO1 CYCLE sent on the TPDO1 COB-ID of NODE
//   hbstop         no heartbeat of the node from CYCLE on
//   emcy:CODE      an EMCY with error code CODE after TPDO1 CYCLE
//   reboot         the drive reboots after TPDO1 CYCLE (boot-up, pre-op, torque off)
//   preop          the drive enters NMT pre-operational by itself after TPDO1 CYCLE
//   sdo-silent     the node answers no SDO (CYCLE must be 0: from power-on)
//   exit           the whole drive process exits after TPDO1 CYCLE (a crash)
#pragma once

#include <cerrno>
#include <cstdint>
#include <string>
#include <vector>

#include "drive_core.hpp"
#include "ftsmc/hal/can.hpp"

namespace ftsmc::drive {

// Numbered: logged; never renumber.
enum class FaultKind : uint8_t {
  kDrop = 0,
  kDelay = 1,
  kDuplicate = 2,
  kWrongDlc = 3,
  kGarbage = 4,
  kPositionJump = 5,
  kForeignCobId = 6,
  kHeartbeatStop = 7,
  kEmcy = 8,
  kReboot = 9,
  kPreOperational = 10,
  kSdoSilent = 11,
  kExit = 12,
};
const char* to_string(FaultKind k);

struct FaultSpec {
  uint8_t node = 1;
  uint32_t cycle = 0;
  FaultKind kind = FaultKind::kDrop;
  int64_t arg = 0;
};

// Parses "NODE:CYCLE:KIND[:ARG]"; false with a one-line reason in `err`.
bool parse_fault(const std::string& text, FaultSpec& out, std::string& err);

class InjectingPort final : public hal::CanPortInterface {
 public:
  InjectingPort(hal::CanPortInterface& inner, std::vector<FaultSpec> faults, uint32_t seed,
                DriveSim::Log log = {});
  // The drives whose events (reboot, pre-op) the faults trigger.
  void attach(DriveSim* sim) { sim_ = sim; }

  hal::CanStatus send(const hal::CanFrame& f) override;
  hal::CanStatus receive(hal::CanFrame& f) override { return inner_.receive(f); }
  hal::BusState bus_state() const override { return inner_.bus_state(); }

  // Runs the deferred drive events (call after DriveSim::poll).
  void service(uint64_t now_us);
  bool exit_requested() const { return exit_; }
  uint32_t injected() const { return injected_; }

 private:
  hal::CanStatus on_tpdo(const hal::CanFrame& f, uint8_t node);
  uint32_t next_random();
  void note(const FaultSpec& s, const char* what);

  hal::CanPortInterface& inner_;
  std::vector<FaultSpec> faults_;
  uint32_t rng_;
  DriveSim::Log log_;
  DriveSim* sim_ = nullptr;
  // Per node id (1..127).
  uint32_t tpdo_count_[128] = {};
  bool hb_stopped_[128] = {};
  bool sdo_silent_[128] = {};
  struct Held {
    uint8_t node = 0;
    uint32_t release_at = 0;
    hal::CanFrame frame;
  };
  std::vector<Held> held_;  // one per delay fault
  struct Pending {
    FaultKind kind;
    uint8_t node;
    int64_t arg;
  };
  std::vector<Pending> pending_;
  bool exit_ = false;
  uint32_t injected_ = 0;
};

}  // namespace ftsmc::drive
