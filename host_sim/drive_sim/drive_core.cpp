#include "drive_core.hpp"

#include <cmath>
#include <cstdio>

#include "drive_io.hpp"
#include "object_dictionary.hpp"

namespace ftsmc::drive {

using namespace ftsmc::canopen;

namespace {
// EMCY manufacturer byte 1: why (docs/hil.md).
constexpr uint8_t kReasonRpdoSyncs = 1;
constexpr uint8_t kReasonRpdoTime = 2;
constexpr uint8_t kReasonHeartbeat = 3;
constexpr uint8_t kReasonPosition = 4;
constexpr uint8_t kReasonVelocity = 5;
constexpr uint8_t kReasonNmt = 6;
constexpr uint8_t kReasonSyncLost = 7;
constexpr uint8_t kReasonSyncLength = 8;
constexpr uint8_t kReasonErrorReset = 0;

}  // namespace

DriveSim::DriveSim(hal::CanPortInterface& port, const DriveConfig& cfg, Log log)
    : port_(port), cfg_(cfg), log_(std::move(log)), plant_(cfg.plant, cfg.x0) {
  for (int i = 0; i < 2; ++i) {
    d_[i].node = cfg_.node_id[i];
    reset_application(i);
    reset_communication(i);
  }
}

int DriveSim::index_of(uint8_t node) const {
  for (int i = 0; i < 2; ++i)
    if (d_[i].node == node) return i;
  return -1;
}

void DriveSim::send(const hal::CanFrame& f) {
  // The port queues what the kernel pushes back (SocketCanPort::kTxQueue,
  // retried at every flush); kWouldBlock means that queue is full too. A
  // frame dropped here is a drive that failed to send: counted and logged,
  // never silent (it once was, after 100 retries, on the SJA1000's queue).
  hal::CanStatus s = hal::CanStatus::kWouldBlock;
  for (int n = 0; n < 100 && s == hal::CanStatus::kWouldBlock; ++n) s = port_.send(f);
  if (s == hal::CanStatus::kOk) return;
  const int i = index_of(canopen::node_of(f.id));
  if (canopen::function_code(f.id) == kCobTpdo1 && i >= 0) ++tpdo1_dropped_[i];
  if (tx_dropped_++ < 10) {
    char b[96];
    std::snprintf(b, sizeof b, "TX: frame 0x%03X dropped (port status %u; %llu dropped so far)",
                  static_cast<unsigned>(f.id), static_cast<unsigned>(s),
                  static_cast<unsigned long long>(tx_dropped_));
    log(b);
  }
}

void DriveSim::log(const std::string& s) {
  if (log_) log_(s);
}

uint8_t DriveSim::error_register(int i) const {
  const Drive& d = d_[i];
  uint8_t r = 0;
  if (d.comm_error || d.sync_length_error) r |= 0x10;  // bit 4: communication error
  if (d.fault_reported) r |= 0x01;
  if (r != 0) r |= 0x01;  // bit 0: generic error, set whenever any error is (CiA 301 7.5.2.2)
  return r;
}

void DriveSim::set_error(int i, bool Drive::*flag, bool on) {
  Drive& d = d_[i];
  const uint8_t before = error_register(i);
  d.*flag = on;
  if (before != 0 && error_register(i) == 0 && d.nmt != NmtState::kStopped && !d.resetting) {
    emcy(i, kEmcyNoError, kReasonErrorReset);  // CiA 301 7.2.7.1: error reset
    char b[96];
    std::snprintf(b, sizeof b, "node %u: errors cleared (EMCY 0x0000)", d.node);
    log(b);
  }
}

void DriveSim::boot_up(int i, uint64_t now_us) {
  Drive& d = d_[i];
  d.resetting = false;
  d.nmt = NmtState::kPreOperational;
  d.next_heartbeat_us = now_us + uint64_t{d.heartbeat_ms} * 1000u;
  send(encode_heartbeat(d.node, NmtState::kBootUp));
}

void DriveSim::power_on(uint64_t now_us) {
  for (int i = 0; i < 2; ++i) {
    reset_application(i);
    reset_communication(i);
    boot_up(i, now_us);
  }
  log("power on: nodes " + std::to_string(d_[0].node) + " and " + std::to_string(d_[1].node) +
      " boot-up sent");
}

// NMT reset node: the application part of one drive (0x2000..0x9FFF and its
// CiA 402 state). The shared plant is reset only when both drives are
// (broadcast reset node): a real joint keeps its position through a drive reset.
void DriveSim::reset_application(int i) {
  Drive& d = d_[i];
  d.cia402.reset();
  d.cia402.power_up();
  d.mode = 0;
  d.rpdo_pending = false;
  d.applied_Nm = 0.0;
  d.target_raw = 0;
  d.last_cw = 0;
  d.comm_error = false;
  d.sync_length_error = false;
  d.fault_reported = false;
  const double rated_Nm = od::kRatedTorque_mNm / 1000.0;  // 0x6076
  const double pm = cfg_.torque_limit_Nm / rated_Nm * 1000.0;
  d.max_torque_permille = static_cast<uint16_t>(pm > 65535.0 ? 65535.0 : (pm < 0.0 ? 0.0 : pm));
}

// NMT reset communication: the communication parameters (0x1000..0x1FFF).
void DriveSim::reset_communication(int i) {
  Drive& d = d_[i];
  d.rpdo_pending = false;
  d.heartbeat_ms = static_cast<uint16_t>(cfg_.heartbeat_period_ms);
  d.sync_overflow = 0;
  d.sync_period_us = cfg_.sync_period_us;
  d.syncs_without_rpdo = 0;
}

void DriveSim::begin_reset(int i, uint64_t now_us) {
  Drive& d = d_[i];
  if (cfg_.boot_delay_ms == 0) {
    boot_up(i, now_us);
    return;
  }
  d.resetting = true;
  d.nmt = NmtState::kBootUp;  // initialising: silent, ignores every frame
  d.boot_at_us = now_us + uint64_t{cfg_.boot_delay_ms} * 1000u;
}

uint64_t DriveSim::sync_watchdog_us(int i) const {
  // Only a real-time drive knows when the next SYNC is due; in lockstep SYNC
  // comes as fast as the controller computes, with no period. The period is
  // the node's 0x1006 (0 = not used).
  const uint32_t period = d_[i].sync_period_us;
  if (cfg_.lockstep || period == 0 || cfg_.sync_timeout_periods == 0) return 0;
  return uint64_t{period} * cfg_.sync_timeout_periods;
}

void DriveSim::inject_reboot(int i, uint64_t now_us) {
  // One drive power-cycles: its 402 machine restarts (torque off), it
  // forgets mode, target and communication parameters (a power-on of one
  // node), and it announces itself with a boot-up frame. The plant (the
  // joint) keeps its state.
  log("node " + std::to_string(d_[i].node) + ": injected reboot");
  reset_application(i);
  reset_communication(i);
  boot_up(i, now_us);
}

void DriveSim::inject_nmt(int i, NmtCommand c, uint64_t now_us) {
  log("node " + std::to_string(d_[i].node) + ": injected local NMT command");
  on_nmt(c, d_[i].node, now_us);
}

void DriveSim::emcy(int i, uint16_t code, uint8_t reason) {
  Emcy e;
  e.error_code = code;
  e.error_register = error_register(i);
  e.manufacturer[0] = d_[i].node;
  e.manufacturer[1] = reason;
  send(encode_emcy(d_[i].node, e));
  ++emcy_sent_;
}

void DriveSim::quick_stop(int i, uint16_t code, uint8_t reason, const char* why) {
  Drive& d = d_[i];
  if (d.cia402.state() != DriveState::kOperationEnabled) return;
  d.cia402.on_controlword(kCwQuickStop);
  d.applied_Nm = 0.0;
  d.comm_error = true;
  emcy(i, code, reason);
  char b[160];
  std::snprintf(b, sizeof b, "node %u: quick stop: %s (EMCY 0x%04X)", d.node, why, code);
  log(b);
}

void DriveSim::fault(int i, uint16_t code, uint8_t reason, const char* why) {
  Drive& d = d_[i];
  if (d.fault_reported) return;
  d.fault_reported = true;
  d.cia402.set_fault();
  d.applied_Nm = 0.0;
  emcy(i, code, reason);
  char b[160];
  std::snprintf(b, sizeof b, "node %u: fault: %s (EMCY 0x%04X)", d.node, why, code);
  log(b);
}

void DriveSim::poll(uint64_t now_us) {
  hal::CanFrame f;
  for (int n = 0; n < 256; ++n) {
    if (port_.receive(f) != hal::CanStatus::kOk) break;
    on_frame(f, now_us);
  }
  service(now_us);
}

void DriveSim::on_frame(const hal::CanFrame& f, uint64_t now_us) {
  if (f.error() || f.flags != 0) return;
  if (f.id == kCobNmt) {
    NmtCommand c{};
    uint8_t target = 0;
    if (decode_nmt(f, c, target) == DecodeStatus::kOk) on_nmt(c, target, now_us);
    return;
  }
  if (f.id == kCobSync) {
    uint8_t counter = 0;
    const DecodeStatus ds = decode_sync_any(f, counter);
    // CiA 301 7.5.2.22 (0x1019): a SYNC whose length does not match the
    // configured counter overflow value is an error (EMCY 0x8240) and is
    // not acted on; the error clears at the next SYNC of the right length.
    bool any_ok = false;
    for (int i = 0; i < 2; ++i) {
      Drive& d = d_[i];
      if (d.resetting || d.nmt == NmtState::kBootUp) continue;
      const bool want_counter = d.sync_overflow != 0;
      const bool ok = ds == DecodeStatus::kOk && (counter != 0) == want_counter &&
                      counter <= d.sync_overflow;
      if (!ok) {
        if (!d.sync_length_error) {
          d.sync_length_error = true;
          if (d.nmt != NmtState::kStopped) emcy(i, kEmcySyncLength, kReasonSyncLength);
          char b[128];
          std::snprintf(b, sizeof b, "node %u: SYNC with %u bytes while 0x1019 = %u (EMCY 0x8240)",
                        d.node, f.dlc, d.sync_overflow);
          log(b);
        }
      } else {
        set_error(i, &Drive::sync_length_error, false);
        any_ok = true;
      }
    }
    if (any_ok) on_sync(now_us);
    return;
  }
  if (f.id == cob_id(kCobHeartbeat, cfg_.controller_node_id)) {
    uint8_t node = 0;
    NmtState st{};
    if (decode_heartbeat(f, node, st) == DecodeStatus::kOk) {
      if (!ctrl_hb_seen_) log("controller heartbeat seen");
      ctrl_hb_seen_ = true;
      last_ctrl_hb_us_ = now_us;
    }
    return;
  }
  const int i = index_of(canopen::node_of(f.id));
  if (i < 0) return;
  if (d_[i].resetting) return;  // a node in reset hears nothing
  const uint32_t fc = canopen::function_code(f.id);
  if (fc == kCobSdoRx) {
    on_sdo(i, f, now_us);
  } else if (fc == kCobRpdo1) {
    if (d_[i].nmt != NmtState::kOperational) return;  // PDOs only when operational
    CommandPdo p;
    if (decode_rpdo1(f, d_[i].node, p) != DecodeStatus::kOk) return;  // malformed: ignored
    d_[i].latched = p;
    d_[i].rpdo_pending = true;
    d_[i].last_rpdo_us = now_us;
  }
}

void DriveSim::on_nmt(NmtCommand c, uint8_t target, uint64_t now_us) {
  for (int i = 0; i < 2; ++i) {
    Drive& d = d_[i];
    if (!nmt_addresses(target, d.node)) continue;
    if (d.resetting) continue;  // initialising: NMT commands are not heard yet
    switch (c) {
      case NmtCommand::kStart:
        d.nmt = NmtState::kOperational;
        d.last_rpdo_us = now_us;
        d.syncs_without_rpdo = 0;
        break;
      case NmtCommand::kStop:
        quick_stop(i, kEmcyCommunication, kReasonNmt, "NMT stop");
        d.nmt = NmtState::kStopped;
        break;
      case NmtCommand::kEnterPreOperational:
        quick_stop(i, kEmcyCommunication, kReasonNmt, "NMT pre-operational");
        d.nmt = NmtState::kPreOperational;
        break;
      case NmtCommand::kResetNode:
        // Per node: only this drive's application and communication.
        quick_stop(i, kEmcyCommunication, kReasonNmt, "NMT reset node");
        reset_application(i);
        reset_communication(i);
        begin_reset(i, now_us);
        break;
      case NmtCommand::kResetCommunication:
        // Leaving operational stops the PDOs: the drive must not keep the
        // last torque with nobody commanding it.
        quick_stop(i, kEmcyCommunication, kReasonNmt, "NMT reset communication");
        reset_communication(i);
        begin_reset(i, now_us);
        break;
    }
  }
  if (c == NmtCommand::kResetNode && target == 0) {
    // Both drives reset: the whole simulated machine restarts.
    plant_.set_state(cfg_.x0);
    started_ = false;
  }
  char b[96];
  std::snprintf(b, sizeof b, "NMT 0x%02X to node %u", static_cast<unsigned>(c), target);
  log(b);
}

void DriveSim::step_plant(double dt, const plant::Vec2d& u) {
  if (spec_valid_) {
    spec_valid_ = false;
    if (plant::same_bits(spec_dt_, dt) && plant::same_bits(spec_u_, u) &&
        plant::same_bits(spec_from_, plant_.state())) {
      plant_.set_state(spec_to_);
      ++spec_hits_;
      return;
    }
    ++spec_misses_;
  }
  plant_.step(dt, u);
}

bool DriveSim::speculate() {
  if (!spec_due_) return false;
  spec_due_ = false;
  // The conditions under which the next SYNC integrates (on_sync, step 1),
  // as they stand now; re-checked there, with the inputs.
  const bool enabled = d_[0].cia402.torque_enabled() && d_[1].cia402.torque_enabled();
  if (!cfg_.lockstep || !cfg_.speculate || !enabled || !started_) return false;
  plant::TwoLinkPlant p = plant_;
  spec_from_ = p.state();
  spec_u_ = {d_[0].applied_Nm, d_[1].applied_Nm};
  spec_dt_ = lockstep_dt_s();
  p.step(spec_dt_, spec_u_);
  spec_to_ = p.state();
  spec_valid_ = true;
  return true;
}

void DriveSim::on_sync(uint64_t now_us) {
  ++syncs_;
  const bool enabled = d_[0].cia402.torque_enabled() && d_[1].cia402.torque_enabled();
  // 1. integrate the period that ends now.
  if (enabled && started_) {
    double dt = lockstep_dt_s();
    if (!cfg_.lockstep) {
      dt = static_cast<double>(now_us - last_sync_us_) * 1e-6;
      const double max_dt = 10.0 / cfg_.rate_hz;  // a stalled host must not explode the RK4
      if (dt > max_dt) dt = max_dt;
    }
    step_plant(dt, {d_[0].applied_Nm, d_[1].applied_Nm});
    ++steps_;
  }
  spec_valid_ = false;  // it was for the period that ended at this SYNC
  if (enabled && !started_) {
    started_ = true;
    // The time watchdog runs from the first cyclic SYNC, not from the SDO
    // enable (the controller may take a while between the two).
    for (Drive& d : d_) d.last_rpdo_us = now_us;
    log("plant started at the first SYNC with both drives enabled");
  }
  last_sync_us_ = now_us;
  const plant::TwoLinkPlant::State& x = plant_.state();
  // 2. sample and report (TPDO1 feedback, TPDO2 statusword); check the
  // drive-side limits.
  for (int i = 0; i < 2; ++i) {
    Drive& d = d_[i];
    if (d.nmt != NmtState::kOperational || d.sync_length_error) continue;
    FeedbackPdo p;
    p.position_counts = plant::encoder_counts(x.q_rad[i], cfg_.wire);
    p.velocity_raw = plant::velocity_raw(x.dq_radps[i], cfg_.wire);
    send(encode_tpdo1(d.node, p));
    send(encode_tpdo2(d.node, d.cia402.statusword()));
    if (d.cia402.torque_enabled()) {
      if (!(std::fabs(x.q_rad[i]) <= cfg_.position_limit_rad)) {
        fault(i, kEmcyPositionLimit, kReasonPosition, "joint position limit");
      } else if (!(std::fabs(x.dq_radps[i]) <= cfg_.velocity_limit_radps)) {
        fault(i, kEmcyVelocityLimit, kReasonVelocity, "joint velocity limit");
      }
    }
  }
  // 3. apply what arrived since the previous SYNC.
  for (int i = 0; i < 2; ++i) {
    Drive& d = d_[i];
    d.cia402.tick();
    if (d.nmt != NmtState::kOperational || d.sync_length_error) {
      d.applied_Nm = 0.0;
      continue;
    }
    if (d.rpdo_pending) {
      d.rpdo_pending = false;
      d.syncs_without_rpdo = 0;
      apply_controlword(i, d.latched.controlword, now_us);
      d.target_raw = d.latched.torque_raw;
    } else if (d.cia402.torque_enabled() && started_ &&
               ++d.syncs_without_rpdo >= cfg_.watchdog_syncs) {
      quick_stop(i, kEmcyRpdoTimeout, kReasonRpdoSyncs, "command watchdog (SYNCs without RPDO)");
    }
    d.sync_armed = d.cia402.torque_enabled();
    // Torque only in operation enabled and in the one supported mode (CST).
    if (d.cia402.torque_enabled() && d.mode == kModeCyclicSyncTorque) {
      double u = plant::torque_from_raw(d.target_raw, cfg_.wire);
      const double lim = static_cast<double>(d.max_torque_permille) * (od::kRatedTorque_mNm / 1000.0) / 1000.0;
      if (u > lim) u = lim;
      if (u < -lim) u = -lim;
      d.applied_Nm = u;
    } else {
      d.applied_Nm = 0.0;
    }
  }
  spec_due_ = true;
}

void DriveSim::service(uint64_t now_us) {
  for (int i = 0; i < 2; ++i) {
    Drive& d = d_[i];
    if (d.resetting) {
      if (now_us >= d.boot_at_us) {
        boot_up(i, now_us);
        log("node " + std::to_string(d.node) + ": reset done, boot-up sent");
      }
      continue;
    }
    if (d.heartbeat_ms > 0 && now_us >= d.next_heartbeat_us) {
      d.next_heartbeat_us = now_us + uint64_t{d.heartbeat_ms} * 1000u;
      send(encode_heartbeat(d.node, d.nmt));
    }
  }
  for (int i = 0; i < 2; ++i) {
    Drive& d = d_[i];
    if (!d.cia402.torque_enabled()) {
      d.sync_armed = false;
      continue;
    }
    if (sync_watchdog_us(i) > 0 && d.sync_armed && now_us - last_sync_us_ > sync_watchdog_us(i)) {
      // The gap as this drive measured it (its clock at the last SYNC it
      // processed): what the fault tests bound, as a capture's timestamps
      // can precede the frames' delivery to this process.
      char why[96];
      std::snprintf(why, sizeof why, "SYNC lost (no SYNC for %llu us, 0x1006 watchdog %llu us)",
                    static_cast<unsigned long long>(now_us - last_sync_us_),
                    static_cast<unsigned long long>(sync_watchdog_us(i)));
      quick_stop(i, kEmcyCommunication, kReasonSyncLost, why);
    } else if (cfg_.controller_heartbeat_timeout_ms > 0 && ctrl_hb_seen_ &&
        now_us - last_ctrl_hb_us_ > uint64_t{cfg_.controller_heartbeat_timeout_ms} * 1000u) {
      // The gaps by this drive's clock, as for the SYNC watchdog.
      char why[96];
      std::snprintf(why, sizeof why, "controller heartbeat lost (none for %llu us, 0x1016 %u ms)",
                    static_cast<unsigned long long>(now_us - last_ctrl_hb_us_),
                    static_cast<unsigned>(cfg_.controller_heartbeat_timeout_ms));
      quick_stop(i, kEmcyHeartbeatLost, kReasonHeartbeat, why);
    } else if (cfg_.watchdog_ms > 0 && started_ &&
               now_us - d.last_rpdo_us > uint64_t{cfg_.watchdog_ms} * 1000u) {
      char why[96];
      std::snprintf(why, sizeof why, "command watchdog (no RPDO for %llu us, watchdog %u ms)",
                    static_cast<unsigned long long>(now_us - d.last_rpdo_us),
                    static_cast<unsigned>(cfg_.watchdog_ms));
      quick_stop(i, kEmcyRpdoTimeout, kReasonRpdoTime, why);
    }
  }
}

// A controlword from SDO (at once) or RPDO1 (at SYNC): CiA 402 transitions,
// and the error bookkeeping they imply.
void DriveSim::apply_controlword(int i, uint16_t cw, uint64_t now_us) {
  Drive& d = d_[i];
  d.last_cw = cw;
  const DriveState before = d.cia402.state();
  d.cia402.on_controlword(cw);
  const DriveState after = d.cia402.state();
  if (after == before) return;
  if (before == DriveState::kFault) set_error(i, &Drive::fault_reported, false);  // fault reset
  if (after == DriveState::kOperationEnabled) {
    d.last_rpdo_us = now_us;
    d.syncs_without_rpdo = 0;
    d.target_raw = 0;  // an RPDO1 sets it right after; an SDO enable starts from zero torque
    // Re-enabled by a master that talks to us again: the communication
    // error that stopped the drive is over.
    set_error(i, &Drive::comm_error, false);
  }
  char b[128];
  std::snprintf(b, sizeof b, "node %u: %s -> %s", d.node, to_string(before), to_string(after));
  log(b);
}

// The object dictionary's accessors (object_dictionary.hpp): the computed
// objects and the writes that act. Every other entry is a member of
// DriveNode or a constant of the table.
uint32_t DriveObjects::error_register(const NodeContext& c, const DriveNode&) {
  return c.sim.error_register(c.i);
}

uint32_t DriveObjects::consumer_heartbeat(const NodeContext& c, const DriveNode&) {
  return (uint32_t{c.sim.cfg_.controller_node_id} << 16) |
         (c.sim.cfg_.controller_heartbeat_timeout_ms & 0xFFFFu);
}

// The consumed node and time are --controller-node / --hb-timeout-ms.
uint32_t DriveObjects::write_consumer_heartbeat(NodeContext& c, DriveNode& d, uint32_t raw) {
  return raw == consumer_heartbeat(c, d) ? 0 : kSdoAbortRange;
}

uint32_t DriveObjects::write_heartbeat(NodeContext& c, DriveNode& d, uint32_t raw) {
  d.heartbeat_ms = static_cast<uint16_t>(raw);
  d.next_heartbeat_us = c.now_us + uint64_t{d.heartbeat_ms} * 1000u;
  return 0;
}

// The range is 0..240; 1 is reserved too (CiA 301 7.5.2.22).
uint32_t DriveObjects::write_sync_overflow(NodeContext&, DriveNode& d, uint32_t raw) {
  if (raw == 1) return kSdoAbortRange;
  d.sync_overflow = static_cast<uint8_t>(raw);
  return 0;
}

uint32_t DriveObjects::write_controlword(NodeContext& c, DriveNode&, uint32_t raw) {
  c.sim.apply_controlword(c.i, static_cast<uint16_t>(raw), c.now_us);
  return 0;
}

uint32_t DriveObjects::statusword(const NodeContext&, const DriveNode& d) { return d.cia402.statusword(); }

// The range is 0..10: 10 (CST) or 0 (no mode: no torque).
uint32_t DriveObjects::write_mode(NodeContext&, DriveNode& d, uint32_t raw) {
  const int8_t mode = static_cast<int8_t>(raw & 0xFFu);
  if (mode != kModeCyclicSyncTorque && mode != 0) return kSdoAbortRange;
  d.mode = mode;
  return 0;
}

uint32_t DriveObjects::position_actual(const NodeContext& c, const DriveNode&) {
  return static_cast<uint32_t>(plant::encoder_counts(c.sim.plant_.state().q_rad[c.i], c.sim.cfg_.wire));
}

uint32_t DriveObjects::velocity_actual(const NodeContext& c, const DriveNode&) {
  return static_cast<uint32_t>(plant::velocity_raw(c.sim.plant_.state().dq_radps[c.i], c.sim.cfg_.wire));
}

uint32_t DriveObjects::torque_actual(const NodeContext& c, const DriveNode& d) {
  const int32_t raw = plant::round_sat_i32(d.applied_Nm / static_cast<double>(c.sim.cfg_.wire.torque_lsb_Nm));
  return static_cast<uint16_t>(static_cast<int16_t>(raw < -32768 ? -32768 : (raw > 32767 ? 32767 : raw)));
}

// The expedited SDO server: canopen::od::upload/download over the table
// (existence, access, size, range, value, in CiA 301's order of checks).
void DriveSim::on_sdo(int i, const hal::CanFrame& f, uint64_t now_us) {
  Drive& d = d_[i];
  if (d.nmt == NmtState::kStopped) return;  // SDO is off in NMT stopped
  SdoMessage m;
  const DecodeStatus ds = decode_sdo_request(f, d.node, m);
  if (ds != DecodeStatus::kOk) {
    if (ds == DecodeStatus::kWrongDlc || ds == DecodeStatus::kBadFlags) return;
    send(encode_sdo_abort(d.node, kCobSdoTx, get_u16(&f.data[1]), f.data[3], kSdoAbortCommand));
    return;
  }
  if (m.kind == SdoKind::kAbort) return;
  NodeContext c{*this, i, now_us};
  if (m.kind == SdoKind::kDownload) {
    const uint32_t code = canopen::od::download(od::kDictionary, c, d, m.index, m.subindex, m.value, m.size);
    if (code != 0) return send(encode_sdo_abort(d.node, kCobSdoTx, m.index, m.subindex, code));
    return send(encode_sdo_download_response(d.node, m.index, m.subindex));
  }
  const canopen::od::UploadResult r = canopen::od::upload(od::kDictionary, c, d, d.node, m.index, m.subindex);
  if (r.abort != 0) return send(encode_sdo_abort(d.node, kCobSdoTx, m.index, m.subindex, r.abort));
  send(encode_sdo_upload_response(d.node, m.index, m.subindex, r.value, r.size));
}

}  // namespace ftsmc::drive
