// The control task against the simulated drives (host_sim/drive_sim's
// DriveSim) over an in-memory bus with a manual clock: boot, arming, the
// cyclic exchange, bit-identity with ftsmc-sim's delay-1 wire loop, and every
// fault path ending in zero torque with a quick-stop controlword.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <memory>
#include <vector>

#include "closed_loop.hpp"
#include "drive_core.hpp"
#include "inject.hpp"
#include "ftsmc/canopen/bus_load.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/loopback_can.hpp"
#include "task_rig.hpp"

using namespace ftsmc;
using namespace ftsmc::canopen;

namespace {

using Bus = task_rig::RigBus;
using Adapter = task_rig::DropPort;  // frames with drop_id are lost on the wire

struct Recorder {
  std::vector<CycleRecord> cycles;
  std::vector<FaultReport> faults;
  std::vector<TaskState> states;
  void on_cycle(const CycleRecord& r) { cycles.push_back(r); }
  void on_state(TaskState s) { states.push_back(s); }
  void on_fault(const FaultReport& f) { faults.push_back(f); }
  void on_note(const char*, uint8_t, uint32_t) {}
};

using Task = ControlTask<Bus::Port, hal::ManualClock, Recorder>;

struct Rig {
  explicit Rig(ControlConfig c, drive::DriveConfig d = {}, bool with_drive = true,
               std::vector<drive::FaultSpec> faults = {}, bool start = true)
      : cfg(c) {
    d.lockstep = c.lockstep;
    d.rate_hz = c.rate_hz;
    task = std::make_unique<Task>(bus.port(0), clock, cfg, ref, obs);
    if (with_drive) {
      drive_port = std::make_unique<Adapter>(bus.port(1));
      injector = std::make_unique<drive::InjectingPort>(*drive_port, std::move(faults), 1u);
      drives = std::make_unique<drive::DriveSim>(*injector, d);
      injector->attach(drives.get());
      drives->power_on(clock.now_us());
    }
    if (start) task->start();
  }
  // One scheduling round: controller, tap, drives; then 10 us pass.
  void step(uint64_t us = 10) {
    task->poll();
    hal::CanFrame f;
    while (bus.port(2).receive(f) == hal::CanStatus::kOk) {
      tapped.push_back(f);
      if (on_tap) on_tap(f);
    }
    if (drives && drives_alive) {
      drives->poll(clock.now_us());
      injector->service(clock.now_us());
    }
    clock.advance_us(us);
  }
  bool run_until(const std::function<bool()>& pred, uint64_t max_us) {
    return task_rig::run_until(clock, [this] { step(); }, pred, max_us);
  }
  void inject(const hal::CanFrame& f) { bus.port(2).send(f); }
  // The last RPDO1 sent to `node`.
  bool last_rpdo(uint8_t node, CommandPdo& p) const {
    for (auto it = tapped.rbegin(); it != tapped.rend(); ++it) {
      if (decode_rpdo1(*it, node, p) == DecodeStatus::kOk) return true;
    }
    return false;
  }
  void expect_zero_torque_quick_stop() const {
    for (uint8_t node : cfg.node_id) {
      CommandPdo p;
      ASSERT_TRUE(last_rpdo(node, p)) << "node " << int(node);
      EXPECT_EQ(p.torque_raw, 0) << "node " << int(node);
      EXPECT_EQ(p.controlword, kCwQuickStop) << "node " << int(node);
    }
  }

  ControlConfig cfg;
  Bus bus;
  hal::ManualClock clock;
  PaperReference ref;
  Recorder obs;
  std::unique_ptr<Task> task;
  std::unique_ptr<Adapter> drive_port;
  std::unique_ptr<drive::InjectingPort> injector;
  std::unique_ptr<drive::DriveSim> drives;
  bool drives_alive = true;
  std::vector<hal::CanFrame> tapped;
  std::function<void(const hal::CanFrame&)> on_tap;
};

ControlConfig lockstep_config(uint32_t cycles) {
  ControlConfig c;
  c.lockstep = true;
  c.cycles = cycles;
  return c;
}

ControlConfig realtime_config(uint32_t cycles) {
  ControlConfig c;
  c.lockstep = false;
  c.cycles = cycles;
  return c;
}


}  // namespace

TEST(ControlTask, BootsBothDrivesToOperationEnabledAndArmsOnCycleZero) {
  Rig r(lockstep_config(10));
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->state(), TaskState::kStopped);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  ASSERT_EQ(r.obs.cycles.size(), 10u);
  EXPECT_EQ(r.obs.cycles[0].t_s, 0.0f);
  EXPECT_EQ(r.obs.cycles[0].cmd.phase, law::Phase::kTvsmcReaching);
  EXPECT_EQ(r.obs.cycles[9].t_s, 9.0f * (1.0f / 1000.0f));
  // The drives saw 0x6060 = 10 and were walked through the 402 machine.
  EXPECT_EQ(r.drives->syncs(), 11u);  // 10 cycles + the stopping SYNC
  // A normal end quick-stops the drives.
  EXPECT_NE(r.drives->state(0), DriveState::kOperationEnabled);
  EXPECT_NE(r.drives->state(1), DriveState::kOperationEnabled);
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, LockstepOverTheBusIsBitIdenticalToFtsmcSimWithDelayOneAndWire) {
  // 1 s at 1 kHz: the TVSMC reaching phase (0..T = 1 s) and its end.
  const double duration_s = 1.0;
  Rig r(lockstep_config(1001));
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 60'000'000));
  ASSERT_EQ(r.task->fault().fault, TaskFault::kNone);
  sim::Config sc;
  sc.rate_hz = 1000.0;
  sc.delay_samples = 1;
  sc.wire = true;
  sc.duration_s = duration_s;
  std::vector<sim::Sample> ref;
  sim::run(sc, [&](const sim::Sample& s) { ref.push_back(s); });
  ASSERT_EQ(ref.size(), r.obs.cycles.size());
  for (size_t k = 0; k < ref.size(); ++k) {
    const CycleRecord& c = r.obs.cycles[k];
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(c.m.q_rad[i], ref[k].y.q_rad[i]) << "k=" << k << " joint " << i;
      ASSERT_EQ(c.m.dq_radps[i], ref[k].y.dq_radps[i]) << "k=" << k << " joint " << i;
      ASSERT_EQ(c.torque_Nm[i], ref[k].u_cmd_Nm[i]) << "k=" << k << " joint " << i;
      ASSERT_EQ(c.cmd.s[i], ref[k].s[i]) << "k=" << k << " joint " << i;
    }
    ASSERT_EQ(c.cmd.phase, ref[k].phase) << "k=" << k;
  }
}

TEST(ControlTask, RealTimeModeRunsOneCyclePerPeriodTick) {
  Rig r(realtime_config(200));
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.obs.cycles.size(), 200u);
  // 10 us per scheduling round: each cycle completes well inside 1 ms.
  EXPECT_EQ(r.task->late_cycles(), 0u);
  EXPECT_EQ(r.task->tick_misses(), 0u);
  const uint64_t span = r.obs.cycles.back().sync_us - r.obs.cycles.front().sync_us;
  EXPECT_NEAR(static_cast<double>(span), 199.0 * 1000.0, 20.0);
}

TEST(ControlTask, RealTimeModeOnASlowHostSkipsSyncsButKeepsTheTimeGrid) {
  // Every scheduling round takes 1.5 periods: the first tick is already late
  // and every other tick finds the previous cycle still open.
  Rig r(realtime_config(0));
  const uint64_t end = r.clock.now_us() + 2'000'000;
  while (r.obs.cycles.size() < 20 && !r.task->done() && r.clock.now_us() < end) r.step(1500);
  ASSERT_EQ(r.task->fault().fault, TaskFault::kNone);
  ASSERT_GE(r.obs.cycles.size(), 20u);
  EXPECT_EQ(r.obs.cycles[0].k, 0u);
  EXPECT_EQ(r.obs.cycles[0].t_s, 0.0f);
  EXPECT_GT(r.task->incomplete_cycles() + r.task->tick_misses(), 0u);
  for (size_t i = 1; i < r.obs.cycles.size(); ++i) {
    EXPECT_GT(r.obs.cycles[i].k, r.obs.cycles[i - 1].k);  // law time follows the tick grid
  }
}

TEST(ControlTask, MissingDriveGivesABootTimeoutNamingTheNode) {
  drive::DriveConfig d;
  d.node_id[1] = 3;  // node 2 never answers
  ControlConfig c = lockstep_config(10);
  c.boot_timeout_ms = 500;
  Rig r(c, d);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kBootTimeout);
  EXPECT_EQ(r.task->fault().node, 2);
  EXPECT_GE(r.clock.now_us(), 500'000u);
  EXPECT_LT(r.clock.now_us(), 520'000u);
}

TEST(ControlTask, SdoAbortDuringConfigurationIsLatchedWithTheAbortCode) {
  ControlConfig c = lockstep_config(10);
  Rig r(c, {}, false);
  r.on_tap = [&](const hal::CanFrame& f) {
    NmtCommand cmd{};
    uint8_t node = 0;
    if (decode_nmt(f, cmd, node) == DecodeStatus::kOk && cmd == NmtCommand::kResetCommunication) {
      r.inject(encode_heartbeat(1, NmtState::kBootUp));
      r.inject(encode_heartbeat(2, NmtState::kBootUp));
    }
    SdoMessage m;
    if (decode_sdo_request(f, 1, m) == DecodeStatus::kOk) {
      r.inject(encode_sdo_abort(1, kCobSdoTx, m.index, m.subindex, kSdoAbortRange));
    }
  };
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kSdoAbort);
  EXPECT_EQ(r.task->fault().node, 1);
  EXPECT_EQ(r.task->fault().detail, kSdoAbortRange);
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, SilentSdoServerGivesAnSdoTimeoutNamingTheObject) {
  ControlConfig c = lockstep_config(10);
  c.sdo_timeout_ms = 100;
  Rig r(c, {}, false);
  r.on_tap = [&](const hal::CanFrame& f) {
    NmtCommand cmd{};
    uint8_t node = 0;
    if (decode_nmt(f, cmd, node) == DecodeStatus::kOk && cmd == NmtCommand::kResetCommunication) {
      r.inject(encode_heartbeat(1, NmtState::kBootUp));
      r.inject(encode_heartbeat(2, NmtState::kBootUp));
    }
  };
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kSdoTimeout);
  EXPECT_EQ(r.task->fault().node, 1);
  EXPECT_EQ(r.task->fault().detail, kObjModesOfOperation);
}

TEST(ControlTask, DriveThatStopsAnsweringFaultsAfterTheMissLimitWithZeroTorque) {
  ControlConfig c = realtime_config(0);
  c.feedback_miss_limit = 20;
  Rig r(c);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 100; }, 2'000'000));
  r.drives_alive = false;
  const uint64_t t_kill = r.clock.now_us();
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kFeedbackMissing);
  EXPECT_EQ(r.task->fault().node, 1);
  // 20 periods of 1 ms, plus at most one.
  EXPECT_LE(r.clock.now_us() - t_kill, 21'100u);
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, LockstepDriveThatStopsAnsweringFaultsAfterMissLimitFeedbackTimeouts) {
  // Lockstep: each cycle waits 10 ms, then counts as missed and the next
  // SYNC goes out; 20 missed cycles in a row latch the fault: 200 ms.
  ControlConfig c = lockstep_config(0);
  c.lockstep_feedback_timeout_ms = 10;
  c.feedback_miss_limit = 20;
  Rig r(c);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 100; }, 5'000'000));
  r.drives_alive = false;
  const uint64_t t_kill = r.clock.now_us();
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kFeedbackMissing);
  EXPECT_EQ(r.task->fault().detail, 20u);
  EXPECT_GE(r.clock.now_us() - t_kill, 200'000u);
  EXPECT_LE(r.clock.now_us() - t_kill, 201'000u);
  r.expect_zero_torque_quick_stop();
}

namespace {
// SYNCs on the tap from index `from` on (0 = the first one seen).
std::vector<size_t> sync_positions(const std::vector<hal::CanFrame>& tapped) {
  std::vector<size_t> out;
  for (size_t n = 0; n < tapped.size(); ++n)
    if (decode_sync(tapped[n]) == DecodeStatus::kOk) out.push_back(n);
  return out;
}
}  // namespace

TEST(ControlTask, RealTimeOneLostTpdoIsMadeUpByTheNextSyncWithTheTorqueHeld) {
  // A tick that finds the cycle open still sends SYNC: the drive answers
  // only a SYNC, so without it one lost TPDO1 would lead to feedback_missing.
  ControlConfig c = realtime_config(300);
  Rig r(c, {}, true, {drive::FaultSpec{1, 100, drive::FaultKind::kDrop, 1}});
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.task->state(), TaskState::kStopped);
  EXPECT_EQ(r.task->incomplete_cycles(), 1u);
  EXPECT_EQ(r.obs.cycles.size(), 299u);
  // The hold: between SYNC 100 and SYNC 101 each drive got the RPDO1 of
  // cycle 99 again.
  const CycleRecord* c99 = nullptr;
  for (const CycleRecord& k : r.obs.cycles)
    if (k.k == 99) c99 = &k;
  ASSERT_NE(c99, nullptr);
  const std::vector<size_t> syncs = sync_positions(r.tapped);
  ASSERT_GT(syncs.size(), 102u);
  // The first cyclic SYNC: the first after the boot's SDO traffic; find
  // SYNC k = 100 as the 101st SYNC of the run (boot sends none).
  int held = 0;
  for (size_t n = syncs[100]; n < syncs[101]; ++n) {
    for (int i = 0; i < 2; ++i) {
      CommandPdo p;
      if (decode_rpdo1(r.tapped[n], static_cast<uint8_t>(i + 1), p) == DecodeStatus::kOk) {
        EXPECT_EQ(p.torque_raw, c99->torque_raw[i]) << "node " << i + 1;
        EXPECT_EQ(p.controlword, kCwEnableOperation);
        ++held;
      }
    }
  }
  EXPECT_EQ(held, 2);
  // No cycle 100 record; 101 follows 99.
  for (const CycleRecord& k : r.obs.cycles) EXPECT_NE(k.k, 100u);
}

TEST(ControlTask, UnansweredFirstSyncsDelayArmingInsteadOfFaulting) {
  // The drives miss the first 3 SYNCs (seen in the VM: a slow first
  // answer). The law arms on the first cycle that completes, which is then
  // cycle 0 (t = 0); before, the jump check compared against a zero
  // position and the law was never armed.
  for (bool lockstep : {false, true}) {
    ControlConfig c = lockstep ? lockstep_config(100) : realtime_config(100);
    c.lockstep_feedback_timeout_ms = 5;
    Rig r(c, {}, true, {drive::FaultSpec{1, 0, drive::FaultKind::kDrop, 3}});
    ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
    EXPECT_EQ(r.task->fault().fault, TaskFault::kNone) << "lockstep " << lockstep;
    EXPECT_EQ(r.task->incomplete_cycles(), 3u);
    ASSERT_FALSE(r.obs.cycles.empty());
    EXPECT_EQ(r.obs.cycles[0].k, 0u);
    EXPECT_EQ(r.obs.cycles[0].t_s, 0.0f);
    EXPECT_EQ(r.obs.cycles[0].cmd.phase, law::Phase::kTvsmcReaching);
    EXPECT_EQ(r.obs.cycles.size(), 100u);
  }
}

TEST(ControlTask, RealTimeMissLimitCountsConsecutiveCyclesExactly) {
  // limit - 1 lost TPDO1s in a row are held through; the limit-th latches
  // feedback_missing for that node with the count, after exactly `limit`
  // SYNCs without its feedback.
  for (uint32_t lost : {19u, 20u}) {
    ControlConfig c = realtime_config(400);
    c.feedback_miss_limit = 20;
    Rig r(c, {}, true, {drive::FaultSpec{2, 100, drive::FaultKind::kDrop, lost}});
    ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
    if (lost == 19) {
      EXPECT_EQ(r.task->fault().fault, TaskFault::kNone) << lost;
      EXPECT_EQ(r.task->incomplete_cycles(), 19u);
      EXPECT_EQ(r.obs.cycles.size(), 400u - 19u);
    } else {
      EXPECT_EQ(r.task->fault().fault, TaskFault::kFeedbackMissing);
      EXPECT_EQ(r.task->fault().node, 2);
      EXPECT_EQ(r.task->fault().detail, 20u);
      // Cycles 100..119 open without node 2; the tick of cycle 120 latches.
      EXPECT_EQ(r.task->fault().cycle, 119u);
      EXPECT_EQ(r.obs.cycles.size(), 100u);
      r.expect_zero_torque_quick_stop();
    }
  }
}

TEST(ControlTask, LockstepOneLostTpdoIsToleratedAndTheRunKeepsItsLength) {
  ControlConfig c = lockstep_config(300);
  c.lockstep_feedback_timeout_ms = 5;
  Rig r(c, {}, true, {drive::FaultSpec{1, 100, drive::FaultKind::kDrop, 1}});
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 5'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.task->incomplete_cycles(), 1u);
  EXPECT_EQ(r.obs.cycles.size(), 299u);
  EXPECT_EQ(r.obs.cycles.back().k, 299u);
  EXPECT_EQ(r.drives->syncs(), 301u);  // 300 cycles + the stopping SYNC
}

TEST(ControlTask, DelayedAndDuplicatedTpdosNeverPairWithTheWrongSync) {
  // A TPDO1 held back by 3 cycles arrives just before the on-time one of
  // cycle k+3; a duplicate arrives right after the original. Every cycle
  // must run on the feedback the drive sampled at that cycle's SYNC.
  ControlConfig c = realtime_config(300);
  Rig r(c, {}, true,
        {drive::FaultSpec{1, 100, drive::FaultKind::kDelay, 3},
         drive::FaultSpec{2, 150, drive::FaultKind::kDuplicate, 0}});
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  ASSERT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.task->incomplete_cycles(), 1u);  // cycle 100 had no node-1 frame
  // The late frame was replaced by the on-time one; node 2's duplicate came
  // right after its original, while cycle 150 still waited for the TPDO2s,
  // and replaced it with the same values: two replacements.
  EXPECT_EQ(r.task->replaced_feedback(), 2u);
  // What the drive sampled at SYNC k: the last TPDO1 of each node before
  // SYNC k+1 on the tap.
  const std::vector<size_t> syncs = sync_positions(r.tapped);
  size_t checked = 0;
  for (const CycleRecord& rec : r.obs.cycles) {
    ASSERT_LT(rec.k + 1, syncs.size());
    for (int i = 0; i < 2; ++i) {
      FeedbackPdo last{};
      bool found = false;
      for (size_t n = syncs[rec.k]; n < syncs[rec.k + 1]; ++n) {
        FeedbackPdo p;
        if (decode_tpdo1(r.tapped[n], static_cast<uint8_t>(i + 1), p) == DecodeStatus::kOk) {
          last = p;
          found = true;
        }
      }
      ASSERT_TRUE(found) << "k=" << rec.k;
      EXPECT_EQ(rec.m.q_rad[i], position_rad(last.position_counts, r.cfg.wire)) << "k=" << rec.k;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 299u);
}

TEST(ControlTask, LostDriveHeartbeatIsAFault) {
  drive::DriveConfig d;
  d.heartbeat_period_ms = 0;  // the drives send boot-up only, never a heartbeat
  ControlConfig c = realtime_config(0);
  c.heartbeat_timeout_ms = 300;
  Rig r(c, d);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kHeartbeatLost);
  EXPECT_EQ(r.task->fault().node, 1);
  EXPECT_GT(r.obs.cycles.size(), 100u);  // it ran until the timeout
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, EmcyWhileRunningIsLatchedWithItsErrorCode) {
  Rig r(lockstep_config(0));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 5'000'000));
  Emcy e;
  e.error_code = kEmcyPositionLimit;
  r.inject(encode_emcy(2, e));
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 100'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kEmcyReceived);
  EXPECT_EQ(r.task->fault().node, 2);
  EXPECT_EQ(r.task->fault().detail, kEmcyPositionLimit);
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, ShortFeedbackPdoIsAMalformedFeedbackFault) {
  Rig r(lockstep_config(0));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 20; }, 5'000'000));
  hal::CanFrame f = encode_tpdo1(1, {0, 0});
  f.dlc = 4;
  r.inject(f);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 100'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kMalformedFeedback);
  EXPECT_EQ(r.task->fault().detail, static_cast<uint32_t>(DecodeStatus::kWrongDlc));
  r.expect_zero_torque_quick_stop();
}

namespace {
// From cycle `after_cycles` on, node 1's own TPDO1 is lost (injected drop)
// and a forged one, injected right after the controller's SYNC, takes its
// place: the cycle uses the forged values.
void forge_after_sync(Rig& r, FeedbackPdo forged, size_t after_cycles) {
  r.on_tap = [&r, forged, after_cycles](const hal::CanFrame& f) {
    if (decode_sync(f) == DecodeStatus::kOk && r.obs.cycles.size() >= after_cycles) {
      r.inject(encode_tpdo1(1, forged));
    }
  };
}
std::vector<drive::FaultSpec> drop_node1_from(uint32_t cycle) {
  return {drive::FaultSpec{1, cycle, drive::FaultKind::kDrop, 1000000}};
}
}  // namespace

TEST(ControlTask, PositionJumpBetweenCyclesIsImplausibleFeedback) {
  Rig r(lockstep_config(0), {}, true, drop_node1_from(20));
  forge_after_sync(r, {1 << 20, 0}, 20);  // 16 revolutions in 1 ms
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 5'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kImplausibleFeedback);
  EXPECT_EQ(r.task->fault().node, 1);
  EXPECT_EQ(r.task->fault().detail, 1u);
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, AJumpInAFrameNoCycleUsesIsStillImplausibleFeedback) {
  // Real time: after cycle 50 completed (its RPDOs are out) and before the
  // next SYNC, a TPDO1 of node 1 with a 16-revolution jump arrives. No
  // cycle would use it; it still shows a faulty drive.
  Rig r(realtime_config(0));
  bool sent = false;
  r.on_tap = [&](const hal::CanFrame& f) {
    CommandPdo p;
    if (!sent && r.obs.cycles.size() >= 50 && decode_rpdo1(f, 2, p) == DecodeStatus::kOk) {
      FeedbackPdo fb{};
      fb.position_counts = 1 << 20;
      r.inject(encode_tpdo1(1, fb));
      sent = true;
    }
  };
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kImplausibleFeedback);
  EXPECT_EQ(r.task->fault().node, 1);
  EXPECT_EQ(r.task->fault().detail, 1u);
  EXPECT_EQ(r.obs.cycles.size(), 50u);
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, ExtremeVelocityIsImplausibleFeedback) {
  Rig r(lockstep_config(0), {}, true, drop_node1_from(5));
  forge_after_sync(r, {0, INT32_MAX}, 5);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 5'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kImplausibleFeedback);
  EXPECT_EQ(r.task->fault().detail, 2u);
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, DriveLeavingOperationalIsAFault) {
  Rig r(lockstep_config(0));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 20; }, 5'000'000));
  r.inject(encode_heartbeat(2, NmtState::kPreOperational));
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 100'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kDriveNotOperational);
  EXPECT_EQ(r.task->fault().node, 2);
  r.expect_zero_torque_quick_stop();
}

TEST(ControlTask, ErrorTooLargeAtArmingIsALawFaultWithoutTorque) {
  ControlConfig c = lockstep_config(10);
  c.law.max_abs_error_rad = 0.5f;  // the paper's start is 2.15 rad off
  Rig r(c);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kLawFault);
  EXPECT_EQ(r.task->fault().detail, static_cast<uint32_t>(law::Fault::kErrorOutOfRange));
  EXPECT_EQ(r.task->fault().cycle, 0u);
  EXPECT_TRUE(r.obs.cycles.empty());
  r.expect_zero_torque_quick_stop();
  EXPECT_EQ(r.drives->applied_Nm(0), 0.0);
}

TEST(ControlTask, InvalidConfigurationIsRefusedBeforeAnyFrame) {
  ControlConfig c = lockstep_config(10);
  c.rate_hz = 0;
  Rig r(c, {}, false);
  EXPECT_EQ(r.task->state(), TaskState::kFaulted);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kInvalidConfig);
  EXPECT_EQ(r.task->fault().detail, static_cast<uint32_t>(ConfigStatus::kRateOutOfRange));
  r.step();
  EXPECT_TRUE(r.tapped.empty());
}

TEST(ControlTask, NonFiniteTorqueLimitIsAnInvalidConfiguration) {
  ControlConfig c = lockstep_config(10);
  c.torque_limit_Nm = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(validate(c), ConfigStatus::kTorqueLimitInvalid);
  c = lockstep_config(10);
  c.node_id[1] = c.node_id[0];
  EXPECT_EQ(validate(c), ConfigStatus::kNodeIdInvalid);
}

TEST(ControlTask, TorqueIsClampedToTheLimitBeforeTheWire) {
  // The paper's start asks for up to ~22 N m; a 1 N m limit must engage:
  // the law's command exceeds it, the wire carries exactly +-1 N m (raw
  // +-100), and below the limit the command passes unchanged. An all-zero or
  // unclamped output fails.
  ControlConfig c = lockstep_config(50);
  c.torque_limit_Nm = 1.0f;
  Rig r(c);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 5'000'000));
  ASSERT_EQ(r.task->fault().fault, TaskFault::kNone);
  ASSERT_EQ(r.obs.cycles.size(), 50u);
  int clamped = 0;
  for (const CycleRecord& k : r.obs.cycles) {
    for (int i = 0; i < 2; ++i) {
      const float want = k.cmd.torque_Nm[i];
      if (std::fabs(want) > 1.0f) {
        ++clamped;
        EXPECT_EQ(k.torque_Nm[i], want > 0.0f ? 1.0f : -1.0f) << "k=" << k.k;
        EXPECT_EQ(k.torque_raw[i], want > 0.0f ? 100 : -100) << "k=" << k.k;
      } else {
        EXPECT_EQ(k.torque_Nm[i], want) << "k=" << k.k;
      }
    }
  }
  EXPECT_GT(clamped, 50) << "the limit never engaged: the test proves nothing";
  // And the drives received the clamped value (0.01 N m per LSB).
  CommandPdo p;
  ASSERT_TRUE(r.last_rpdo(1, p));
  bool saw_limit_on_wire = false;
  for (const hal::CanFrame& f : r.tapped) {
    if (decode_rpdo1(f, 1, p) == DecodeStatus::kOk || decode_rpdo1(f, 2, p) == DecodeStatus::kOk) {
      EXPECT_LE(std::abs(p.torque_raw), 100);
      if (std::abs(p.torque_raw) == 100) saw_limit_on_wire = true;
    }
  }
  EXPECT_TRUE(saw_limit_on_wire);
}

TEST(ControlTask, StopRequestQuickStopsTheDrives) {
  Rig r(realtime_config(0));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 10; }, 2'000'000));
  r.task->stop();
  for (int n = 0; n < 5; ++n) r.step();
  EXPECT_EQ(r.task->state(), TaskState::kStopped);
  r.expect_zero_torque_quick_stop();
  EXPECT_NE(r.drives->state(0), DriveState::kOperationEnabled);
  EXPECT_NE(r.drives->state(1), DriveState::kOperationEnabled);
}

TEST(DriveSim, ControllerThatGoesSilentMakesTheDrivesQuickStopWithEmcy) {
  drive::DriveConfig d;
  d.watchdog_ms = 50;
  d.sync_period_us = 0;  // 0x1006 "not used": this test is the RPDO time watchdog's
  Rig r(realtime_config(0), d);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 2'000'000));
  // The controller dies: no more SYNC, RPDO or heartbeat.
  r.task.reset();
  Rig* rp = &r;
  const uint64_t t_kill = r.clock.now_us();
  auto quick_stopped = [&] {
    return rp->drives->state(0) != DriveState::kOperationEnabled &&
           rp->drives->state(1) != DriveState::kOperationEnabled;
  };
  const uint64_t end = t_kill + 1'000'000;
  while (!quick_stopped() && r.clock.now_us() < end) {
    hal::CanFrame f;
    while (r.bus.port(2).receive(f) == hal::CanStatus::kOk) r.tapped.push_back(f);
    r.drives->poll(r.clock.now_us());
    r.clock.advance_us(10);
  }
  ASSERT_TRUE(quick_stopped());
  EXPECT_LE(r.clock.now_us() - t_kill, 51'000u);
  hal::CanFrame f;
  while (r.bus.port(2).receive(f) == hal::CanStatus::kOk) r.tapped.push_back(f);
  int emcys = 0;
  for (const hal::CanFrame& t : r.tapped) {
    uint8_t node = 0;
    Emcy e;
    if (decode_emcy(t, node, e) == DecodeStatus::kOk && e.error_code == kEmcyRpdoTimeout) ++emcys;
  }
  EXPECT_EQ(emcys, 2);
  EXPECT_EQ(r.drives->applied_Nm(0), 0.0);
  EXPECT_EQ(r.drives->applied_Nm(1), 0.0);
}

TEST(DriveSim, CommandWatchdogCountsSyncsWithoutRpdo) {
  // Bounded from both sides: with watchdog_syncs = 5 the drives stay enabled
  // through SYNC 1..4 without RPDO and quick-stop exactly at the 5th, with
  // EMCY 0x8250 (RPDO timeout) and reason byte 1 (SYNC count) from each node.
  drive::DriveConfig d;
  d.watchdog_syncs = 5;
  d.watchdog_ms = 0;
  Rig r(lockstep_config(0), d);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 20; }, 5'000'000));
  // From now on only SYNCs reach the drives: the controller is gone and the
  // tap sends bare SYNCs.
  r.task.reset();
  r.drives->poll(r.clock.now_us());  // whatever the controller sent last
  r.tapped.clear();
  hal::CanFrame f;
  while (r.bus.port(2).receive(f) == hal::CanStatus::kOk) {}
  for (int k = 1; k <= 5; ++k) {
    r.inject(encode_sync());
    r.drives->poll(r.clock.now_us());
    r.clock.advance_us(1000);
    const bool enabled0 = r.drives->state(0) == DriveState::kOperationEnabled;
    const bool enabled1 = r.drives->state(1) == DriveState::kOperationEnabled;
    if (k < 5) {
      ASSERT_TRUE(enabled0 && enabled1) << "tripped early, at SYNC " << k;
    } else {
      EXPECT_FALSE(enabled0) << "node 1 still enabled after 5 SYNCs";
      EXPECT_FALSE(enabled1) << "node 2 still enabled after 5 SYNCs";
    }
  }
  EXPECT_EQ(r.drives->applied_Nm(0), 0.0);
  EXPECT_EQ(r.drives->applied_Nm(1), 0.0);
  int emcys[2] = {0, 0};
  while (r.bus.port(2).receive(f) == hal::CanStatus::kOk) {
    uint8_t node = 0;
    Emcy e;
    if (decode_emcy(f, node, e) != DecodeStatus::kOk) continue;
    ASSERT_TRUE(node == 1 || node == 2);
    EXPECT_EQ(e.error_code, kEmcyRpdoTimeout) << "node " << int(node);
    EXPECT_EQ(e.manufacturer[1], 1) << "reason byte: SYNC count";
    ++emcys[node - 1];
  }
  EXPECT_EQ(emcys[0], 1);
  EXPECT_EQ(emcys[1], 1);
}

namespace {
// Drains the tap; returns the EMCYs (node, frame) seen.
std::vector<std::pair<uint8_t, Emcy>> drain_emcys(Rig& r) {
  std::vector<std::pair<uint8_t, Emcy>> out;
  hal::CanFrame f;
  while (r.bus.port(2).receive(f) == hal::CanStatus::kOk) {
    r.tapped.push_back(f);
    uint8_t node = 0;
    Emcy e;
    if (decode_emcy(f, node, e) == DecodeStatus::kOk) out.emplace_back(node, e);
  }
  return out;
}
}  // namespace

TEST(DriveSim, NmtResetCommunicationQuickStopsLikeStopAndPreOperational) {
  // The drives' 402 machine must not stay in operation enabled (brakes
  // released, zero torque) when they go back to pre-operational.
  Rig r(realtime_config(0));
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 20; }, 2'000'000));
  r.task.reset();
  drain_emcys(r);
  ASSERT_EQ(r.drives->state(0), DriveState::kOperationEnabled);
  r.inject(encode_nmt(NmtCommand::kResetCommunication, 0));
  r.drives->poll(r.clock.now_us());
  EXPECT_NE(r.drives->state(0), DriveState::kOperationEnabled);
  EXPECT_NE(r.drives->state(1), DriveState::kOperationEnabled);
  EXPECT_EQ(r.drives->nmt(0), NmtState::kPreOperational);
  EXPECT_EQ(r.drives->applied_Nm(0), 0.0);
  EXPECT_EQ(r.drives->applied_Nm(1), 0.0);
  const auto emcys = drain_emcys(r);
  ASSERT_EQ(emcys.size(), 2u);
  for (const auto& e : emcys) {
    EXPECT_EQ(e.second.error_code, kEmcyCommunication);
    EXPECT_EQ(e.second.manufacturer[1], 6) << "reason byte: NMT";
  }
  // The arm is held: no plant step while not enabled.
  const uint64_t steps = r.drives->steps();
  for (int k = 0; k < 5; ++k) {
    r.inject(encode_sync());
    r.drives->poll(r.clock.now_us());
    r.clock.advance_us(1000);
  }
  EXPECT_EQ(r.drives->steps(), steps);
}

TEST(DriveSim, SyncWatchdogQuickStopsAfterItsPeriodsWithoutSync) {
  // 0x1006 = 1000 us, 5 periods: a controller that dies (SYNC, RPDO and
  // heartbeat stop together) is answered after 5 ms, not after the 500 ms
  // time watchdog. Bounded from both sides; EMCY 0x8100 reason 7.
  drive::DriveConfig d;
  d.sync_period_us = 1000;
  d.sync_timeout_periods = 5;
  Rig r(realtime_config(0), d);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 2'000'000));
  // Kill the controller right after a SYNC went out.
  const uint64_t last_sync = r.obs.cycles.back().sync_us;
  r.task.reset();
  drain_emcys(r);
  uint64_t stopped_at = 0;
  while (r.clock.now_us() < last_sync + 100'000) {
    r.drives->poll(r.clock.now_us());
    if (r.drives->state(0) != DriveState::kOperationEnabled &&
        r.drives->state(1) != DriveState::kOperationEnabled) {
      stopped_at = r.clock.now_us();
      break;
    }
    ASSERT_EQ(r.drives->state(0), DriveState::kOperationEnabled);
    r.clock.advance_us(10);
  }
  ASSERT_NE(stopped_at, 0u) << "no quick stop within 100 ms";
  EXPECT_GT(stopped_at - last_sync, 5'000u);
  EXPECT_LE(stopped_at - last_sync, 5'100u);
  const auto emcys = drain_emcys(r);
  ASSERT_EQ(emcys.size(), 2u);
  for (const auto& e : emcys) {
    EXPECT_EQ(e.second.error_code, kEmcyCommunication);
    EXPECT_EQ(e.second.manufacturer[1], 7) << "reason byte: SYNC lost";
  }
}

TEST(DriveSim, SyncWatchdogPeriodIsTheNodesObject0x1006WrittenOverSdo) {
  // Node 1's 0x1006 set to 3000 us over SDO, node 2's to 0 (not used): when
  // the controller dies, node 1 quick-stops after 5 x 3 ms (not 5 ms), node 2
  // not by the SYNC watchdog at all (its 500 ms time watchdog is later than
  // the 100 ms looked at).
  drive::DriveConfig d;
  d.sync_period_us = 1000;
  d.sync_timeout_periods = 5;
  Rig r(realtime_config(0), d);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 2'000'000));
  ASSERT_EQ(r.bus.port(2).send(encode_sdo_download(1, 0x1006, 0, 3000, 4)), hal::CanStatus::kOk);
  ASSERT_EQ(r.bus.port(2).send(encode_sdo_download(2, 0x1006, 0, 0, 4)), hal::CanStatus::kOk);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 60; }, 2'000'000));
  const uint64_t last_sync = r.obs.cycles.back().sync_us;
  r.task.reset();
  uint64_t stopped_at = 0;
  while (r.clock.now_us() < last_sync + 100'000) {
    r.drives->poll(r.clock.now_us());
    if (stopped_at == 0 && r.drives->state(0) != DriveState::kOperationEnabled) {
      stopped_at = r.clock.now_us();
    }
    r.clock.advance_us(10);
  }
  ASSERT_NE(stopped_at, 0u) << "node 1: no quick stop within 100 ms";
  EXPECT_GT(stopped_at - last_sync, 15'000u);
  EXPECT_LE(stopped_at - last_sync, 15'100u);
  EXPECT_EQ(r.drives->state(1), DriveState::kOperationEnabled) << "node 2's 0x1006 = 0: no SYNC watchdog";
}

TEST(DriveSim, SyncWatchdogDoesNotTripOnARestartedControllersEnable) {
  // Seen in the VM: after a quick stop, a new controller re-enables the
  // drives by SDO (no SYNC during configuration); the watchdog compared with
  // the previous run's last SYNC and tripped at once. It arms on the first
  // SYNC while enabled.
  drive::DriveConfig d;
  d.sync_period_us = 1000;
  d.sync_timeout_periods = 5;
  Rig r(realtime_config(50), d);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  ASSERT_EQ(r.task->fault().fault, TaskFault::kNone);
  r.clock.advance_us(100'000);  // the operator restarts 100 ms later
  r.obs = Recorder{};
  r.task = std::make_unique<Task>(r.bus.port(0), r.clock, r.cfg, r.ref, r.obs);
  r.task->start();
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 2'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone)
      << "fault " << to_string(r.task->fault().fault) << " detail " << r.task->fault().detail;
  EXPECT_EQ(r.obs.cycles.size(), 50u);
}

TEST(DriveSim, SyncWatchdogIsOffInLockstep) {
  // Lockstep SYNCs come as fast as the controller computes: no period.
  drive::DriveConfig d;
  d.sync_period_us = 1000;
  d.sync_timeout_periods = 5;
  d.watchdog_ms = 0;
  Rig r(lockstep_config(0), d);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 20; }, 5'000'000));
  r.task.reset();
  for (int n = 0; n < 1000; ++n) {
    r.drives->poll(r.clock.now_us());
    r.clock.advance_us(100);
  }
  EXPECT_EQ(r.drives->state(0), DriveState::kOperationEnabled);
}

// Drives that finish an NMT reset 50..300 ms after the command (as real
// drives do), with their boot-up and heartbeats from before the reset still
// queued at the controller and a heartbeat in flight while the reset goes
// out. Were the stale frames counted as "drive present", NMT start and the
// SDO configuration would go out while the drives are still resetting, and
// the boot would end in sdo_timeout.
TEST(ControlTask, BootWaitsForTheBootUpOfSlowResettingDrivesDespiteStaleHeartbeats) {
  for (uint32_t delay_ms : {50u, 120u, 200u, 300u}) {
    drive::DriveConfig d;
    d.boot_delay_ms = delay_ms;
    Rig r(lockstep_config(20), d, true, {}, /*start=*/false);
    // The drives have been up for 250 ms: boot-up and two heartbeats each
    // wait in the controller's receive queue.
    for (int n = 0; n < 25'000; ++n) {
      r.drives->poll(r.clock.now_us());
      r.clock.advance_us(10);
    }
    ASSERT_GE(r.bus.port(0).pending(), 6u);
    const uint64_t t_reset = r.clock.now_us();
    r.task->start();
    // Sent before the drives heard the reset: in flight.
    r.inject(encode_heartbeat(1, NmtState::kOperational));
    r.inject(encode_heartbeat(2, NmtState::kPreOperational));
    uint64_t t_start = 0;
    r.on_tap = [&](const hal::CanFrame& f) {
      NmtCommand c{};
      uint8_t node = 0;
      if (t_start == 0 && decode_nmt(f, c, node) == DecodeStatus::kOk && c == NmtCommand::kStart) {
        t_start = r.clock.now_us();
      }
    };
    ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 5'000'000)) << delay_ms << " ms";
    EXPECT_EQ(r.task->fault().fault, TaskFault::kNone)
        << delay_ms << " ms: " << to_string(r.task->fault().fault) << " node "
        << int(r.task->fault().node);
    EXPECT_EQ(r.obs.cycles.size(), 20u) << delay_ms << " ms";
    // NMT start only after the boot-ups, which come delay_ms after the reset.
    EXPECT_GE(t_start - t_reset, uint64_t{delay_ms} * 1000u) << delay_ms << " ms";
  }
}

// A third party takes drive 1 out of operation enabled mid-run by SDO
// (controlword 0x0006, shutdown). The statusword arrives in TPDO2 with the
// next SYNC; the controller latches the fault before its next RPDO1 could
// re-enable the drive with 0x000F (silently, with nothing logged).
TEST(ControlTask, ADriveThatLeavesOperationEnabledMidRunIsALatchedFault) {
  // v = 20 (above max |M0^-1 d|): the run would go on without a fault;
  // the paper's v = 5 hits the drives' position limit at 1.9 s.
  ControlConfig c = lockstep_config(0);
  c.law.v = 20.0f;
  Rig r(c);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 50; }, 3'000'000));
  r.inject(encode_sdo_download(1, kObjControlword, 0, kCwShutdown, 2));
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 100'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kDriveLeftOperationEnabled);
  EXPECT_EQ(r.task->fault().node, 1);
  EXPECT_EQ(decode_statusword(static_cast<uint16_t>(r.task->fault().detail)),
            DriveState::kReadyToSwitchOn);
  r.expect_zero_torque_quick_stop();
  // Never re-enabled: no RPDO1 with 0x000F reached node 1 after the SDO.
  EXPECT_NE(r.drives->state(0), DriveState::kOperationEnabled);
}

// The statusword is part of the cycle: a drive whose TPDO2 stays away is
// missing feedback like one whose TPDO1 does (lockstep: 20 cycles that each
// wait 50 ms, then count as missed: 1 s).
TEST(ControlTask, MissingStatuswordPdoIsMissingFeedbackAfterTheLockstepTimeout) {
  // v = 20 (above max |M0^-1 d|): the run would go on without a fault;
  // the paper's v = 5 hits the drives' position limit at 1.9 s.
  ControlConfig c = lockstep_config(0);
  c.law.v = 20.0f;
  c.lockstep_feedback_timeout_ms = 50;
  c.feedback_miss_limit = 20;
  drive::DriveConfig d;
  d.watchdog_ms = 0;  // the drives' 500 ms command watchdog would stop them first
  Rig r(c, d);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 5; }, 3'000'000));
  r.drive_port->drop_id = cob_id(kCobTpdo2, 2);
  const uint64_t t0 = r.clock.now_us();
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 3'000'000));
  const uint64_t dt = r.clock.now_us() - t0;
  EXPECT_EQ(r.task->fault().fault, TaskFault::kFeedbackMissing)
      << to_string(r.task->fault().fault) << " detail 0x" << std::hex << r.task->fault().detail
      << std::dec << " after " << r.obs.cycles.size() << " cycles";
  EXPECT_EQ(r.task->fault().node, 2);
  EXPECT_GE(dt, 1'000'000u);
  EXPECT_LT(dt, 1'010'000u);
  r.expect_zero_torque_quick_stop();
}

// Controller telemetry (task/telemetry.hpp): TPDO1 of node 127 at k % 20 == 0
// with phase, S (1e-3 per LSB), time to tf; TPDO2 at k % 20 == 10 with the
// fault and the counters (0x2FF); and one TPDO2 at once when a fault latches.
TEST(ControlTask, TelemetryTpdosCarryPhaseSTimeToTfAtTheDividerAndTheFaultAtOnce) {
  ControlConfig c = lockstep_config(0);
  c.law.v = 20.0f;
  Rig r(c);
  ASSERT_EQ(c.telemetry_divider, 20u);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 100; }, 3'000'000));
  std::vector<hal::CanFrame> tel1, tel2;
  for (const auto& f : r.tapped) {
    if (f.id == 0x1FF) tel1.push_back(f);
    if (f.id == 0x2FF) tel2.push_back(f);
  }
  // Cycles 0, 20, .., (and 10, 30, ..) among the >= 100 done so far.
  const size_t n = r.obs.cycles.size();
  EXPECT_EQ(tel1.size(), (n + 19) / 20);
  EXPECT_EQ(tel2.size(), (n + 9) / 20);
  for (size_t j = 0; j < tel1.size(); ++j) {
    const CycleRecord& rec = r.obs.cycles[20 * j];
    const hal::CanFrame& f = tel1[j];
    ASSERT_EQ(f.dlc, 8);
    EXPECT_EQ(f.data[0], static_cast<uint8_t>(rec.cmd.phase));
    for (int i = 0; i < 2; ++i) {
      const float s = static_cast<int16_t>(get_u16(&f.data[1 + 2 * i])) * 1e-3f;
      EXPECT_NEAR(s, rec.cmd.s[i], 0.5e-3f + 1e-6f) << "cycle " << 20 * j;
    }
    const float ttf_ms = (c.law.tf_s - rec.t_s) * 1000.0f;
    EXPECT_NEAR(get_u16(&f.data[5]), ttf_ms, 0.51f);
    EXPECT_EQ(f.data[7], 0) << "bus error active";
  }
  for (const auto& f : tel2) {
    EXPECT_EQ(f.data[0], 0);  // no fault yet
    EXPECT_EQ(f.data[1], 0);
  }
  // A fault (third-party shutdown of node 2) is on the bus at once.
  const size_t before = r.tapped.size();
  r.inject(encode_sdo_download(2, kObjControlword, 0, kCwShutdown, 2));
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 100'000));
  bool seen = false;
  for (size_t k = before; k < r.tapped.size(); ++k) {
    const hal::CanFrame& f = r.tapped[k];
    if (f.id == 0x2FF && f.data[0] == static_cast<uint8_t>(TaskFault::kDriveLeftOperationEnabled)) {
      EXPECT_EQ(f.data[1], 2);
      seen = true;
    }
  }
  EXPECT_TRUE(seen) << "no telemetry TPDO2 with the fault";
}

TEST(ControlTask, TelemetryDividerBelowTheBusBudgetIsRejected) {
  ControlConfig c = lockstep_config(10);
  c.telemetry_divider = kTelemetryMinDivider - 1;
  EXPECT_EQ(validate(c), ConfigStatus::kTelemetryDividerTooSmall);
  c.telemetry_divider = kTelemetryMinDivider;
  EXPECT_EQ(validate(c), ConfigStatus::kOk);
  c.telemetry_divider = 0;
  EXPECT_EQ(validate(c), ConfigStatus::kOk);
  EXPECT_LT(bus_load_percent(2, 1000, 1000000, kTelemetryMinDivider), 70.0f);
  EXPECT_GT(bus_load_percent(2, 1000, 1000000, kTelemetryMinDivider - 1), 70.0f);
}

// A candump -L log of a lockstep run (every frame on the bus, 0.5 s of law
// time with v = 20 and a fault at the end), for the telemetry-plot test
// (tests/protocol/CMakeLists.txt: TelemetryPlotDecodesACandumpLogOfTheRig).
TEST(ControlTask, WritesACandumpLogOfALockstepRunForTheTelemetryPlotTool) {
  ControlConfig c = lockstep_config(0);
  c.law.v = 20.0f;
  Rig r(c);
  ASSERT_TRUE(r.run_until([&] { return r.obs.cycles.size() >= 500; }, 5'000'000));
  r.inject(encode_sdo_download(2, kObjControlword, 0, kCwShutdown, 2));
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 100'000));
  r.step();
  const std::string path = std::string(FTSMC_TEST_OUT_DIR) + "/telemetry-sample.candump";
  const std::string tmp = path + ".tmp" + std::to_string(::testing::UnitTest::GetInstance()->random_seed());
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  ASSERT_NE(f, nullptr) << tmp;
  // The tap sees every frame but has no timestamps: 10 us per frame in order.
  uint64_t t_us = 1'000'000;
  for (const hal::CanFrame& fr : r.tapped) {
    std::fprintf(f, "(%llu.%06llu) vcan0 %03X#", static_cast<unsigned long long>(t_us / 1000000),
                 static_cast<unsigned long long>(t_us % 1000000), static_cast<unsigned>(fr.id));
    for (int b = 0; b < fr.dlc; ++b) std::fprintf(f, "%02X", fr.data[b]);
    std::fprintf(f, "\n");
    t_us += 10;
  }
  ASSERT_EQ(std::fclose(f), 0);
  ASSERT_EQ(std::rename(tmp.c_str(), path.c_str()), 0);
  std::printf("wrote %s: %zu frames, %zu cycles, fault %s\n", path.c_str(), r.tapped.size(),
              r.obs.cycles.size(), to_string(r.task->fault().fault));
}
