// Two simulated CiA 402 joint drives (one node id each) sharing one true
// plant (the coupled two-link arm), behind one CAN port. Host code: double
// allowed. Used by ftsmc-drive-sim (SocketCAN) and by the protocol unit
// tests (in-memory bus).
//
// Synchronous PDO semantics, matching ftsmc-sim's delay-1 convention:
// at SYNC k the drives
//   1. advance the plant over [t_{k-1}, t_k] with the torque applied since
//      SYNC k-1 (lockstep: exactly one control period; real time: the
//      monotonic time since the last SYNC),
//   2. sample position/velocity (drive_io.hpp) and send TPDO1,
//   3. apply the RPDO1 received since SYNC k-1 (controlword, then target
//      torque) for [t_k, t_{k+1}].
// The plant starts (t = 0) at the first SYNC with both drives operation
// enabled; while either drive is not enabled the arm is held by its brakes
// (the plant does not move).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/wire_units.hpp"
#include "object_dictionary.hpp"
#include "two_link_plant.hpp"

namespace ftsmc::drive {

// The defaults of the values the object dictionary serves are the table's
// (object_dictionary.hpp): 0x1006, 0x1016:1, 0x1017, 0x6072.
struct DriveConfig {
  uint8_t node_id[2] = {1, 2};
  // 0x1016:1 = node << 16 | ms: the controller, whose heartbeat the
  // watchdog consumes.
  uint8_t controller_node_id = static_cast<uint8_t>(od::kDefaultConsumerHeartbeat >> 16);
  double rate_hz = 1000.0;            // control period of lockstep mode
  bool lockstep = true;
  uint32_t heartbeat_period_ms = od::kDefaultHeartbeat_ms;
  // 0x1016: controller heartbeat timeout; 0 disables. Armed by the first
  // controller heartbeat.
  uint32_t controller_heartbeat_timeout_ms = od::kDefaultConsumerHeartbeat & 0xFFFFu;
  // Command watchdog: this many SYNCs in a row without an RPDO1 -> quick stop + EMCY.
  uint32_t watchdog_syncs = 10;
  // ... or this long without an RPDO1 while enabled (catches a dead SYNC
  // producer, which the SYNC count cannot); 0 disables.
  uint32_t watchdog_ms = 500;
  // SYNC watchdog (real time only): the power-on value of CiA 301 0x1006,
  // communication cycle period [us] (0 = unknown: off; per node, writable
  // over SDO), and how many periods without a SYNC make the drive
  // quick-stop (EMCY 0x8100, reason 7). A dead controller stops its SYNCs
  // with everything else, so this is what bounds the time its last torque
  // stays applied: 5 periods = 5 ms at 1 kHz, instead of watchdog_ms.
  // The default is sync_period_us_for(rate_hz) at the default rate
  // (ftsmc-drive-sim derives it from --rate-hz with that function unless
  // --sync-period-us is given; DriveConfigDefaults.* checks the two agree).
  uint32_t sync_period_us = od::kDefaultSyncPeriod_us;
  uint32_t sync_timeout_periods = 5;
  // 0x6072: per mille of the rated torque 0x6076 (30000 = 300 N m).
  double torque_limit_Nm = od::kDefaultMaxTorque_permille / 1000.0 *
                           od::kRatedTorque_mNm / 1000.0;
  double position_limit_rad = 6.0;     // |q| beyond -> fault + EMCY
  double velocity_limit_radps = 50.0;  // |dq| beyond -> fault + EMCY
  // NMT reset node / reset communication: the node is silent for this long,
  // then sends its boot-up (real drives take 50-300 ms). 0 = at once.
  uint32_t boot_delay_ms = 0;
  WireUnits wire = kDefaultWireUnits;
  // Lockstep only: integrate the next period ahead of its SYNC
  // (DriveSim::speculate); off = integrate at the SYNC (for benchmarks).
  bool speculate = true;
  plant::TwoLinkPlant::Params plant = plant::TwoLinkPlant::Params::from(kPaperTrueModel);
  plant::TwoLinkPlant::State x0 = plant::TwoLinkPlant::paper_initial_state();
};

// The 0x1006 value for a SYNC producer at rate_hz: the period rounded to
// the microsecond.
inline uint32_t sync_period_us_for(double rate_hz) {
  return static_cast<uint32_t>(std::lround(1e6 / rate_hz));
}

class DriveSim {
 public:
  using Log = std::function<void(const std::string&)>;

  DriveSim(hal::CanPortInterface& port, const DriveConfig& cfg, Log log = {});

  // Power-on: boot-up frames, NMT pre-operational.
  void power_on(uint64_t now_us);
  // Drains the port and runs heartbeats and watchdogs.
  void poll(uint64_t now_us);
  void on_frame(const hal::CanFrame& f, uint64_t now_us);
  void service(uint64_t now_us);

  canopen::DriveState state(int i) const { return d_[i].cia402.state(); }
  canopen::NmtState nmt(int i) const { return d_[i].nmt; }
  uint8_t error_register_of(int i) const { return error_register(i); }
  const plant::TwoLinkPlant& plant() const { return plant_; }
  uint64_t syncs() const { return syncs_; }
  uint64_t steps() const { return steps_; }
  uint32_t emcy_sent() const { return emcy_sent_; }
  // Frames the port refused even after its own queue (see send()).
  uint64_t tx_dropped() const { return tx_dropped_; }
  // Of those, node i's TPDO1s (the fault tests count TPDO1s on the bus).
  uint64_t tpdo1_dropped(int i) const { return tpdo1_dropped_[i]; }
  // Fault injection (inject.hpp): one drive power-cycles (boot-up, NMT
  // pre-operational, torque off); or acts on a local NMT command as if it had
  // come over the bus.
  void inject_reboot(int i, uint64_t now_us);
  void inject_nmt(int i, canopen::NmtCommand c, uint64_t now_us);
  int index_of_node(uint8_t node) const { return index_of(node); }
  // Applied torque over the current period.
  double applied_Nm(int i) const { return d_[i].applied_Nm; }

  // Lockstep: integrates the period that the next SYNC will end, now, from
  // the plant's state and the torques that the last SYNC applied (in
  // lockstep dt is fixed, so both are known as soon as on_sync returns).
  // The caller runs it once the SYNC's frames have left (ftsmc-drive-sim:
  // after port.flush()), so the RK4 overlaps the controller's cycle instead
  // of delaying the next TPDO1. At the next SYNC the result replaces
  // plant().step() only if the inputs that step would get are bit for bit
  // the ones integrated here (state incl. t, both torques, dt); anything
  // that changed them in between (quick stop, fault, reset, an SDO) makes
  // the SYNC integrate as without speculation. step() is a pure function of
  // (params, state, dt, torques), so the trajectory is the same bit for bit
  // (unit test DriveSpeculation.*, HilLockstepRunEqualsFtsmcSimBitForBit).
  // Returns true when it integrated; a no-op in real time, with
  // DriveConfig::speculate off, before the plant has started, while a drive
  // is not enabled, and when it already ran since the last SYNC.
  bool speculate();
  // Speculative periods used at their SYNC / thrown away (inputs changed).
  uint64_t speculation_hits() const { return spec_hits_; }
  uint64_t speculation_misses() const { return spec_misses_; }

 private:
  // One node's state; the object dictionary's members point into it, and
  // its accessors (DriveObjects) reach the rest of the drive pair.
  using Drive = DriveNode;
  friend struct DriveObjects;


  uint8_t error_register(int i) const;
  // Updates one error condition; sends EMCY 0x0000 when the register clears.
  void set_error(int i, bool Drive::*flag, bool on);
  void reset_application(int i);
  void reset_communication(int i);
  void begin_reset(int i, uint64_t now_us);

  void send(const hal::CanFrame& f);
  void log(const std::string& s);
  // Advances the plant by dt with u: the speculative result if its inputs
  // match bit for bit, else plant_.step().
  void step_plant(double dt, const plant::Vec2d& u);
  // The period a lockstep SYNC integrates (on_sync) and speculate() assumes.
  double lockstep_dt_s() const { return 1.0 / cfg_.rate_hz; }
  void on_sync(uint64_t now_us);
  void on_nmt(canopen::NmtCommand c, uint8_t target, uint64_t now_us);
  void on_sdo(int i, const hal::CanFrame& f, uint64_t now_us);
  void apply_controlword(int i, uint16_t cw, uint64_t now_us);
  void emcy(int i, uint16_t code, uint8_t reason);
  uint64_t sync_watchdog_us(int i) const;
  void quick_stop(int i, uint16_t code, uint8_t reason, const char* why);
  void fault(int i, uint16_t code, uint8_t reason, const char* why);
  void boot_up(int i, uint64_t now_us);
  int index_of(uint8_t node) const;

  hal::CanPortInterface& port_;
  DriveConfig cfg_;
  Log log_;
  Drive d_[2];
  plant::TwoLinkPlant plant_;
  bool started_ = false;
  uint64_t last_sync_us_ = 0;
  uint64_t last_ctrl_hb_us_ = 0;
  bool ctrl_hb_seen_ = false;
  uint64_t syncs_ = 0;
  uint64_t steps_ = 0;
  uint64_t tx_dropped_ = 0;
  uint64_t tpdo1_dropped_[2] = {0, 0};
  uint32_t emcy_sent_ = 0;
  // speculate(): may run once after each SYNC; the period it integrated
  // (inputs and result).
  bool spec_due_ = false;
  bool spec_valid_ = false;
  plant::TwoLinkPlant::State spec_from_;
  plant::Vec2d spec_u_{0.0, 0.0};
  double spec_dt_ = 0.0;
  plant::TwoLinkPlant::State spec_to_;
  uint64_t spec_hits_ = 0;
  uint64_t spec_misses_ = 0;
};

}  // namespace ftsmc::drive
