// Every watchdog and timeout of the drives (DriveConfig{}) and of the
// controller (ControlConfig{}) at its shipped default, with the periods the
// mains derive from them (ftsmc-drive-sim: 0x1006 = sync_period_us_for(rate);
// ftsmc-controller: period = 1e6 / rate_hz), over an in-memory bus with a
// manual clock. Each test bounds the reaction from both sides and names the
// watchdog that tripped (EMCY code and reason byte, or fault code and
// detail).
//
// Timing: the bus delivers a frame at the next poll of its receiver, and
// every participant polls once per scheduling round of kStepUs (see
// Rig::step): a frame sent in a round is received in the same round by a
// participant that polls after the sender, and in the next one otherwise.
// Every check below compares `now - t_last > timeout` at each poll, so it
// fires at the first poll after t_last + timeout: in (timeout, timeout +
// kStepUs]. That interval is the bound; where a reaction is a count of
// periods on the tick grid (kStepUs divides the period) it is exact.
//
// The expected values are literals on purpose: they are the documented
// defaults (docs/faults.md, the mains' --help), so a changed default
// fails here instead of moving the expectation with it.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "drive_core.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/loopback_can.hpp"
#include "task_rig.hpp"

using namespace ftsmc;
using namespace ftsmc::canopen;

namespace {

constexpr uint64_t kStepUs = 10;  // one scheduling round

using Bus = task_rig::RigBus;
using DrivePort = task_rig::DropPort;

struct Recorder {
  const hal::ManualClock* clock = nullptr;
  std::vector<CycleRecord> cycles;
  FaultReport fault;
  uint64_t fault_us = 0;  // clock when the fault latched
  void on_cycle(const CycleRecord& r) { cycles.push_back(r); }
  void on_state(TaskState) {}
  void on_fault(const FaultReport& f) {
    fault = f;
    fault_us = clock->now_us();
  }
  void on_note(const char*, uint8_t, uint32_t) {}
};

using Task = ControlTask<Bus::Port, hal::ManualClock, Recorder>;

// A frame seen on the tap, with the clock of the round it was sent in (the
// tap reads after the controller, before the drives, so this is also the
// time at which the drives or the controller process it; see step()).
struct Seen {
  hal::CanFrame f;
  uint64_t t_us;
};

// The drives' configuration as ftsmc-drive-sim builds it from its defaults
// (no flag given but the mode).
drive::DriveConfig shipped_drives(bool lockstep) {
  drive::DriveConfig d;
  d.lockstep = lockstep;
  d.sync_period_us = drive::sync_period_us_for(d.rate_hz);
  return d;
}

ControlConfig shipped_controller(bool lockstep) {
  ControlConfig c;
  c.lockstep = lockstep;
  return c;
}

struct Rig {
  Rig(ControlConfig c, drive::DriveConfig d, bool with_drives = true) : cfg(c) {
    obs.clock = &clock;
    task = std::make_unique<Task>(bus.port(0), clock, cfg, ref, obs);
    if (with_drives) {
      drive_port = std::make_unique<DrivePort>(bus.port(1));
      drives = std::make_unique<drive::DriveSim>(*drive_port, d);
      drives->power_on(clock.now_us());
    }
    task->start();
  }
  void read_tap() {
    hal::CanFrame f;
    while (bus.port(2).receive(f) == hal::CanStatus::kOk) {
      tapped.push_back({f, clock.now_us()});
      if (on_tap) on_tap(f);
    }
  }
  // One round: controller (if alive), tap, drives (if alive); then kStepUs pass.
  void step() {
    if (task) task->poll();
    read_tap();
    if (drives && drives_alive) drives->poll(clock.now_us());
    clock.advance_us(kStepUs);
  }
  bool run_until(const std::function<bool()>& pred, uint64_t max_us) {
    return task_rig::run_until(clock, [this] { step(); }, pred, max_us);
  }
  bool both_enabled() const {
    return drives->state(0) == DriveState::kOperationEnabled &&
           drives->state(1) == DriveState::kOperationEnabled;
  }
  bool none_enabled() const {
    return drives->state(0) != DriveState::kOperationEnabled &&
           drives->state(1) != DriveState::kOperationEnabled;
  }
  // The last frame on the tap with this id, or nullptr.
  const Seen* last(uint32_t id) const {
    for (auto it = tapped.rbegin(); it != tapped.rend(); ++it)
      if (it->f.id == id) return &*it;
    return nullptr;
  }
  // EMCYs on the tap from index `from` on: (node, frame, time).
  std::vector<std::pair<uint8_t, Emcy>> emcys(size_t from) const {
    std::vector<std::pair<uint8_t, Emcy>> out;
    for (size_t n = from; n < tapped.size(); ++n) {
      uint8_t node = 0;
      Emcy e;
      if (decode_emcy(tapped[n].f, node, e) == DecodeStatus::kOk) out.emplace_back(node, e);
    }
    return out;
  }

  ControlConfig cfg;
  Bus bus;
  hal::ManualClock clock;
  PaperReference ref;
  Recorder obs;
  std::unique_ptr<Task> task;
  std::unique_ptr<DrivePort> drive_port;
  std::unique_ptr<drive::DriveSim> drives;
  bool drives_alive = true;
  std::vector<Seen> tapped;
  std::function<void(const hal::CanFrame&)> on_tap;
};

// Exactly one EMCY per drive since tap index `from`, each with this code and
// reason byte (manufacturer byte 1, drive_core.cpp).
void expect_one_emcy_per_drive(const Rig& r, size_t from, uint16_t code, uint8_t reason) {
  int n[2] = {0, 0};
  for (const auto& [node, e] : r.emcys(from)) {
    ASSERT_TRUE(node == 1 || node == 2) << "EMCY of node " << int(node);
    EXPECT_EQ(e.error_code, code) << "node " << int(node) << ": EMCY 0x" << std::hex << e.error_code;
    EXPECT_EQ(e.manufacturer[1], reason) << "node " << int(node) << ": reason byte";
    ++n[node - 1];
  }
  EXPECT_EQ(n[0], 1);
  EXPECT_EQ(n[1], 1);
}

// Runs the drives alone (the controller is gone), the tap read each round,
// until both have left operation enabled or max_us passed. Returns the clock
// of the round in which each drive had (0: it had not). `each_round` runs
// before the drives poll (a test playing part of the controller sends from
// there).
struct Stops {
  uint64_t us[2] = {0, 0};
  bool both() const { return us[0] != 0 && us[1] != 0; }
};
Stops run_drives_until_both_stop(Rig& r, uint64_t max_us, const std::function<void()>& each_round = {}) {
  Stops s;
  const uint64_t end = r.clock.now_us() + max_us;
  while (r.clock.now_us() < end && !s.both()) {
    if (each_round) each_round();
    r.read_tap();
    r.drives->poll(r.clock.now_us());
    for (int i = 0; i < 2; ++i)
      if (s.us[i] == 0 && r.drives->state(i) != DriveState::kOperationEnabled) s.us[i] = r.clock.now_us();
    r.clock.advance_us(kStepUs);
  }
  r.read_tap();  // what the drives sent in the last round (their EMCYs)
  return s;
}

}  // namespace

// ---- the drives -------------------------------------------------------------

TEST(ShippedTimeouts, TheDriveSimDerivesThePowerOnSyncPeriodFromItsDefaultRate) {
  // ftsmc-drive-sim sets 0x1006 from --rate-hz; at the default rate that is
  // the power-on default, and the controller's default rate is the same.
  const drive::DriveConfig d;
  EXPECT_EQ(drive::sync_period_us_for(d.rate_hz), d.sync_period_us);
  EXPECT_EQ(d.rate_hz, static_cast<double>(ControlConfig{}.rate_hz));
  EXPECT_EQ(drive::sync_period_us_for(2000.0), 500u);
  EXPECT_EQ(drive::sync_period_us_for(3000.0), 333u);  // rounded to the microsecond
}

TEST(ShippedTimeouts, DeadControllerIsQuickStoppedByTheSyncWatchdogFivePeriodsAfterItsLastSync) {
  // Defaults: 0x1006 = 1000 us, 5 periods. The controller dies (SYNC, RPDO
  // and heartbeat stop together): the drives quick-stop in (5000, 5000 +
  // kStepUs] us after the last SYNC they processed, with EMCY 0x8100 reason
  // 7, long before the RPDO time watchdog (500 ms) or the heartbeat (1 s).
  Rig r(shipped_controller(false), shipped_drives(false));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 3'000'000));
  ASSERT_TRUE(r.both_enabled());
  r.task.reset();
  const size_t from = r.tapped.size();
  const Seen* sync = r.last(kCobSync);
  ASSERT_NE(sync, nullptr);
  const uint64_t last_sync_us = sync->t_us;
  const Stops stop = run_drives_until_both_stop(r, 1'000'000);
  ASSERT_TRUE(stop.both()) << "no quick stop within 1 s";
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(stop.us[i] - last_sync_us, 5'000u) << "node " << i + 1;
    EXPECT_LE(stop.us[i] - last_sync_us, 5'000u + kStepUs) << "node " << i + 1;
  }
  expect_one_emcy_per_drive(r, from, kEmcyCommunication, 7);
  EXPECT_EQ(r.drives->applied_Nm(0), 0.0);
  EXPECT_EQ(r.drives->applied_Nm(1), 0.0);
}

TEST(ShippedTimeouts, CommandWatchdogHoldsThroughNineSyncsWithoutRpdoAndQuickStopsAtTheTenth) {
  // Defaults: watchdog_syncs = 10. The controller is gone and the tap sends
  // SYNCs on the 1 ms grid (the SYNC watchdog stays fed). The controller's
  // last RPDO1s came after its last SYNC, so the first tap SYNC applies them;
  // from the second on, each SYNC is one without an RPDO1: enabled through
  // the 9th such, quick-stopped at the 10th (EMCY 0x8250 reason 1).
  Rig r(shipped_controller(false), shipped_drives(false));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 3'000'000));
  r.task.reset();
  size_t last_sync = 0, last_rpdo = 0;
  for (size_t n = 0; n < r.tapped.size(); ++n) {
    if (r.tapped[n].f.id == kCobSync) last_sync = n;
    if (canopen::function_code(r.tapped[n].f.id) == kCobRpdo1) last_rpdo = n;
  }
  ASSERT_GT(last_rpdo, last_sync) << "the controller's last RPDO1s must be pending at the drives";
  const size_t from = r.tapped.size();
  for (int k = 0; k <= 10; ++k) {  // k = SYNCs without an RPDO1 so far
    ASSERT_EQ(r.bus.port(2).send(encode_sync()), hal::CanStatus::kOk);
    r.drives->poll(r.clock.now_us());
    r.clock.advance_us(1000);
    if (k < 10) {
      ASSERT_TRUE(r.both_enabled()) << "tripped after " << k << " SYNCs without RPDO1";
    } else {
      EXPECT_TRUE(r.none_enabled()) << "still enabled after 10 SYNCs without RPDO1";
    }
  }
  r.read_tap();
  expect_one_emcy_per_drive(r, from, kEmcyRpdoTimeout, 1);
  EXPECT_EQ(r.drives->applied_Nm(0), 0.0);
  EXPECT_EQ(r.drives->applied_Nm(1), 0.0);
}

TEST(ShippedTimeouts, RpdoTimeWatchdogQuickStops500MsAfterTheLastRpdoWhenNoSyncCounts) {
  // Defaults: watchdog_ms = 500. With no SYNC watchdog (lockstep: SYNC has no
  // period there; the same holds for 0x1006 = 0) a dead controller is caught
  // by the time watchdog: (500, 500 + kStepUs/1000] ms after the last RPDO1
  // each drive received, EMCY 0x8250 reason 2; the heartbeat (1 s after the
  // last one, at most 50 ms before the kill) comes later.
  Rig r(shipped_controller(true), shipped_drives(true));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 5'000'000));
  r.task.reset();
  const size_t from = r.tapped.size();
  uint64_t last_rpdo_us[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const Seen* s = r.last(kCobRpdo1 + r.cfg.node_id[i]);
    ASSERT_NE(s, nullptr);
    last_rpdo_us[i] = s->t_us;
  }
  const Stops stop = run_drives_until_both_stop(r, 2'000'000);
  ASSERT_TRUE(stop.both()) << "no quick stop within 2 s";
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(stop.us[i] - last_rpdo_us[i], 500'000u) << "node " << i + 1;
    EXPECT_LE(stop.us[i] - last_rpdo_us[i], 500'000u + kStepUs) << "node " << i + 1;
  }
  expect_one_emcy_per_drive(r, from, kEmcyRpdoTimeout, 2);
}

TEST(ShippedTimeouts, ControllerHeartbeatLossQuickStopsTheDrives1000MsAfterTheLastHeartbeat) {
  // Defaults: 0x1016 consumer time 1000 ms. The controller's heartbeat stops
  // while SYNC and RPDO1 go on (the tap plays the controller on the 1 ms
  // grid, holding its last torques): (1000, 1000 + kStepUs/1000] ms after the
  // last heartbeat, EMCY 0x8130 reason 3, and not before (SYNC and both
  // command watchdogs stay fed).
  Rig r(shipped_controller(false), shipped_drives(false));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 3'000'000));
  r.task.reset();
  r.read_tap();
  const Seen* hb = r.last(kCobHeartbeat + r.cfg.own_node_id);
  ASSERT_NE(hb, nullptr);
  const uint64_t last_hb_us = hb->t_us;
  CommandPdo hold[2];
  for (int i = 0; i < 2; ++i) {
    const Seen* s = r.last(kCobRpdo1 + r.cfg.node_id[i]);
    ASSERT_NE(s, nullptr);
    ASSERT_EQ(decode_rpdo1(s->f, r.cfg.node_id[i], hold[i]), DecodeStatus::kOk);
    ASSERT_EQ(hold[i].controlword, kCwEnableOperation);
  }
  const size_t from = r.tapped.size();
  uint64_t next_sync_us = r.last(kCobSync)->t_us + 1000;
  bool rpdo_due = false;
  auto play_controller = [&] {
    if (rpdo_due) {  // the round after the SYNC: the drives have sampled
      for (int i = 0; i < 2; ++i) r.bus.port(2).send(encode_rpdo1(r.cfg.node_id[i], hold[i]));
      rpdo_due = false;
    }
    if (r.clock.now_us() >= next_sync_us) {
      r.bus.port(2).send(encode_sync());
      next_sync_us += 1000;
      rpdo_due = true;
    }
  };
  const Stops stop = run_drives_until_both_stop(r, 3'000'000, play_controller);
  ASSERT_TRUE(stop.both()) << "no quick stop within 3 s";
  for (int i = 0; i < 2; ++i) {
    EXPECT_GT(stop.us[i] - last_hb_us, 1'000'000u) << "node " << i + 1;
    EXPECT_LE(stop.us[i] - last_hb_us, 1'000'000u + kStepUs) << "node " << i + 1;
  }
  expect_one_emcy_per_drive(r, from, kEmcyHeartbeatLost, 3);
}

// ---- the controller ---------------------------------------------------------

TEST(ShippedTimeouts, BootTimeoutIs3000MsWithADriveThatNeverBoots) {
  // Defaults: boot_timeout_ms = 3000, from start() (clock 0): the fault
  // latches in (3000, 3000 + kStepUs/1000] ms, naming the missing node.
  drive::DriveConfig d = shipped_drives(false);
  d.node_id[1] = 3;  // node 2 never answers
  Rig r(shipped_controller(false), d);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 10'000'000));
  EXPECT_EQ(r.obs.fault.fault, TaskFault::kBootTimeout);
  EXPECT_EQ(r.obs.fault.node, 2);
  EXPECT_GT(r.obs.fault_us, 3'000'000u);
  EXPECT_LE(r.obs.fault_us, 3'000'000u + kStepUs);
}

TEST(ShippedTimeouts, SdoTimeoutIs500MsAfterTheUnansweredRequestAndNamesTheObject) {
  // Defaults: sdo_timeout_ms = 500. Both drives boot (the tap answers the NMT
  // reset with their boot-ups) and nobody answers the first SDO request
  // (0x6060 to node 1): sdo_timeout (3) in (500, 500 + kStepUs/1000] ms after
  // the request went out.
  Rig r(shipped_controller(false), {}, /*with_drives=*/false);
  uint64_t request_us = 0;
  r.on_tap = [&](const hal::CanFrame& f) {
    NmtCommand cmd{};
    uint8_t node = 0;
    if (decode_nmt(f, cmd, node) == DecodeStatus::kOk && cmd == NmtCommand::kResetCommunication) {
      r.bus.port(2).send(encode_heartbeat(1, NmtState::kBootUp));
      r.bus.port(2).send(encode_heartbeat(2, NmtState::kBootUp));
    }
    if (f.id == kCobSdoRx + 1 && request_us == 0) request_us = r.clock.now_us();
  };
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 10'000'000));
  ASSERT_NE(request_us, 0u) << "no SDO request";
  EXPECT_EQ(r.obs.fault.fault, TaskFault::kSdoTimeout);
  EXPECT_EQ(r.obs.fault.node, 1);
  EXPECT_EQ(r.obs.fault.detail, kObjModesOfOperation);
  EXPECT_GT(r.obs.fault_us - request_us, 500'000u);
  EXPECT_LE(r.obs.fault_us - request_us, 500'000u + kStepUs);
}

TEST(ShippedTimeouts, DriveHeartbeatLossLatches1000MsAfterTheDrivesLastHeartbeat) {
  // Defaults: heartbeat_timeout_ms = 1000. Node 1's heartbeats are lost on
  // the wire from cycle 150 on, everything else flows: heartbeat_lost (8) of
  // node 1 in (1000, 1000 + kStepUs/1000] ms after its last heartbeat, with
  // the age (ms) as detail, and not before (the miss limit never counts).
  // The consumer timer restarts when the cyclic phase begins, so the last
  // heartbeat must come after that (one per 100 ms: cycle 150 is late enough).
  Rig r(shipped_controller(false), shipped_drives(false));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 150; }, 3'000'000));
  r.drive_port->drop_id = kCobHeartbeat + 1;
  const Seen* hb = r.last(kCobHeartbeat + 1);
  ASSERT_NE(hb, nullptr);
  const uint64_t last_hb_us = hb->t_us;
  ASSERT_GT(last_hb_us, r.obs.cycles.front().sync_us);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 3'000'000));
  EXPECT_EQ(r.obs.fault.fault, TaskFault::kHeartbeatLost);
  EXPECT_EQ(r.obs.fault.node, 1);
  EXPECT_EQ(r.obs.fault.detail, 1000u);
  EXPECT_GT(r.obs.fault_us - last_hb_us, 1'000'000u);
  EXPECT_LE(r.obs.fault_us - last_hb_us, 1'000'000u + kStepUs);
}

TEST(ShippedTimeouts, MissLimitLatchesFeedbackMissingAtTheTickThatClosesTheTwentiethSilentCycle) {
  // Defaults: feedback_miss_limit = 20, real time at 1 kHz. The drives die
  // right after answering cycle k: cycles k+1 .. k+20 get no TPDO1, cycle
  // k+j is closed as missed at tick k+j+1, so the fault latches at tick
  // k+21 = exactly 21 periods after SYNC k (kStepUs divides the period), with
  // 20 SYNCs on the bus after the drives' last TPDO1 and none at that tick.
  Rig r(shipped_controller(false), shipped_drives(false));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 100; }, 3'000'000));
  r.drives_alive = false;
  const uint64_t sync_k_us = r.obs.cycles.back().sync_us;
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 3'000'000));
  EXPECT_EQ(r.obs.fault.fault, TaskFault::kFeedbackMissing);
  EXPECT_EQ(r.obs.fault.node, 1);
  EXPECT_EQ(r.obs.fault.detail, 20u);
  EXPECT_EQ(r.obs.fault_us - sync_k_us, 21'000u);
  size_t last_tpdo = 0;
  for (size_t n = 0; n < r.tapped.size(); ++n)
    if (canopen::function_code(r.tapped[n].f.id) == kCobTpdo1) last_tpdo = n;
  size_t syncs = 0;
  for (size_t n = last_tpdo + 1; n < r.tapped.size(); ++n)
    if (r.tapped[n].f.id == kCobSync && r.tapped[n].t_us < r.obs.fault_us) ++syncs;
  EXPECT_EQ(syncs, 20u);
}

TEST(ShippedTimeouts, LockstepFeedbackTimeoutWaits200MsPerCycleAndLatchesAfterTwentyCycles) {
  // Defaults: lockstep_feedback_timeout_ms = 200, feedback_miss_limit = 20.
  // Node 1's TPDO1s are lost on the wire after cycle k (its heartbeats go
  // on: a dead drive would be heartbeat_lost after 1 s, before the 4 s the
  // miss limit takes in lockstep). SYNC k+1 waits until the first poll more
  // than 200 ms later (200 ms + one round), then the next SYNC goes out, and
  // the 20th such wait latches feedback_missing of node 1: 20 x (200 ms,
  // 200 ms + kStepUs] after SYNC k+1.
  Rig r(shipped_controller(true), shipped_drives(true));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 100; }, 5'000'000));
  r.drive_port->drop_id = kCobTpdo1 + 1;
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 10'000'000));
  // SYNC k+1: the first SYNC after node 1's last TPDO1.
  size_t last_tpdo = 0;
  for (size_t n = 0; n < r.tapped.size(); ++n)
    if (r.tapped[n].f.id == kCobTpdo1 + 1) last_tpdo = n;
  uint64_t first_silent_sync_us = 0;
  size_t syncs = 0;
  for (size_t n = last_tpdo + 1; n < r.tapped.size(); ++n) {
    if (r.tapped[n].f.id != kCobSync || r.tapped[n].t_us >= r.obs.fault_us) continue;
    if (first_silent_sync_us == 0) first_silent_sync_us = r.tapped[n].t_us;
    ++syncs;
  }
  ASSERT_NE(first_silent_sync_us, 0u);
  EXPECT_EQ(r.obs.fault.fault, TaskFault::kFeedbackMissing);
  EXPECT_EQ(r.obs.fault.node, 1);
  EXPECT_EQ(r.obs.fault.detail, 20u);
  EXPECT_EQ(syncs, 20u);
  EXPECT_GT(r.obs.fault_us - first_silent_sync_us, 20u * 200'000u);
  EXPECT_LE(r.obs.fault_us - first_silent_sync_us, 20u * (200'000u + kStepUs));
}

TEST(ShippedTimeouts, InLockstepADeadDriveIsHeartbeatLostAfter1000MsBeforeTheMissLimitCounts) {
  // With both defaults in lockstep the heartbeat consumer (1000 ms) comes
  // before 20 feedback timeouts of 200 ms (4 s): a drive process that dies
  // is heartbeat_lost, (1000, 1000 + kStepUs/1000] ms after the later of its
  // last heartbeat and the start of the cyclic phase (the consumer timers
  // restart there, at the first SYNC).
  Rig r(shipped_controller(true), shipped_drives(true));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 100; }, 5'000'000));
  r.drives_alive = false;
  r.step();  // the tap reads what the drives sent in their last round
  const uint64_t first_sync_us = r.obs.cycles.front().sync_us;
  uint64_t since_us[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    const Seen* hb = r.last(kCobHeartbeat + r.cfg.node_id[i]);
    ASSERT_NE(hb, nullptr);
    since_us[i] = std::max(hb->t_us, first_sync_us);
  }
  const int first = since_us[0] <= since_us[1] ? 0 : 1;
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 10'000'000));
  EXPECT_EQ(r.obs.fault.fault, TaskFault::kHeartbeatLost);
  EXPECT_EQ(r.obs.fault.node, r.cfg.node_id[first]);
  EXPECT_GT(r.obs.fault_us - since_us[first], 1'000'000u);
  EXPECT_LE(r.obs.fault_us - since_us[first], 1'000'000u + kStepUs);
}

TEST(ShippedTimeouts, EnableTimeoutIs3000MsAfterTheWalkStartsWithADriveThatStaysFaulted) {
  // Defaults: enable_timeout_ms = 3000, counted from the drive's first setup
  // request (0x6060 written to it). The tap plays both drives: boot-ups on
  // NMT reset, every SDO write confirmed, 0x6061 read as cyclic synchronous
  // torque, the statusword always "fault" (0x0008), so the CiA 402 walk
  // never reaches operation enabled. The task judges the timeout when a
  // statusword answer arrives; the walk alternates a statusword read and a
  // controlword write, each answered in the round it is sent and taken by
  // the task in the next (Rig::step), so a statusword answer arrives every
  // 2 rounds: enable_timeout (6) with the statusword as detail in
  // (3000 ms, 3000 ms + 2 kStepUs] after the first request.
  Rig r(shipped_controller(false), {}, /*with_drives=*/false);
  uint64_t first_request_us = 0;
  r.on_tap = [&](const hal::CanFrame& f) {
    NmtCommand cmd{};
    uint8_t nmt_node = 0;
    if (decode_nmt(f, cmd, nmt_node) == DecodeStatus::kOk && cmd == NmtCommand::kResetCommunication) {
      r.bus.port(2).send(encode_heartbeat(1, NmtState::kBootUp));
      r.bus.port(2).send(encode_heartbeat(2, NmtState::kBootUp));
      return;
    }
    for (uint8_t node = 1; node <= 2; ++node) {
      SdoMessage m;
      if (decode_sdo_request(f, node, m) != DecodeStatus::kOk) continue;
      if (node == 1 && m.kind == SdoKind::kDownload && m.index == kObjModesOfOperation &&
          first_request_us == 0) {
        first_request_us = r.clock.now_us();
      }
      if (m.kind == SdoKind::kDownload) {
        r.bus.port(2).send(encode_sdo_download_response(node, m.index, m.subindex));
      } else if (m.index == kObjModesDisplay) {
        r.bus.port(2).send(encode_sdo_upload_response(node, m.index, m.subindex,
                                                      static_cast<uint8_t>(kModeCyclicSyncTorque), 1));
      } else if (m.index == kObjStatusword) {
        r.bus.port(2).send(encode_sdo_upload_response(node, m.index, m.subindex, 0x0008u, 2));
      } else {
        r.bus.port(2).send(encode_sdo_abort(node, kCobSdoTx, m.index, m.subindex, kSdoAbortNoObject));
      }
    }
  };
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 10'000'000));
  ASSERT_NE(first_request_us, 0u) << "no setup request to node 1";
  EXPECT_EQ(r.obs.fault.fault, TaskFault::kEnableTimeout);
  EXPECT_EQ(r.obs.fault.node, 1);
  EXPECT_EQ(r.obs.fault.detail, 0x0008u);
  EXPECT_GT(r.obs.fault_us - first_request_us, 3'000'000u);
  EXPECT_LE(r.obs.fault_us - first_request_us, 3'000'000u + 2 * kStepUs);
}
