// CiA 301 / CiA 402 conformance of the simulated drives (host_sim/drive_sim),
// seen from a generic master over an in-memory bus: identity, sub-index
// checks, per-node NMT reset, error register and EMCY error reset, SYNC with
// a counter byte, and every entry of the EDS file checked over SDO.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <memory>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "drive_core.hpp"
#include "ftsmc/hal/loopback_can.hpp"

#ifndef FTSMC_DRIVE_EDS
#error "FTSMC_DRIVE_EDS (path of host_sim/drive_sim/ftsmc-drive.eds) must be defined"
#endif

using namespace ftsmc;
using namespace ftsmc::canopen;

namespace {

using Bus = hal::LoopbackBus<2, 512>;  // 0 master (the test), 1 drives

struct Adapter final : hal::CanPortInterface {
  explicit Adapter(Bus::Port& p) : port(p) {}
  hal::CanStatus send(const hal::CanFrame& f) override { return port.send(f); }
  hal::CanStatus receive(hal::CanFrame& f) override { return port.receive(f); }
  hal::BusState bus_state() const override { return port.bus_state(); }
  Bus::Port& port;
};

struct Master {
  explicit Master(drive::DriveConfig c = {}) : cfg(c), drive_port(bus.port(1)) {
    sim = std::make_unique<drive::DriveSim>(drive_port, cfg);
    sim->power_on(now_us);
    pump();
  }
  // Lets the drives run for `us` in 100 us steps and collects what they send.
  void pump(uint64_t us = 100) {
    const uint64_t end = now_us + us;
    do {
      sim->poll(now_us);
      if (speculate) sim->speculate();  // as ftsmc-drive-sim's loop, after the flush
      hal::CanFrame f;
      while (bus.port(0).receive(f) == hal::CanStatus::kOk) rx.push_back(f);
      now_us += 100;
    } while (now_us < end);
  }
  void send(const hal::CanFrame& f) {
    bus.port(0).send(f);
    pump();
  }
  // One expedited SDO transfer; fails the test when the drive does not answer.
  SdoMessage sdo(uint8_t node, bool write, uint16_t index, uint8_t sub, uint32_t value = 0,
                 uint8_t size = 0) {
    const size_t from = rx.size();
    send(write ? encode_sdo_download(node, index, sub, value, size)
               : encode_sdo_upload_request(node, index, sub));
    for (size_t k = from; k < rx.size(); ++k) {
      SdoMessage m;
      if (decode_sdo_response(rx[k], node, m) == DecodeStatus::kOk) return m;
    }
    ADD_FAILURE() << "no SDO answer from node " << int(node) << " for 0x" << std::hex << index
                  << ":" << int(sub);
    SdoMessage none;
    none.kind = SdoKind::kAbort;
    none.value = 0xFFFFFFFFu;
    return none;
  }
  uint32_t read(uint8_t node, uint16_t index, uint8_t sub = 0) {
    const SdoMessage m = sdo(node, false, index, sub);
    EXPECT_EQ(m.kind, SdoKind::kUpload) << std::hex << index << ":" << int(sub) << " abort 0x"
                                        << m.value;
    return m.value;
  }
  void write_ok(uint8_t node, uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
    const SdoMessage m = sdo(node, true, index, sub, value, size);
    EXPECT_EQ(m.kind, SdoKind::kDownload)
        << std::hex << index << ":" << int(sub) << " abort 0x" << m.value;
  }
  // Start, CST, and the 402 walk by SDO to operation enabled.
  void enable(uint8_t node) {
    send(encode_nmt(NmtCommand::kStart, node));
    write_ok(node, kObjModesOfOperation, 0, 10, 1);
    for (uint16_t cw : {kCwShutdown, kCwSwitchOn, kCwEnableOperation}) {
      write_ok(node, kObjControlword, 0, cw, 2);
    }
    ASSERT_EQ(decode_statusword(static_cast<uint16_t>(read(node, kObjStatusword))),
              DriveState::kOperationEnabled);
  }
  std::vector<Emcy> emcys_from(uint8_t node, size_t from = 0) const {
    std::vector<Emcy> out;
    for (size_t k = from; k < rx.size(); ++k) {
      uint8_t n = 0;
      Emcy e;
      if (decode_emcy(rx[k], n, e) == DecodeStatus::kOk && n == node) out.push_back(e);
    }
    return out;
  }
  size_t bootups_from(uint8_t node, size_t from = 0) const {
    size_t c = 0;
    for (size_t k = from; k < rx.size(); ++k) {
      if (rx[k].id == cob_id(kCobHeartbeat, node) && rx[k].dlc == 1 && rx[k].data[0] == 0) ++c;
    }
    return c;
  }
  size_t count_id(uint32_t id, size_t from = 0) const {
    size_t c = 0;
    for (size_t k = from; k < rx.size(); ++k) c += rx[k].id == id ? 1u : 0u;
    return c;
  }

  drive::DriveConfig cfg;
  Bus bus;
  Adapter drive_port;
  std::unique_ptr<drive::DriveSim> sim;
  uint64_t now_us = 0;
  std::vector<hal::CanFrame> rx;
  bool speculate = false;
};

// ---- a minimal EDS (CiA 306) reader: sections of key=value.
using Section = std::map<std::string, std::string>;
std::map<std::string, Section> read_eds(const std::string& path) {
  std::ifstream in(path);
  std::map<std::string, Section> out;
  std::string line, cur;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == ';') continue;
    if (line[0] == '[') {
      cur = line.substr(1, line.find(']') - 1);
      for (char& c : cur) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      out[cur];
      continue;
    }
    const size_t eq = line.find('=');
    if (eq != std::string::npos) out[cur][line.substr(0, eq)] = line.substr(eq + 1);
  }
  return out;
}

uint32_t eds_number(const std::string& v, uint8_t node) {
  std::string s = v;
  uint32_t add = 0;
  const std::string tag = "$NODEID";
  const size_t p = s.find(tag);
  if (p != std::string::npos) {
    add = node;
    s.erase(p, tag.size());
    if (!s.empty() && s[0] == '+') s.erase(0, 1);
    if (s.empty()) s = "0";
  }
  return static_cast<uint32_t>(std::stoul(s, nullptr, 0)) + add;
}

uint8_t type_size(uint32_t data_type) {
  switch (data_type) {
    case 0x0001: case 0x0002: case 0x0005: return 1;
    case 0x0003: case 0x0006: return 2;
    case 0x0004: case 0x0007: return 4;
    default: return 0;
  }
}

std::string hex4(uint32_t v) {
  char b[8];
  std::snprintf(b, sizeof b, "%04X", v);
  return b;
}

}  // namespace

TEST(DriveConformance, IdentityObjectIsServedWithVendorProductAndRevision) {
  Master m;
  for (uint8_t node : {1, 2}) {
    EXPECT_GE(m.read(node, 0x1018, 0), 3u);
    EXPECT_EQ(m.read(node, 0x1018, 1), 0u);  // vendor id (none registered)
    EXPECT_EQ(m.read(node, 0x1018, 2), 1u);  // product code
    EXPECT_EQ(m.read(node, 0x1018, 3), 1u);  // revision
  }
}

TEST(DriveConformance, ASubIndexThatAVariableDoesNotHaveAborts06090011) {
  Master m;
  for (uint16_t index : {kObjPositionActual, kObjVelocityActual, kObjRatedTorque,
                         kObjStatusword, kObjTargetTorque, kObjMaxTorque, kObjTorqueActual}) {
    for (uint8_t sub : {1, 5}) {
      const SdoMessage r = m.sdo(1, false, index, sub);
      EXPECT_EQ(r.kind, SdoKind::kAbort) << hex4(index) << ":" << int(sub);
      EXPECT_EQ(r.value, kSdoAbortNoSubindex) << hex4(index) << ":" << int(sub);
    }
  }
  // An index that does not exist at all is a different abort.
  const SdoMessage r = m.sdo(1, false, 0x2345, 0);
  EXPECT_EQ(r.value, kSdoAbortNoObject);
}

TEST(DriveConformance, ResetNodeOfOneDriveLeavesTheOtherDriveAndThePlantAlone) {
  Master m;
  m.enable(1);
  m.enable(2);
  m.send(encode_sync());  // plant starts
  m.send(encode_sync());
  const double q_before = m.sim->plant().state().q_rad[0];
  ASSERT_NE(q_before, drive::DriveConfig{}.x0.q_rad[0]);
  const size_t from = m.rx.size();
  m.send(encode_nmt(NmtCommand::kResetNode, 1));
  m.pump(1000);
  EXPECT_EQ(m.bootups_from(1, from), 1u);
  EXPECT_EQ(m.bootups_from(2, from), 0u) << "node 2 was not addressed";
  EXPECT_EQ(m.sim->nmt(0), NmtState::kPreOperational);
  EXPECT_EQ(m.sim->nmt(1), NmtState::kOperational);
  EXPECT_EQ(m.sim->state(1), DriveState::kOperationEnabled);
  EXPECT_EQ(m.read(2, kObjModesDisplay), 10u);
  EXPECT_EQ(m.read(1, kObjModesDisplay), 0u) << "node 1's application was reset";
  EXPECT_NE(m.sim->state(0), DriveState::kOperationEnabled);
  EXPECT_EQ(m.sim->plant().state().q_rad[0], q_before) << "the plant is not reset by one node";
}

TEST(DriveConformance, ResetNodeComesBackWithBootUpOnlyAfterTheConfiguredDelay) {
  drive::DriveConfig c;
  c.boot_delay_ms = 200;
  Master m(c);
  const size_t from = m.rx.size();
  m.send(encode_nmt(NmtCommand::kResetCommunication, 0));
  m.pump(150'000);
  EXPECT_EQ(m.bootups_from(1, from), 0u) << "boot-up before 150 ms of a 200 ms reset";
  // While resetting, the node is silent: no SDO answer.
  const size_t before_sdo = m.rx.size();
  m.bus.port(0).send(encode_sdo_upload_request(1, 0x1000, 0));
  m.pump(1000);
  EXPECT_EQ(m.count_id(cob_id(kCobSdoTx, 1), before_sdo), 0u);
  m.pump(60'000);
  EXPECT_EQ(m.bootups_from(1, from), 1u);
  EXPECT_EQ(m.bootups_from(2, from), 1u);
  EXPECT_EQ(m.read(1, 0x1000), 0x00020192u);
}

TEST(DriveConformance, CommunicationErrorSetsGenericBitAndRecoveryClearsItWithEmcyErrorReset) {
  Master m;
  m.enable(1);
  const size_t from = m.rx.size();
  m.send(encode_nmt(NmtCommand::kEnterPreOperational, 1));  // quick stop: communication error
  std::vector<Emcy> e = m.emcys_from(1, from);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].error_register, 0x11) << "communication (bit 4) and generic (bit 0)";
  EXPECT_EQ(m.read(1, 0x1001), 0x11u);
  m.send(encode_sync());  // quick stop completes
  m.enable(1);            // recovery: communication back, drive re-enabled
  EXPECT_EQ(m.read(1, 0x1001), 0u);
  e = m.emcys_from(1, from);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[1].error_code, kEmcyNoError);
  EXPECT_EQ(e[1].error_register, 0u);
}

TEST(DriveConformance, FaultSetsGenericBitAndFaultResetClearsItWithEmcyErrorReset) {
  drive::DriveConfig c;
  c.position_limit_rad = 0.01;  // the paper's initial state is beyond it
  Master m(c);
  m.enable(1);
  m.enable(2);
  const size_t from = m.rx.size();
  m.send(encode_sync());
  m.send(encode_sync());
  std::vector<Emcy> e = m.emcys_from(1, from);
  ASSERT_GE(e.size(), 1u);
  EXPECT_EQ(e[0].error_code, kEmcyPositionLimit);
  EXPECT_EQ(e[0].error_register & 0x01, 0x01);
  m.write_ok(1, kObjControlword, 0, kCwFaultReset, 2);
  EXPECT_EQ(m.read(1, 0x1001), 0u);
  e = m.emcys_from(1, from);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[1].error_code, kEmcyNoError);
}

TEST(DriveConformance, SyncWithACounterByteWhileNotConfiguredGivesEmcy8240AndNoTpdo) {
  Master m;
  m.send(encode_nmt(NmtCommand::kStart, 0));
  hal::CanFrame sync = encode_sync();
  sync.dlc = 1;
  sync.data[0] = 1;
  const size_t from = m.rx.size();
  m.send(sync);
  EXPECT_EQ(m.count_id(cob_id(kCobTpdo1, 1), from), 0u);
  std::vector<Emcy> e = m.emcys_from(1, from);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].error_code, 0x8240);
  EXPECT_EQ(e[0].error_register, 0x11);
  // A second mismatch does not repeat the EMCY; a correct SYNC clears the error.
  m.send(sync);
  m.send(encode_sync());
  e = m.emcys_from(1, from);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[1].error_code, kEmcyNoError);
  EXPECT_EQ(m.count_id(cob_id(kCobTpdo1, 1), from), 1u);
}

TEST(DriveConformance, SyncCounterIsAcceptedOnceTheOverflowValueIsConfigured) {
  Master m;
  m.write_ok(1, 0x1019, 0, 10, 1);
  m.write_ok(2, 0x1019, 0, 10, 1);
  EXPECT_EQ(m.sdo(1, true, 0x1019, 0, 1, 1).value, kSdoAbortRange) << "1 is reserved";
  m.send(encode_nmt(NmtCommand::kStart, 0));
  const size_t from = m.rx.size();
  for (uint8_t k = 1; k <= 3; ++k) {
    hal::CanFrame sync = encode_sync();
    sync.dlc = 1;
    sync.data[0] = k;
    m.send(sync);
  }
  EXPECT_EQ(m.count_id(cob_id(kCobTpdo1, 1), from), 3u);
  EXPECT_TRUE(m.emcys_from(1, from).empty());
  m.send(encode_sync());  // now a SYNC without counter is the mismatch
  ASSERT_EQ(m.emcys_from(1, from).size(), 1u);
  EXPECT_EQ(m.emcys_from(1, from)[0].error_code, 0x8240);
}

// ---- lockstep speculation (DriveSim::speculate): the period integrated
// ahead of its SYNC replaces the SYNC's own step only for the same inputs.

// Written out here, not plant::same_bits: the oracle must not share a bug
// with the code under test.
bool bitwise_equal(const plant::TwoLinkPlant::State& a, const plant::TwoLinkPlant::State& b) {
  return std::memcmp(a.q_rad.data(), b.q_rad.data(), sizeof a.q_rad) == 0 &&
         std::memcmp(a.dq_radps.data(), b.dq_radps.data(), sizeof a.dq_radps) == 0 &&
         std::memcmp(&a.t_s, &b.t_s, sizeof a.t_s) == 0;
}

// Two drive sims, one speculating and one not, fed the same frames.
struct SpeculationPair {
  SpeculationPair() {
    drive::DriveConfig off;
    off.speculate = false;
    plain = std::make_unique<Master>(off);
    spec = std::make_unique<Master>();
    spec->speculate = true;
    for (Master* m : {plain.get(), spec.get()}) {
      for (uint8_t n : {1, 2}) m->enable(n);
    }
  }
  void send(const hal::CanFrame& f) {
    plain->send(f);
    spec->send(f);
  }
  // One controller cycle: both RPDO1s (CST torque, enable operation), then
  // the SYNC that ends the period.
  void cycle(int16_t raw1, int16_t raw2) {
    send(encode_rpdo1(1, CommandPdo{raw1, kCwEnableOperation}));
    send(encode_rpdo1(2, CommandPdo{raw2, kCwEnableOperation}));
    send(encode_sync());
  }
  std::unique_ptr<Master> plain, spec;
};

TEST(DriveSpeculation, LockstepTrajectoryWithSpeculationEqualsTheOneWithoutBitForBit) {
  SpeculationPair p;
  constexpr int kCycles = 300;
  for (int k = 0; k < kCycles; ++k) {
    // Torques that change every cycle (a speculation that used the torque
    // of the wrong period would drift from the reference at once).
    p.cycle(static_cast<int16_t>(500 + 37 * (k % 50)), static_cast<int16_t>(-300 + 23 * (k % 40)));
    ASSERT_TRUE(bitwise_equal(p.spec->sim->plant().state(), p.plain->sim->plant().state()))
        << "cycle " << k << ": q1 " << p.spec->sim->plant().state().q_rad[0] << " vs "
        << p.plain->sim->plant().state().q_rad[0];
  }
  EXPECT_GT(p.plain->sim->plant().state().t_s, 0.25) << "the plant ran";
  EXPECT_EQ(p.plain->sim->speculation_hits() + p.plain->sim->speculation_misses(), 0u)
      << "--no-speculate integrates at the SYNC";
  // The first SYNC starts the plant (no step; the speculation after it
  // integrates the first period): every later SYNC takes the speculated
  // period, none integrates itself.
  EXPECT_EQ(p.spec->sim->steps(), static_cast<uint64_t>(kCycles - 1));
  EXPECT_EQ(p.spec->sim->speculation_hits(), static_cast<uint64_t>(kCycles - 1));
  EXPECT_EQ(p.spec->sim->speculation_misses(), 0u);
}

TEST(DriveSpeculation, ATorqueChangedBetweenSpeculationAndSyncIsIntegratedNotTheSpeculatedOne) {
  SpeculationPair p;
  for (int k = 0; k < 5; ++k) p.cycle(2000, -1500);
  ASSERT_GE(p.spec->sim->speculation_hits(), 3u);
  // After the speculation for the next period: drive 1 quick-stops (its
  // applied torque drops to 0) and is enabled again before the SYNC, so
  // that SYNC integrates with the new torque (0 on joint 1), not with the
  // speculated 2000 raw.
  p.send(encode_nmt(NmtCommand::kEnterPreOperational, 1));
  ASSERT_EQ(p.spec->sim->applied_Nm(0), 0.0);
  for (Master* m : {p.plain.get(), p.spec.get()}) {
    m->write_ok(1, kObjControlword, 0, kCwDisableVoltage, 2);
    m->enable(1);
  }
  const uint64_t misses = p.spec->sim->speculation_misses();
  const uint64_t steps = p.spec->sim->steps();
  p.send(encode_sync());
  EXPECT_EQ(p.spec->sim->steps(), steps + 1) << "both enabled again: the SYNC integrates";
  EXPECT_EQ(p.spec->sim->speculation_misses(), misses + 1) << "the speculated period was thrown away";
  EXPECT_TRUE(bitwise_equal(p.spec->sim->plant().state(), p.plain->sim->plant().state()));
  for (int k = 0; k < 20; ++k) {
    p.cycle(1000, 800);
    ASSERT_TRUE(bitwise_equal(p.spec->sim->plant().state(), p.plain->sim->plant().state())) << k;
  }
  EXPECT_EQ(p.spec->sim->speculation_misses(), misses + 1);
}

TEST(DriveSpeculation, RealTimeDrivesDoNotSpeculate) {
  drive::DriveConfig c;
  c.lockstep = false;
  Master m(c);
  m.speculate = true;
  m.enable(1);
  m.enable(2);
  for (int k = 0; k < 5; ++k) {
    m.send(encode_sync());
    EXPECT_FALSE(m.sim->speculate());
  }
  EXPECT_GT(m.sim->steps(), 0u);
  EXPECT_EQ(m.sim->speculation_hits() + m.sim->speculation_misses(), 0u);
}

// Every object of the EDS, over SDO, on both nodes: it exists, its size
// matches DataType, a sub-index past the declared ones aborts, a read-only
// entry refuses a write, a writable entry accepts its default, and the
// value of an entry that is not process data (not PDO-mappable) equals
// DefaultValue after power-on.
TEST(DriveConformance, EveryEdsEntryIsServedWithItsTypeAccessAndDefault) {
  const auto eds = read_eds(FTSMC_DRIVE_EDS);
  ASSERT_FALSE(eds.empty()) << FTSMC_DRIVE_EDS;
  std::vector<uint16_t> listed;
  for (const char* sec : {"MANDATORYOBJECTS", "OPTIONALOBJECTS", "MANUFACTUREROBJECTS"}) {
    auto it = eds.find(sec);
    if (it == eds.end()) continue;
    const int n = std::stoi(it->second.at("SupportedObjects"), nullptr, 0);
    for (int k = 1; k <= n; ++k) {
      const uint32_t idx = static_cast<uint32_t>(std::stoul(it->second.at(std::to_string(k)), nullptr, 0));
      // CiA 306: manufacturer objects are 0x2000..0x5FFF; the others go to
      // Mandatory/Optional.
      const bool mfr = idx >= 0x2000 && idx <= 0x5FFF;
      EXPECT_EQ(std::string(sec) == "MANUFACTUREROBJECTS", mfr) << hex4(idx) << " in " << sec;
      listed.push_back(static_cast<uint16_t>(idx));
    }
  }
  const std::set<uint16_t> have(listed.begin(), listed.end());
  for (uint16_t need : {0x1000, 0x1001, 0x1005, 0x1014, 0x1017, 0x1018, 0x1200, 0x1400, 0x1600,
                        0x1800, 0x1A00, 0x6040, 0x6041, 0x6060, 0x6061, 0x6064, 0x606C, 0x6071,
                        0x6502}) {
    EXPECT_TRUE(have.count(need)) << hex4(need) << " is not listed in the EDS";
  }
  ASSERT_TRUE(eds.count("FILEINFO"));
  for (const char* k : {"CreationDate", "CreationTime", "ModificationDate", "ModificationTime"}) {
    EXPECT_TRUE(eds.at("FILEINFO").count(k)) << "[FileInfo] lacks " << k;
  }

  Master m;
  int checked = 0;
  for (uint8_t node : {1, 2}) {
    for (uint16_t idx : listed) {
      const std::string name = hex4(idx);
      ASSERT_TRUE(eds.count(name)) << "no section [" << name << "]";
      const Section& obj = eds.at(name);
      const uint32_t ot = eds_number(obj.count("ObjectType") ? obj.at("ObjectType") : "0x7", node);
      std::vector<std::pair<uint8_t, const Section*>> subs;
      if (ot == 0x7) {
        subs.push_back({0, &obj});
      } else {
        EXPECT_TRUE(ot == 0x8 || ot == 0x9) << name;
        for (int s = 0; s < 256; ++s) {
          char key[16];
          std::snprintf(key, sizeof key, "%sSUB%X", name.c_str(), s);
          auto it = eds.find(key);
          if (it != eds.end()) subs.push_back({static_cast<uint8_t>(s), &it->second});
        }
        EXPECT_EQ(subs.size(), eds_number(obj.at("SubNumber"), node)) << name;
      }
      uint8_t last_sub = 0;
      for (const auto& [sub, sec] : subs) {
        last_sub = sub;
        const std::string what = name + ":" + std::to_string(sub) + " node " + std::to_string(node);
        const uint32_t dt = eds_number(sec->at("DataType"), node);
        const std::string acc = sec->at("AccessType");
        const bool mappable = sec->count("PDOMapping") && sec->at("PDOMapping") == "1";
        const uint32_t def = eds_number(sec->at("DefaultValue"), node);
        ASSERT_NE(type_size(dt), 0u) << what;
        const SdoMessage r = m.sdo(node, false, idx, sub);
        if (acc == "wo") {
          EXPECT_EQ(r.value, kSdoAbortWriteOnly) << what;
        } else {
          ASSERT_EQ(r.kind, SdoKind::kUpload) << what << " abort 0x" << std::hex << r.value;
          EXPECT_EQ(r.size, type_size(dt)) << what;
          if (!mappable) {
            EXPECT_EQ(r.value, def) << what;
          }
        }
        if (acc == "ro" || acc == "const") {
          EXPECT_EQ(m.sdo(node, true, idx, sub, def, type_size(dt)).value, kSdoAbortReadOnly) << what;
        } else if (!mappable) {
          // Writing the default back is accepted (and changes nothing).
          const SdoMessage w = m.sdo(node, true, idx, sub, def, type_size(dt));
          EXPECT_EQ(w.kind, SdoKind::kDownload) << what << " abort 0x" << std::hex << w.value;
        } else if (idx != kObjControlword) {
          // Process data that is writable (target torque): accepted by SDO too.
          const SdoMessage w = m.sdo(node, true, idx, sub, def, type_size(dt));
          EXPECT_EQ(w.kind, SdoKind::kDownload) << what << " abort 0x" << std::hex << w.value;
        }
        ++checked;
      }
      if (last_sub < 255) {
        const SdoMessage past = m.sdo(node, false, idx, static_cast<uint8_t>(last_sub + 1));
        EXPECT_EQ(past.value, kSdoAbortNoSubindex) << name << ":" << int(last_sub + 1);
      }
    }
  }
  std::printf("checked %d EDS entries over SDO on nodes 1 and 2\n", checked);
  EXPECT_GT(checked, 60);
}

TEST(DriveConformance, EdsMarksControlwordRwStatuswordMappableAnd1016AsArray) {
  const auto eds = read_eds(FTSMC_DRIVE_EDS);
  EXPECT_EQ(eds.at("6040").at("AccessType"), "rw");
  EXPECT_EQ(eds.at("6041").at("PDOMapping"), "1");
  EXPECT_EQ(eds_number(eds.at("1016").at("ObjectType"), 0), 0x8u);
}

// ---- the standard's object descriptions (tests/protocol/cia_objects.txt,
// written by hand from CiA 301 and CiA 402-2, not from the drive's table).
struct SpecEntry {
  uint16_t index = 0;
  uint8_t sub = 0;
  uint32_t object = 0;           // 7 VAR, 8 ARRAY, 9 RECORD
  uint32_t data_type = 0;        // CiA 301 table 44
  std::set<std::string> access;  // the accesses the standard allows
  std::string pdo;               // no / optional / tpdo / rpdo
  std::string source;
};

std::vector<SpecEntry> read_spec(const std::string& path) {
  const std::map<std::string, uint32_t> objects = {{"VAR", 7}, {"ARRAY", 8}, {"RECORD", 9}};
  const std::map<std::string, uint32_t> types = {
      {"INTEGER8", 2}, {"INTEGER16", 3}, {"INTEGER32", 4},
      {"UNSIGNED8", 5}, {"UNSIGNED16", 6}, {"UNSIGNED32", 7}};
  std::ifstream in(path);
  std::vector<SpecEntry> out;
  std::string line;
  while (std::getline(in, line)) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream ls(line);
    std::string idx, sub, obj, type, acc, pdo, src;
    if (!(ls >> idx)) continue;
    if (!(ls >> sub >> obj >> type >> acc >> pdo >> src)) {
      ADD_FAILURE() << "short line in " << path << ": " << line;
      continue;
    }
    SpecEntry e;
    e.index = static_cast<uint16_t>(std::stoul(idx, nullptr, 0));
    e.sub = static_cast<uint8_t>(std::stoul(sub, nullptr, 0));
    EXPECT_TRUE(objects.count(obj) && types.count(type)) << line;
    e.object = objects.count(obj) ? objects.at(obj) : 0;
    e.data_type = types.count(type) ? types.at(type) : 0;
    std::string a;
    for (std::istringstream as(acc); std::getline(as, a, '|');) e.access.insert(a);
    for (const std::string& x : e.access) {
      EXPECT_TRUE(x == "ro" || x == "const" || x == "rw" || x == "wo") << line;
    }
    e.pdo = pdo;
    EXPECT_TRUE(pdo == "no" || pdo == "optional" || pdo == "tpdo" || pdo == "rpdo") << line;
    e.source = src;
    out.push_back(e);
  }
  return out;
}

// The drive against the standard, not against its own table: every entry of
// the EDS that is a CiA 301 or CiA 402 object (0x1000-0x1FFF, 0x6000-0x9FFF)
// is one the list describes, with the object code and data type the standard
// gives, an AccessType the standard allows and PDO mapping only where the
// standard allows it; the PDO mapping objects map only objects the standard
// lets into a PDO of that direction; and over SDO on both nodes a read-only
// object refuses a write (0x06010002) while an object the standard makes
// read-write accepts its present value back.
TEST(DriveConformance, EdsAndSdoServerAgreeWithTheCiaObjectDescriptions) {
  const auto spec = read_spec(FTSMC_CIA_OBJECTS);
  ASSERT_GT(spec.size(), 40u) << FTSMC_CIA_OBJECTS;
  const auto eds = read_eds(FTSMC_DRIVE_EDS);
  ASSERT_FALSE(eds.empty()) << FTSMC_DRIVE_EDS;
  std::map<std::pair<uint16_t, uint8_t>, const SpecEntry*> by_key;
  for (const SpecEntry& e : spec) by_key[{e.index, e.sub}] = &e;

  // The EDS's entries of the standard's index ranges.
  std::map<std::pair<uint16_t, uint8_t>, const Section*> eds_entries;
  std::map<uint16_t, uint32_t> eds_object;
  for (const auto& [name, sec] : eds) {
    if (name.size() < 4 || !std::isxdigit(static_cast<unsigned char>(name[0]))) continue;
    const size_t sub_at = name.find("SUB");
    if (name.size() != 4 && sub_at != 4) continue;
    const uint16_t idx = static_cast<uint16_t>(std::stoul(name.substr(0, 4), nullptr, 16));
    if (!((idx >= 0x1000 && idx <= 0x1FFF) || (idx >= 0x6000 && idx <= 0x9FFF))) continue;
    if (sub_at == std::string::npos) {
      const uint32_t ot = sec.count("ObjectType") ? eds_number(sec.at("ObjectType"), 0) : 7u;
      eds_object[idx] = ot;
      if (ot == 7) eds_entries[{idx, 0}] = &sec;
    } else {
      eds_entries[{idx, static_cast<uint8_t>(std::stoul(name.substr(7), nullptr, 16))}] = &sec;
    }
  }
  for (const auto& [key, sec] : eds_entries) {
    const std::string what = hex4(key.first) + ":" + std::to_string(key.second);
    auto it = by_key.find(key);
    if (it == by_key.end()) {
      ADD_FAILURE() << what << " is in the EDS but not in the list of the standard's objects";
      continue;
    }
    const SpecEntry& s = *it->second;
    EXPECT_EQ(eds_object[key.first], s.object) << what << " object code (" << s.source << ")";
    EXPECT_EQ(eds_number(sec->at("DataType"), 0), s.data_type) << what << " DataType (" << s.source << ")";
    const std::string acc = sec->at("AccessType");
    EXPECT_TRUE(s.access.count(acc)) << what << " AccessType " << acc << " is not one " << s.source
                                     << " allows";
    const bool mappable = sec->count("PDOMapping") && sec->at("PDOMapping") == "1";
    if (mappable) {
      EXPECT_NE(s.pdo, "no") << what << " is PDO-mappable in the EDS; " << s.source << " forbids it";
    }
  }
  for (const SpecEntry& s : spec) {
    EXPECT_TRUE(eds_entries.count({s.index, s.sub}))
        << hex4(s.index) << ":" << int(s.sub) << " of the list is missing from the EDS";
  }

  // What the mapping objects put into each direction of PDO.
  const auto check_mapping = [&](uint16_t map_index, const char* direction) {
    const auto n_it = eds_entries.find({map_index, 0});
    ASSERT_NE(n_it, eds_entries.end()) << hex4(map_index);
    const uint32_t n = eds_number(n_it->second->at("DefaultValue"), 0);
    ASSERT_GT(n, 0u) << hex4(map_index);
    for (uint8_t k = 1; k <= n; ++k) {
      const auto m_it = eds_entries.find({map_index, k});
      ASSERT_NE(m_it, eds_entries.end()) << hex4(map_index) << ":" << int(k);
      const uint32_t v = eds_number(m_it->second->at("DefaultValue"), 0);
      const auto key = std::make_pair(static_cast<uint16_t>(v >> 16), static_cast<uint8_t>((v >> 8) & 0xFF));
      const std::string what = hex4(map_index) + ":" + std::to_string(k) + " maps " + hex4(key.first);
      auto it = by_key.find(key);
      ASSERT_NE(it, by_key.end()) << what << ", which is not in the list";
      const SpecEntry& s = *it->second;
      EXPECT_TRUE(s.pdo == "optional" || s.pdo == direction)
          << what << " into a " << direction << "; " << s.source << " says PDO mapping " << s.pdo;
      EXPECT_EQ(v & 0xFF, 8u * type_size(s.data_type)) << what << ": bit length";
      if (std::string(direction) == "rpdo") {
        EXPECT_TRUE(s.access.count("rw") || s.access.count("wo")) << what << ": not writable";
      }
    }
  };
  check_mapping(0x1600, "rpdo");
  check_mapping(0x1A00, "tpdo");
  check_mapping(0x1A01, "tpdo");

  Master m;
  int checked = 0;
  for (uint8_t node : {1, 2}) {
    for (const SpecEntry& s : spec) {
      const std::string what = hex4(s.index) + ":" + std::to_string(s.sub) + " node " +
                               std::to_string(node) + " (" + s.source + ")";
      const SdoMessage r = m.sdo(node, false, s.index, s.sub);
      ASSERT_EQ(r.kind, SdoKind::kUpload) << what << " abort 0x" << std::hex << r.value;
      EXPECT_EQ(r.size, type_size(s.data_type)) << what;
      const bool may_write = s.access.count("rw") || s.access.count("wo");
      const bool must_write = may_write && !s.access.count("ro") && !s.access.count("const");
      const SdoMessage w = m.sdo(node, true, s.index, s.sub, r.value, type_size(s.data_type));
      if (!may_write) {
        EXPECT_EQ(w.kind, SdoKind::kAbort) << what << ": a read-only object accepted a write";
        EXPECT_EQ(w.value, kSdoAbortReadOnly) << what;
      } else if (must_write) {
        EXPECT_EQ(w.kind, SdoKind::kDownload) << what << ": the standard makes it rw; abort 0x"
                                              << std::hex << w.value;
      } else {
        // The standard leaves the choice: the answer is the one the EDS declares.
        const auto it = eds_entries.find({s.index, s.sub});
        const bool eds_rw = it != eds_entries.end() && it->second->at("AccessType") == "rw";
        EXPECT_EQ(w.kind, eds_rw ? SdoKind::kDownload : SdoKind::kAbort) << what;
      }
      ++checked;
    }
  }
  std::printf("checked %d entries against the CiA 301 / CiA 402 object descriptions\n", checked);
}

// 0x1016:1 and 0x6076 are rw as the standards require, but their values are
// fixed by the drive's flags (the consumed node and timeout) and its motor:
// a write of the present value is accepted, any other aborts 0x06090030
// (value range) and leaves the value as it was.
TEST(DriveConformance, ConsumerHeartbeatAndRatedTorqueAcceptOnlyTheirPresentValue) {
  Master m;
  for (uint8_t node : {1, 2}) {
    for (const auto& [index, sub] : {std::pair<uint16_t, uint8_t>{0x1016, 1}, {kObjRatedTorque, 0}}) {
      const uint32_t now = m.read(node, index, sub);
      EXPECT_EQ(m.sdo(node, true, index, sub, now, 4).kind, SdoKind::kDownload) << hex4(index);
      const SdoMessage w = m.sdo(node, true, index, sub, now + 1, 4);
      EXPECT_EQ(w.kind, SdoKind::kAbort) << hex4(index);
      EXPECT_EQ(w.value, kSdoAbortRange) << hex4(index);
      EXPECT_EQ(m.read(node, index, sub), now) << hex4(index);
    }
  }
}

// The write ranges of the table bound both sides, and an accessor's rule
// (0x1019: 1 reserved; 0x6060: 0 or 10) comes on top: an out-of-range write
// aborts 0x06090030 and leaves the value; the bounds themselves are accepted.
TEST(DriveConformance, SyncOverflowAndModeWritesOutsideTheirValuesAbortWithValueRange) {
  Master m;
  for (uint32_t bad : {1u, 241u, 255u}) {
    EXPECT_EQ(m.sdo(1, true, 0x1019, 0, bad, 1).value, kSdoAbortRange) << bad;
    EXPECT_EQ(m.read(1, 0x1019, 0), 0u) << bad;
  }
  m.write_ok(1, 0x1019, 0, 240, 1);
  EXPECT_EQ(m.read(1, 0x1019, 0), 240u);
  m.write_ok(1, 0x1019, 0, 2, 1);
  EXPECT_EQ(m.read(1, 0x1019, 0), 2u);
  for (uint32_t bad : {0xFFu /* -1 */, 0x80u /* -128 */, 5u, 11u}) {
    EXPECT_EQ(m.sdo(2, true, kObjModesOfOperation, 0, bad, 1).value, kSdoAbortRange) << bad;
    EXPECT_EQ(m.read(2, kObjModesDisplay, 0), 0u) << bad;
  }
  m.write_ok(2, kObjModesOfOperation, 0, 10, 1);
  EXPECT_EQ(m.read(2, kObjModesDisplay, 0), 10u);
}

#include "eds.hpp"

// One source of truth: the checked-in EDS is what the generator writes from
// the object dictionary table (regenerate with --target update-eds).
TEST(DriveEds, FileOnDiskIsTheGeneratorOutput) {
  std::ifstream in(FTSMC_DRIVE_EDS, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string disk = ss.str();
  const std::string gen = drive::generate_eds();
  EXPECT_EQ(disk, gen) << "host_sim/drive_sim/ftsmc-drive.eds is stale: run "
                          "cmake --build build/default --target update-eds";
}

#include "ftsmc/task/controller_od.hpp"
#include "ftsmc/control_task.hpp"

TEST(ControllerEds, FileOnDiskIsTheGeneratorOutput) {
  std::ifstream in(FTSMC_CONTROLLER_EDS, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), drive::generate_eds(drive::controller_eds_device()))
      << "host_sim/controller/ftsmc-controller.eds is stale: run "
         "cmake --build build/default --target update-eds";
}

namespace {
// Field `sub` of a frame mapped by `mapping` (table entries), little-endian,
// sign-extended when the mapped object is signed.
int64_t mapped_field(const hal::CanFrame& f, uint16_t mapping, uint8_t sub) {
  namespace c = task::od;
  uint32_t off = 0;
  for (const auto& e : c::kDictionary) {
    if (e.index != mapping || e.sub == 0) continue;
    const uint32_t m = e.default_value;
    const uint32_t bits = m & 0xFFu;
    if (e.sub == sub) {
      uint64_t v = 0;
      for (uint32_t b = 0; b < bits / 8; ++b) v |= uint64_t{f.data[off / 8 + b]} << (8 * b);
      const c::Entry* obj = nullptr;
      for (const auto& o : c::kDictionary) {
        if (o.index == (m >> 16) && o.sub == ((m >> 8) & 0xFFu)) obj = &o;
      }
      EXPECT_NE(obj, nullptr) << std::hex << m;
      EXPECT_EQ(drive::od::size_of(obj->type) * 8u, bits) << std::hex << m;
      const bool sgn = obj->type == drive::od::DataType::kInteger16 ||
                       obj->type == drive::od::DataType::kInteger8 ||
                       obj->type == drive::od::DataType::kInteger32;
      if (sgn && (v >> (bits - 1)) & 1u) return static_cast<int64_t>(v) - (int64_t{1} << bits);
      return static_cast<int64_t>(v);
    }
    off += bits;
  }
  ADD_FAILURE() << "no sub " << int(sub) << " in 0x" << std::hex << mapping;
  return 0;
}
}  // namespace

// The EDS's telemetry mapping describes the frames the control task sends:
// decode encoded frames through the table and get the values back.
TEST(ControllerEds, TelemetryMappingDescribesTheFramesTheTaskSends) {
  namespace c = task::od;
  const ControlConfig cfg;
  task::TelemetryCycle t;
  t.phase = law::Phase::kTvsmc;
  t.s = Vec2{-1.234f, 0.5f};
  t.time_to_tf_s = 2.5f;
  t.bus = hal::BusState::kErrorPassive;
  t.motion_state = static_cast<uint8_t>(motion::MotionState::kFollowing);
  const hal::CanFrame f1 = task::encode_telemetry_cycle(cfg.own_node_id, t);
  EXPECT_EQ(f1.id, 0x1FFu);
  uint32_t bits = 0;
  for (const auto& e : c::kDictionary) {
    if (e.index == 0x1A02 && e.sub != 0) bits += e.default_value & 0xFFu;
    if (e.index == 0x1802 && e.sub == 1) {
      EXPECT_EQ(e.default_value + cfg.own_node_id, f1.id);
    }
    if (e.index == 0x1803 && e.sub == 1) {
      EXPECT_EQ(e.default_value + cfg.own_node_id, task::encode_telemetry_status(cfg.own_node_id, {}).id);
    }
  }
  EXPECT_EQ(bits, f1.dlc * 8u);
  EXPECT_EQ(mapped_field(f1, 0x1A02, 1), 2);
  EXPECT_EQ(mapped_field(f1, 0x1A02, 2), -1234);
  EXPECT_EQ(mapped_field(f1, 0x1A02, 3), 500);
  EXPECT_EQ(mapped_field(f1, 0x1A02, 4), 2500);
  EXPECT_EQ(mapped_field(f1, 0x1A02, 5), 2 | 7 << 4);  // bus state | motion state << 4
  task::TelemetryStatus st;
  st.fault_code = 16;
  st.fault_node = 2;
  st.feedback_age_us = 1234;
  st.late_cycles = 70000;  // saturates
  st.incomplete_cycles = 7;
  const hal::CanFrame f2 = task::encode_telemetry_status(cfg.own_node_id, st);
  EXPECT_EQ(mapped_field(f2, 0x1A03, 1), 16);
  EXPECT_EQ(mapped_field(f2, 0x1A03, 2), 2);
  EXPECT_EQ(mapped_field(f2, 0x1A03, 3), 1234);
  EXPECT_EQ(mapped_field(f2, 0x1A03, 4), 65535);
  EXPECT_EQ(mapped_field(f2, 0x1A03, 5), 7);
  // The waypoint RPDO (RPDO5): its COB-ID and mapping describe the frame
  // the codec reads.
  const hal::CanFrame w = encode_waypoint_rpdo(cfg.own_node_id, WaypointPdo{123456789u, {-32768, 4096}});
  uint32_t wbits = 0;
  for (const auto& e : c::kDictionary) {
    if (e.index == 0x1604 && e.sub != 0) wbits += e.default_value & 0xFFu;
    if (e.index == 0x1404 && e.sub == 1) {
      EXPECT_TRUE(e.node_relative);
      EXPECT_EQ(e.default_value + cfg.own_node_id, w.id);
    }
  }
  EXPECT_EQ(wbits, w.dlc * 8u);
  EXPECT_EQ(mapped_field(w, 0x1604, 1), 123456789);
  EXPECT_EQ(mapped_field(w, 0x1604, 2), -32768);
  EXPECT_EQ(mapped_field(w, 0x1604, 3), 4096);
  // The configuration values the EDS states are the controller's defaults.
  const auto def = [](uint16_t index, uint8_t sub) {
    const c::Entry* e = c::kDictionary.find(index, sub);
    EXPECT_NE(e, nullptr) << hex4(index) << ":" << int(sub);
    return e ? drive::od::default_for(*e, 0) : 0xDEADBEEFu;
  };
  EXPECT_EQ(def(0x1017, 0), cfg.heartbeat_period_ms);
  EXPECT_EQ(def(0x1016, 1), uint32_t{cfg.node_id[0]} << 16 | cfg.heartbeat_timeout_ms);
  EXPECT_EQ(def(0x1016, 2), uint32_t{cfg.node_id[1]} << 16 | cfg.heartbeat_timeout_ms);
  EXPECT_EQ(def(0x1400, 1), kCobTpdo1 + cfg.node_id[0]);
  EXPECT_EQ(def(0x1401, 1), kCobTpdo1 + cfg.node_id[1]);
  EXPECT_EQ(def(0x1402, 1), kCobTpdo2 + cfg.node_id[0]);
  EXPECT_EQ(def(0x1403, 1), kCobTpdo2 + cfg.node_id[1]);
  EXPECT_EQ(def(0x1800, 1), kCobRpdo1 + cfg.node_id[0]);
  EXPECT_EQ(def(0x1801, 1), kCobRpdo1 + cfg.node_id[1]);
  EXPECT_EQ(def(0x1006, 0), 1000000u / cfg.rate_hz);
  EXPECT_EQ(def(0x1802, 2), cfg.telemetry_divider);
  EXPECT_EQ(def(0x1803, 2), cfg.telemetry_divider);
  EXPECT_EQ(def(0x2110, 0), cfg.telemetry_divider);
}

// The docs' object table (docs/hil.md, "Drive (ftsmc-drive.eds): objects")
// is checked against the object dictionary table: every index it names
// exists with the access it states (of sub 0 for a VAR, sub 1 for an
// ARRAY/RECORD) and "mappable" exactly when the entry is PDO-mappable, and
// every index of the dictionary has a row.
TEST(DriveDocs, ObjectTableMatchesTheObjectDictionary) {
  std::ifstream in(FTSMC_DOCS_HIL);
  ASSERT_TRUE(in.good()) << FTSMC_DOCS_HIL;
  std::string line;
  bool in_table = false;
  std::set<uint16_t> documented;
  int rows = 0;
  const auto split = [](const std::string& s, const std::string& sep) {
    std::vector<std::string> out;
    size_t a = 0;
    for (size_t b; (b = s.find(sep, a)) != std::string::npos; a = b + sep.size()) out.push_back(s.substr(a, b - a));
    out.push_back(s.substr(a));
    return out;
  };
  const auto trim = [](std::string s) {
    while (!s.empty() && s.front() == ' ') s.erase(0, 1);
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
  };
  while (std::getline(in, line)) {
    if (line.rfind("### Drive (ftsmc-drive.eds): objects", 0) == 0) in_table = true;
    else if (in_table && line.rfind("###", 0) == 0) break;
    if (!in_table || line.rfind("| 0x", 0) != 0) continue;
    const std::vector<std::string> cells = split(line, "|");
    ASSERT_GE(cells.size(), 5u) << line;
    const std::vector<std::string> idx = split(trim(cells[1]), " / ");
    std::string acc_cell = trim(cells[3]);
    const bool mappable = acc_cell.find("mappable") != std::string::npos;
    acc_cell = acc_cell.substr(0, acc_cell.find(','));
    std::vector<std::string> acc = split(acc_cell, " / ");
    ++rows;
    for (size_t k = 0; k < idx.size(); ++k) {
      const uint16_t index = static_cast<uint16_t>(std::stoul(idx[k], nullptr, 16));
      documented.insert(index);
      const drive::od::Entry* e = drive::od::find(index, 0);
      ASSERT_NE(e, nullptr) << "docs name 0x" << hex4(index) << ", not in the dictionary";
      if (e->object != drive::od::ObjectCode::kVar) e = drive::od::find(index, 1);
      ASSERT_NE(e, nullptr) << hex4(index);
      const std::string want = trim(acc.size() == idx.size() ? acc[k] : acc[0]);
      EXPECT_EQ(want, drive::od::to_eds(e->access)) << "0x" << hex4(index) << ": " << line;
      EXPECT_EQ(mappable, e->pdo_mappable) << "0x" << hex4(index) << ": " << line;
    }
  }
  EXPECT_GT(rows, 10);
  for (const auto& e : drive::od::kTable) {
    EXPECT_TRUE(documented.count(e.index)) << "0x" << hex4(e.index) << " has no row in docs/hil.md";
  }
}
