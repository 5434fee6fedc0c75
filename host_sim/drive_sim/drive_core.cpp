#include "drive_core.hpp"

#include <cmath>
#include <cstdio>

#include "drive_io.hpp"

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
constexpr uint32_t kDeviceType = 0x00020192;  // CiA 402, servo drive
constexpr uint32_t kRatedTorque_mNm = 10000;  // 0x6076: 10 N m
}  // namespace

DriveSim::DriveSim(hal::CanPortInterface& port, const DriveConfig& cfg, Log log)
    : port_(port), cfg_(cfg), log_(std::move(log)), plant_(cfg.plant, cfg.x0) {
  for (int i = 0; i < 2; ++i) {
    d_[i].node = cfg_.node_id[i];
    const double pm = cfg_.torque_limit_Nm / 10.0 * 1000.0;
    d_[i].max_torque_permille =
        static_cast<uint16_t>(pm > 65535.0 ? 65535.0 : (pm < 0.0 ? 0.0 : pm));
  }
}

int DriveSim::index_of(uint8_t node) const {
  for (int i = 0; i < 2; ++i)
    if (d_[i].node == node) return i;
  return -1;
}

void DriveSim::send(const hal::CanFrame& f) {
  // Retry a full queue briefly: vcan accepts immediately, ENOBUFS is rare.
  for (int n = 0; n < 100; ++n) {
    const hal::CanStatus s = port_.send(f);
    if (s != hal::CanStatus::kWouldBlock) return;
  }
}

void DriveSim::log(const std::string& s) {
  if (log_) log_(s);
}

void DriveSim::boot_up(int i) {
  d_[i].nmt = NmtState::kPreOperational;
  send(encode_heartbeat(d_[i].node, NmtState::kBootUp));
}

void DriveSim::power_on(uint64_t now_us) {
  for (int i = 0; i < 2; ++i) {
    d_[i].cia402.reset();
    d_[i].cia402.power_up();
    boot_up(i);
  }
  next_heartbeat_us_ = now_us + static_cast<uint64_t>(cfg_.heartbeat_period_ms) * 1000u;
  log("power on: nodes " + std::to_string(d_[0].node) + " and " + std::to_string(d_[1].node) +
      " boot-up sent");
}

void DriveSim::reset_application(uint64_t now_us) {
  plant_.set_state(cfg_.x0);
  started_ = false;
  for (int i = 0; i < 2; ++i) {
    Drive& d = d_[i];
    d.cia402.reset();
    d.cia402.power_up();
    d.mode = 0;
    d.rpdo_pending = false;
    d.applied_Nm = 0.0;
    d.target_raw = 0;
    d.error_register = 0;
    d.fault_reported = false;
  }
  (void)now_us;
}

uint64_t DriveSim::sync_watchdog_us() const {
  // Only a real-time drive knows when the next SYNC is due; in lockstep SYNC
  // comes as fast as the controller computes, with no period.
  if (cfg_.lockstep || cfg_.sync_period_us == 0 || cfg_.sync_timeout_periods == 0) return 0;
  return uint64_t{cfg_.sync_period_us} * cfg_.sync_timeout_periods;
}

void DriveSim::inject_reboot(int i) {
  // One drive power-cycles: its 402 machine restarts (torque off), it
  // forgets mode and target, and it announces itself with a boot-up frame.
  Drive& d = d_[i];
  d.cia402.reset();
  d.cia402.power_up();
  d.mode = 0;
  d.rpdo_pending = false;
  d.applied_Nm = 0.0;
  d.target_raw = 0;
  d.error_register = 0;
  d.fault_reported = false;
  log("node " + std::to_string(d.node) + ": injected reboot");
  boot_up(i);
}

void DriveSim::inject_nmt(int i, NmtCommand c, uint64_t now_us) {
  log("node " + std::to_string(d_[i].node) + ": injected local NMT command");
  on_nmt(c, d_[i].node, now_us);
}

void DriveSim::emcy(int i, uint16_t code, uint8_t reason) {
  Emcy e;
  e.error_code = code;
  e.error_register = d_[i].error_register;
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
  d.error_register |= 0x10;  // communication error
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
  d.error_register |= 0x01;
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
    if (decode_sync(f) == DecodeStatus::kOk) on_sync(now_us);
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
  const int i = index_of(static_cast<uint8_t>(f.id & 0x7Fu));
  if (i < 0) return;
  const uint32_t fc = f.id & 0x780u;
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
        if (i == 0 || !nmt_addresses(target, d_[0].node)) reset_application(now_us);
        boot_up(i);
        break;
      case NmtCommand::kResetCommunication:
        // A drive that leaves operational must not keep its power stage on
        // with nobody commanding it (issue 7: the arm fell 0.13 rad in 0.2 s):
        // quick stop, as for NMT stop and pre-operational.
        quick_stop(i, kEmcyCommunication, kReasonNmt, "NMT reset communication");
        d.rpdo_pending = false;
        boot_up(i);
        break;
    }
  }
  char b[96];
  std::snprintf(b, sizeof b, "NMT 0x%02X to node %u", static_cast<unsigned>(c), target);
  log(b);
}

void DriveSim::on_sync(uint64_t now_us) {
  ++syncs_;
  const bool enabled = d_[0].cia402.torque_enabled() && d_[1].cia402.torque_enabled();
  // 1. integrate the period that ends now.
  if (enabled && started_) {
    double dt = 1.0 / cfg_.rate_hz;
    if (!cfg_.lockstep) {
      dt = static_cast<double>(now_us - last_sync_us_) * 1e-6;
      const double max_dt = 10.0 / cfg_.rate_hz;  // a stalled host must not explode the RK4
      if (dt > max_dt) dt = max_dt;
    }
    plant_.step(dt, {d_[0].applied_Nm, d_[1].applied_Nm});
    ++steps_;
  }
  if (enabled && !started_) {
    started_ = true;
    // The time watchdog runs from the first cyclic SYNC, not from the SDO
    // enable (the controller may take a while between the two).
    for (Drive& d : d_) d.last_rpdo_us = now_us;
    log("plant started at the first SYNC with both drives enabled");
  }
  last_sync_us_ = now_us;
  const plant::TwoLinkPlant::State& x = plant_.state();
  // 2. sample and report; check the drive-side limits.
  for (int i = 0; i < 2; ++i) {
    Drive& d = d_[i];
    if (d.nmt != NmtState::kOperational) continue;
    FeedbackPdo p;
    p.position_counts = plant::encoder_counts(x.q_rad[i], cfg_.wire);
    p.velocity_raw = plant::velocity_raw(x.dq_radps[i], cfg_.wire);
    send(encode_tpdo1(d.node, p));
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
    if (d.nmt != NmtState::kOperational) {
      d.applied_Nm = 0.0;
      continue;
    }
    if (d.rpdo_pending) {
      d.rpdo_pending = false;
      d.syncs_without_rpdo = 0;
      d.cia402.on_controlword(d.latched.controlword);
      d.target_raw = d.latched.torque_raw;
    } else if (d.cia402.torque_enabled() && started_ &&
               ++d.syncs_without_rpdo >= cfg_.watchdog_syncs) {
      quick_stop(i, kEmcyRpdoTimeout, kReasonRpdoSyncs, "command watchdog (SYNCs without RPDO)");
    }
    d.sync_armed = d.cia402.torque_enabled();
    if (d.cia402.torque_enabled()) {
      double u = plant::torque_from_raw(d.target_raw, cfg_.wire);
      const double lim = static_cast<double>(d.max_torque_permille) * 10.0 / 1000.0;
      if (u > lim) u = lim;
      if (u < -lim) u = -lim;
      d.applied_Nm = u;
    } else {
      d.applied_Nm = 0.0;
    }
  }
}

void DriveSim::service(uint64_t now_us) {
  if (cfg_.heartbeat_period_ms > 0 && now_us >= next_heartbeat_us_) {
    next_heartbeat_us_ = now_us + static_cast<uint64_t>(cfg_.heartbeat_period_ms) * 1000u;
    for (int i = 0; i < 2; ++i) send(encode_heartbeat(d_[i].node, d_[i].nmt));
  }
  for (int i = 0; i < 2; ++i) {
    Drive& d = d_[i];
    if (!d.cia402.torque_enabled()) {
      d.sync_armed = false;
      continue;
    }
    if (sync_watchdog_us() > 0 && d.sync_armed && now_us - last_sync_us_ > sync_watchdog_us()) {
      quick_stop(i, kEmcyCommunication, kReasonSyncLost, "SYNC lost (no SYNC for the 0x1006 watchdog)");
    } else if (cfg_.controller_heartbeat_timeout_ms > 0 && ctrl_hb_seen_ &&
        now_us - last_ctrl_hb_us_ > uint64_t{cfg_.controller_heartbeat_timeout_ms} * 1000u) {
      quick_stop(i, kEmcyHeartbeatLost, kReasonHeartbeat, "controller heartbeat lost");
    } else if (cfg_.watchdog_ms > 0 && started_ &&
               now_us - d.last_rpdo_us > uint64_t{cfg_.watchdog_ms} * 1000u) {
      quick_stop(i, kEmcyRpdoTimeout, kReasonRpdoTime, "command watchdog (no RPDO in time)");
    }
  }
}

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
  const auto abort = [&](uint32_t code) {
    send(encode_sdo_abort(d.node, kCobSdoTx, m.index, m.subindex, code));
  };
  const bool wr = m.kind == SdoKind::kDownload;
  if (m.kind == SdoKind::kAbort) return;
  const auto ro = [&](uint32_t v, uint8_t size) {
    if (wr) return abort(kSdoAbortReadOnly);
    send(encode_sdo_upload_response(d.node, m.index, m.subindex, v, size));
  };
  const auto ack = [&]() { send(encode_sdo_download_response(d.node, m.index, m.subindex)); };
  const plant::TwoLinkPlant::State& x = plant_.state();
  const uint32_t rpdo_cob = cob_id(kCobRpdo1, d.node);
  const uint32_t tpdo_cob = cob_id(kCobTpdo1, d.node);
  const auto need_size = [&](uint8_t size) {
    if (m.size != size) {
      abort(kSdoAbortLength);
      return false;
    }
    return true;
  };
  switch (m.index) {
    case 0x1000: return m.subindex == 0 ? ro(kDeviceType, 4) : abort(kSdoAbortNoSubindex);
    case 0x1001: return m.subindex == 0 ? ro(d.error_register, 1) : abort(kSdoAbortNoSubindex);
    case 0x1017:
      if (m.subindex != 0) return abort(kSdoAbortNoSubindex);
      if (!wr) return send(encode_sdo_upload_response(d.node, m.index, 0, cfg_.heartbeat_period_ms, 2));
      if (!need_size(2)) return;
      cfg_.heartbeat_period_ms = m.value;
      return ack();
    case 0x1016:
      if (m.subindex == 0) return ro(1, 1);
      if (m.subindex == 1) {
        return ro((uint32_t{cfg_.controller_node_id} << 16) |
                      (cfg_.controller_heartbeat_timeout_ms & 0xFFFFu), 4);
      }
      return abort(kSdoAbortNoSubindex);
    case 0x1400:
      if (m.subindex == 0) return ro(2, 1);
      if (m.subindex == 1) return ro(rpdo_cob, 4);
      if (m.subindex == 2) return ro(1, 1);
      return abort(kSdoAbortNoSubindex);
    case 0x1600:
      if (m.subindex == 0) return ro(2, 1);
      if (m.subindex == 1) return ro(0x60710010, 4);
      if (m.subindex == 2) return ro(0x60400010, 4);
      return abort(kSdoAbortNoSubindex);
    case 0x1800:
      if (m.subindex == 0) return ro(2, 1);
      if (m.subindex == 1) return ro(tpdo_cob, 4);
      if (m.subindex == 2) return ro(1, 1);
      return abort(kSdoAbortNoSubindex);
    case 0x1A00:
      if (m.subindex == 0) return ro(2, 1);
      if (m.subindex == 1) return ro(0x60640020, 4);
      if (m.subindex == 2) return ro(0x606C0020, 4);
      return abort(kSdoAbortNoSubindex);
    case kObjControlword:
      if (m.subindex != 0) return abort(kSdoAbortNoSubindex);
      if (!wr) return abort(kSdoAbortWriteOnly);
      if (!need_size(2)) return;
      {
        const DriveState before = d.cia402.state();
        d.cia402.on_controlword(static_cast<uint16_t>(m.value));
        if (before == DriveState::kFault && d.cia402.state() != DriveState::kFault) {
          d.fault_reported = false;
          d.error_register = 0;
        }
        if (d.cia402.state() == DriveState::kOperationEnabled && before != d.cia402.state()) {
          d.last_rpdo_us = now_us;
          d.syncs_without_rpdo = 0;
          d.target_raw = 0;
        }
        if (d.cia402.state() != before) {
          char b[128];
          std::snprintf(b, sizeof b, "node %u: %s -> %s", d.node, to_string(before),
                        to_string(d.cia402.state()));
          log(b);
        }
      }
      return ack();
    case kObjStatusword: return m.subindex == 0 ? ro(d.cia402.statusword(), 2) : abort(kSdoAbortNoSubindex);
    case kObjModesOfOperation:
      if (m.subindex != 0) return abort(kSdoAbortNoSubindex);
      if (!wr) return send(encode_sdo_upload_response(d.node, m.index, 0, static_cast<uint8_t>(d.mode), 1));
      if (!need_size(1)) return;
      if (static_cast<int8_t>(m.value & 0xFFu) != kModeCyclicSyncTorque) return abort(kSdoAbortRange);
      d.mode = kModeCyclicSyncTorque;
      return ack();
    case kObjModesDisplay: return m.subindex == 0 ? ro(static_cast<uint8_t>(d.mode), 1) : abort(kSdoAbortNoSubindex);
    case kObjPositionActual:
      return ro(static_cast<uint32_t>(plant::encoder_counts(x.q_rad[i], cfg_.wire)), 4);
    case kObjVelocityActual:
      return ro(static_cast<uint32_t>(plant::velocity_raw(x.dq_radps[i], cfg_.wire)), 4);
    case kObjTargetTorque:
      if (!wr) return send(encode_sdo_upload_response(d.node, m.index, 0, static_cast<uint16_t>(d.target_raw), 2));
      return abort(kSdoAbortState);  // set through RPDO1 only
    case kObjMaxTorque:
      if (!wr) return send(encode_sdo_upload_response(d.node, m.index, 0, d.max_torque_permille, 2));
      if (!need_size(2)) return;
      d.max_torque_permille = static_cast<uint16_t>(m.value);
      return ack();
    case kObjRatedTorque: return ro(kRatedTorque_mNm, 4);
    case kObjTorqueActual: {
      int32_t raw = plant::round_sat_i32(d.applied_Nm / static_cast<double>(cfg_.wire.torque_lsb_Nm));
      return ro(static_cast<uint16_t>(static_cast<int16_t>(raw)), 2);
    }
    default: return abort(kSdoAbortNoObject);
  }
}

}  // namespace ftsmc::drive
