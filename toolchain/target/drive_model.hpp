// Two CiA 402 joint drives and the true arm, on the target: the other end
// of the control-task image's in-memory bus. Test code (it stays out of
// firmware/): the minimum of host_sim/drive_sim/drive_core.cpp that the
// control task's boot and cyclic exchange need, on the same frames, with
// the float plant (host_sim/plant/float_plant.hpp) instead of the double
// one, so that the image needs no software double.
//
// Served: NMT (start, stop, pre-operational, reset node/communication, each
// answered by a boot-up), heartbeat producer, SDO 0x6040/0x6041/0x6060/
// 0x6061 (everything else aborts 0x06020000), RPDO1 latched until the next
// SYNC, TPDO1 at each SYNC. Synchronous semantics as drive_core's lockstep
// mode (and ftsmc-sim's delay 1): at SYNC k the plant advances one period
// with the torque applied since SYNC k-1, is sampled into TPDO1, then the
// RPDO1 received since SYNC k-1 takes effect. The plant starts at the first
// SYNC with both drives operation enabled. Not modelled: watchdogs, limits
// and EMCY (the host drive sim and the HIL tests cover them).
#pragma once

#include <cstdint>

#include "float_plant.hpp"
#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/model.hpp"
#include "ftsmc/wire_units.hpp"

namespace ftsmc::mcu {

struct DriveModelConfig {
  uint8_t node_id[2] = {1, 2};
  uint32_t rate_hz = 1000;
  uint32_t substeps = 10;
  bool disturbance = true;
  uint32_t heartbeat_period_ms = 100;
  WireUnits wire = kDefaultWireUnits;
  TwoLinkParams plant = kPaperTrueModel;
  plant::FloatPlantState x0 = plant::float_paper_initial_state();
};

template <class Port>
class DriveModel {
  static_assert(hal::is_can_port_v<Port>, "Port must satisfy the CanPort contract");

 public:
  DriveModel(Port& port, const DriveModelConfig& c)
      : port_(port), cfg_(c), plant_(c.plant, c.disturbance, c.substeps, c.rate_hz, c.x0) {}

  void power_on(uint64_t now_us) {
    for (int i = 0; i < 2; ++i) {
      d_[i].cia402.reset();
      d_[i].cia402.power_up();
      boot_up(i);
    }
    next_hb_us_ = now_us + ms(cfg_.heartbeat_period_ms);
  }

  void poll(uint64_t now_us) {
    hal::CanFrame f;
    while (port_.receive(f) == hal::CanStatus::kOk) on_frame(f);
    if (now_us >= next_hb_us_) {
      next_hb_us_ = now_us + ms(cfg_.heartbeat_period_ms);
      for (int i = 0; i < 2; ++i) send(canopen::encode_heartbeat(d_[i].node(cfg_), d_[i].nmt));
    }
  }

  const plant::FloatPlant& plant() const { return plant_; }
  bool plant_failed() const { return plant_failed_; }
  uint32_t syncs() const { return syncs_; }
  // Frames the bus refused (full queue): must stay 0.
  uint32_t send_failures() const { return send_failures_; }

 private:
  struct Drive {
    canopen::NmtState nmt = canopen::NmtState::kBootUp;
    canopen::Cia402Slave cia402;
    int8_t mode = 0;
    bool rpdo_pending = false;
    canopen::CommandPdo latched;
    int16_t target_raw = 0;
    float applied_Nm = 0.0f;
    int index = 0;
    uint8_t node(const DriveModelConfig& c) const { return c.node_id[index]; }
  };

  static constexpr uint64_t ms(uint32_t v) { return static_cast<uint64_t>(v) * 1000u; }

  void send(const hal::CanFrame& f) {
    if (port_.send(f) != hal::CanStatus::kOk) ++send_failures_;
  }
  void boot_up(int i) {
    d_[i].index = i;
    d_[i].nmt = canopen::NmtState::kPreOperational;
    d_[i].rpdo_pending = false;
    send(canopen::encode_heartbeat(cfg_.node_id[i], canopen::NmtState::kBootUp));
  }
  int index_of(uint8_t node) const {
    for (int i = 0; i < 2; ++i) {
      if (cfg_.node_id[i] == node) return i;
    }
    return -1;
  }

  void on_frame(const hal::CanFrame& f) {
    if (!f.is_std_data()) return;
    if (f.id == canopen::kCobNmt) {
      canopen::NmtCommand c{};
      uint8_t target = 0;
      if (canopen::decode_nmt(f, c, target) == canopen::DecodeStatus::kOk) on_nmt(c, target);
      return;
    }
    if (f.id == canopen::kCobSync) {
      if (canopen::decode_sync(f) == canopen::DecodeStatus::kOk) on_sync();
      return;
    }
    const int i = index_of(canopen::node_of(f.id));
    if (i < 0) return;
    const uint32_t fc = canopen::function_code(f.id);
    if (fc == canopen::kCobSdoRx) {
      on_sdo(i, f);
    } else if (fc == canopen::kCobRpdo1 && d_[i].nmt == canopen::NmtState::kOperational) {
      canopen::CommandPdo p;
      if (canopen::decode_rpdo1(f, cfg_.node_id[i], p) != canopen::DecodeStatus::kOk) return;
      d_[i].latched = p;
      d_[i].rpdo_pending = true;
    }
  }

  void on_nmt(canopen::NmtCommand c, uint8_t target) {
    for (int i = 0; i < 2; ++i) {
      Drive& d = d_[i];
      if (!canopen::nmt_addresses(target, cfg_.node_id[i])) continue;
      switch (c) {
        case canopen::NmtCommand::kStart: d.nmt = canopen::NmtState::kOperational; break;
        case canopen::NmtCommand::kStop:
        case canopen::NmtCommand::kEnterPreOperational:
          d.cia402.on_controlword(canopen::kCwQuickStop);
          d.applied_Nm = 0.0f;
          d.nmt = c == canopen::NmtCommand::kStop ? canopen::NmtState::kStopped
                                                  : canopen::NmtState::kPreOperational;
          break;
        case canopen::NmtCommand::kResetNode:
        case canopen::NmtCommand::kResetCommunication:
          d.cia402.on_controlword(canopen::kCwQuickStop);
          d.applied_Nm = 0.0f;
          boot_up(i);
          break;
      }
    }
  }

  void on_sdo(int i, const hal::CanFrame& f) {
    Drive& d = d_[i];
    const uint8_t node = cfg_.node_id[i];
    if (d.nmt == canopen::NmtState::kStopped) return;
    canopen::SdoMessage m;
    if (canopen::decode_sdo_request(f, node, m) != canopen::DecodeStatus::kOk) return;
    if (m.kind == canopen::SdoKind::kAbort) return;
    const bool wr = m.kind == canopen::SdoKind::kDownload;
    uint32_t abort = 0;
    if (m.subindex != 0) {
      abort = canopen::kSdoAbortNoSubindex;
    } else if (m.index == canopen::kObjControlword && wr) {
      d.cia402.on_controlword(static_cast<uint16_t>(m.value));
    } else if (m.index == canopen::kObjModesOfOperation && wr) {
      d.mode = static_cast<int8_t>(m.value & 0xFFu);
    } else if (m.index == canopen::kObjStatusword && !wr) {
      send(canopen::encode_sdo_upload_response(node, m.index, 0, d.cia402.statusword(), 2));
      return;
    } else if (m.index == canopen::kObjModesDisplay && !wr) {
      send(canopen::encode_sdo_upload_response(node, m.index, 0, static_cast<uint8_t>(d.mode), 1));
      return;
    } else {
      abort = canopen::kSdoAbortNoObject;
    }
    send(abort != 0 ? canopen::encode_sdo_abort(node, canopen::kCobSdoTx, m.index, m.subindex, abort)
                    : canopen::encode_sdo_download_response(node, m.index, 0));
  }

  void on_sync() {
    ++syncs_;
    const bool enabled = d_[0].cia402.torque_enabled() && d_[1].cia402.torque_enabled();
    // 1. the period that ends now
    if (enabled && started_ && !plant_failed_) {
      if (!plant_.step(Vec2{d_[0].applied_Nm, d_[1].applied_Nm})) plant_failed_ = true;
    }
    if (enabled) started_ = true;
    // 2. sample and report
    const plant::FloatPlantState& x = plant_.state();
    for (int i = 0; i < 2; ++i) {
      if (d_[i].nmt != canopen::NmtState::kOperational) continue;
      canopen::FeedbackPdo p;
      p.position_counts = plant::encoder_counts_f(x.q_rad[i], cfg_.wire);
      p.velocity_raw = plant::velocity_raw_f(x.dq_radps[i], cfg_.wire);
      send(canopen::encode_tpdo1(cfg_.node_id[i], p));
      // The statusword at the same SYNC (TPDO2): the control task requires it every cycle.
      send(canopen::encode_tpdo2(cfg_.node_id[i], d_[i].cia402.statusword()));
    }
    // 3. apply what arrived since the previous SYNC
    for (int i = 0; i < 2; ++i) {
      Drive& d = d_[i];
      d.cia402.tick();
      if (d.nmt != canopen::NmtState::kOperational) {
        d.applied_Nm = 0.0f;
        continue;
      }
      if (d.rpdo_pending) {
        d.rpdo_pending = false;
        d.cia402.on_controlword(d.latched.controlword);
        d.target_raw = d.latched.torque_raw;
      }
      d.applied_Nm = d.cia402.torque_enabled() ? plant::torque_from_raw_f(d.target_raw, cfg_.wire) : 0.0f;
    }
  }

  Port& port_;
  DriveModelConfig cfg_;
  plant::FloatPlant plant_;
  Drive d_[2];
  bool started_ = false;
  bool plant_failed_ = false;
  uint64_t next_hb_us_ = 0;
  uint32_t syncs_ = 0;
  uint32_t send_failures_ = 0;
};

}  // namespace ftsmc::mcu
