// The control task's units alone (firmware/include/ftsmc/task/): each one's
// contract, without a bus or drives.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "ftsmc/hal/clock.hpp"
#include "ftsmc/task/cyclic_exchange.hpp"
#include "ftsmc/task/drive_monitor.hpp"
#include "ftsmc/task/drive_setup.hpp"
#include "ftsmc/task/feedback_check.hpp"
#include "ftsmc/task/output_guard.hpp"
#include "ftsmc/task/pacing.hpp"
#include "ftsmc/task/sdo_client.hpp"
#include "ftsmc/task/tx_queue.hpp"
#include "ftsmc/control_task.hpp"

using namespace ftsmc;
using namespace ftsmc::task;

namespace {

// A port whose answer to send() the test scripts.
struct ScriptedPort {
  std::vector<hal::CanFrame> sent;
  hal::CanStatus next = hal::CanStatus::kOk;
  hal::CanStatus send(const hal::CanFrame& f) {
    if (next == hal::CanStatus::kOk) sent.push_back(f);
    return next;
  }
  hal::CanStatus receive(hal::CanFrame&) { return hal::CanStatus::kWouldBlock; }
  hal::BusState bus_state() const { return hal::BusState::kErrorActive; }
};

hal::CanFrame frame(uint32_t id) {
  hal::CanFrame f;
  f.id = id;
  f.dlc = 1;
  f.data[0] = static_cast<uint8_t>(id);
  return f;
}

}  // namespace

// ---- TxQueue
TEST(TxQueue, SendsDirectlyWhenThePortAccepts) {
  ScriptedPort p;
  TxQueue<ScriptedPort, 4> q(p);
  EXPECT_EQ(q.push(frame(1)), hal::CanStatus::kOk);
  ASSERT_EQ(p.sent.size(), 1u);
  EXPECT_EQ(q.pending(), 0u);
}

TEST(TxQueue, KeepsOrderAcrossABlockedPortAndCountsWhatItDrops) {
  ScriptedPort p;
  TxQueue<ScriptedPort, 4> q(p);
  p.next = hal::CanStatus::kWouldBlock;
  for (uint32_t id = 1; id <= 4; ++id) EXPECT_EQ(q.push(frame(id)), hal::CanStatus::kOk);
  EXPECT_EQ(q.pending(), 4u);
  // Full: the fifth is refused and counted, the queued four are kept.
  EXPECT_EQ(q.push(frame(5)), hal::CanStatus::kWouldBlock);
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_EQ(q.flush(), hal::CanStatus::kOk);  // still blocked: nothing leaves, no error
  EXPECT_EQ(q.pending(), 4u);
  p.next = hal::CanStatus::kOk;
  EXPECT_EQ(q.flush(), hal::CanStatus::kOk);
  ASSERT_EQ(p.sent.size(), 4u);
  for (uint32_t k = 0; k < 4; ++k) EXPECT_EQ(p.sent[k].id, k + 1);
  EXPECT_EQ(q.pending(), 0u);
}

TEST(TxQueue, ANewFrameDoesNotOvertakeQueuedOnes) {
  ScriptedPort p;
  TxQueue<ScriptedPort, 4> q(p);
  p.next = hal::CanStatus::kWouldBlock;
  q.push(frame(1));
  q.push(frame(2));
  p.next = hal::CanStatus::kOk;  // the port is free again, but 1 and 2 still wait
  EXPECT_EQ(q.push(frame(3)), hal::CanStatus::kOk);
  EXPECT_TRUE(p.sent.empty());
  q.flush();
  ASSERT_EQ(p.sent.size(), 3u);
  EXPECT_EQ(p.sent[0].id, 1u);
  EXPECT_EQ(p.sent[2].id, 3u);
}

TEST(TxQueue, WrapsAroundItsStorage) {
  ScriptedPort p;
  TxQueue<ScriptedPort, 4> q(p);
  uint32_t next_id = 1, expect = 1;
  for (int round = 0; round < 10; ++round) {
    p.next = hal::CanStatus::kWouldBlock;
    for (int n = 0; n < 3; ++n) q.push(frame(next_id++));
    p.next = hal::CanStatus::kOk;
    q.flush();
  }
  ASSERT_EQ(p.sent.size(), 30u);
  for (const auto& f : p.sent) EXPECT_EQ(f.id, expect++);
}

TEST(TxQueue, AHardErrorIsReportedAndTheFrameDropped) {
  ScriptedPort p;
  TxQueue<ScriptedPort, 4> q(p);
  p.next = hal::CanStatus::kError;
  EXPECT_EQ(q.push(frame(1)), hal::CanStatus::kError);
  EXPECT_EQ(q.pending(), 0u);
  p.next = hal::CanStatus::kWouldBlock;
  q.push(frame(2));
  q.push(frame(3));
  p.next = hal::CanStatus::kBusOff;
  EXPECT_EQ(q.flush(), hal::CanStatus::kBusOff);  // both refused, first status returned
  EXPECT_EQ(q.pending(), 0u);
}

// ---- SdoClient
TEST(SdoClient, MatchesTheAnswerByNodeIndexAndSubindex) {
  SdoClient c;
  const hal::CanFrame req = c.begin(3, SdoRequest{false, 0x6041, 0, 0, 0}, 100);
  EXPECT_EQ(req.id, 0x603u);
  uint32_t v = 0;
  // Another node, another object: ignored, still busy.
  EXPECT_EQ(c.on_response(canopen::encode_sdo_upload_response(4, 0x6041, 0, 0x27, 2), 4, v),
            SdoResult::kIgnored);
  EXPECT_EQ(c.on_response(canopen::encode_sdo_upload_response(3, 0x6061, 0, 10, 1), 3, v),
            SdoResult::kIgnored);
  EXPECT_TRUE(c.busy());
  EXPECT_EQ(c.on_response(canopen::encode_sdo_upload_response(3, 0x6041, 0, 0x0237, 2), 3, v),
            SdoResult::kDone);
  EXPECT_EQ(v, 0x0237u);
  EXPECT_FALSE(c.busy());
  // A duplicate answer after completion belongs to nothing.
  EXPECT_EQ(c.on_response(canopen::encode_sdo_upload_response(3, 0x6041, 0, 0x0237, 2), 3, v),
            SdoResult::kIgnored);
}

TEST(SdoClient, AnAbortCarriesItsCodeAndAWrongKindIsAnAbort) {
  SdoClient c;
  uint32_t v = 0;
  c.begin(2, SdoRequest{true, 0x6060, 0, 10, 1}, 0);
  EXPECT_EQ(c.on_response(canopen::encode_sdo_abort(2, canopen::kCobSdoTx, 0x6060, 0, canopen::kSdoAbortRange),
                          2, v),
            SdoResult::kAborted);
  EXPECT_EQ(v, canopen::kSdoAbortRange);
  c.begin(2, SdoRequest{true, 0x6060, 0, 10, 1}, 0);
  // An upload answer to a download request.
  EXPECT_EQ(c.on_response(canopen::encode_sdo_upload_response(2, 0x6060, 0, 10, 1), 2, v),
            SdoResult::kWrongKind);
  EXPECT_EQ(v, canopen::kSdoAbortCommand);
}

TEST(SdoClient, ExpiresOnlyAfterTheTimeoutAndOnce) {
  SdoClient c;
  c.begin(1, SdoRequest{false, 0x6041, 0, 0, 0}, 1000);
  EXPECT_FALSE(c.expire(1000 + 500000, 500000));  // exactly the timeout: not yet
  EXPECT_TRUE(c.expire(1000 + 500001, 500000));
  EXPECT_FALSE(c.busy());
  EXPECT_FALSE(c.expire(1000 + 900000, 500000));  // closed: no second report
  EXPECT_EQ(c.node(), 1u);
  EXPECT_EQ(c.index(), 0x6041u);
}

// ---- DriveSetup
TEST(DriveSetup, WalksFromSwitchOnDisabledToOperationEnabled) {
  DriveSetup s;
  SdoRequest r = s.begin(0);
  EXPECT_TRUE(r.write);
  EXPECT_EQ(r.index, canopen::kObjModesOfOperation);
  EXPECT_EQ(r.value, 10u);
  SetupStep st = s.on_done(0, 1, 3000000);
  EXPECT_EQ(st.request.index, canopen::kObjModesDisplay);
  st = s.on_done(10, 2, 3000000);
  EXPECT_EQ(st.request.index, canopen::kObjStatusword);
  // CiA 402 table 30 patterns: switch on disabled xxxx xxxx x1xx 0000 (0x0040),
  // ready to switch on x01x 0001 (0x0021), switched on x01x 0011 (0x0023),
  // operation enabled x01x 0111 (0x0027).
  const uint16_t walk[] = {0x0040, 0x0021, 0x0023};
  const uint16_t expect_cw[] = {0x0006, 0x0007, 0x000F};
  for (int n = 0; n < 3; ++n) {
    st = s.on_done(walk[n], 3, 3000000);
    ASSERT_EQ(st.kind, SetupStep::Kind::kRequest);
    EXPECT_TRUE(st.have_status);
    EXPECT_TRUE(st.request.write);
    EXPECT_EQ(st.request.index, canopen::kObjControlword);
    EXPECT_EQ(st.request.value, expect_cw[n]);
    st = s.on_done(0, 3, 3000000);  // write confirmed -> read the statusword again
    EXPECT_EQ(st.request.index, canopen::kObjStatusword);
    EXPECT_FALSE(st.request.write);
  }
  st = s.on_done(0x0027, 4, 3000000);
  EXPECT_EQ(st.kind, SetupStep::Kind::kEnabled);
  EXPECT_EQ(st.drive_state, canopen::DriveState::kOperationEnabled);
}

TEST(DriveSetup, AModeOtherThanCstIsRefusedWithTheValueRead) {
  DriveSetup s;
  s.begin(0);
  s.on_done(0, 0, 1000);
  const SetupStep st = s.on_done(8, 0, 1000);  // 8 = cyclic synchronous position
  EXPECT_EQ(st.kind, SetupStep::Kind::kFault);
  EXPECT_EQ(st.fault, TaskFault::kModeNotAccepted);
  EXPECT_EQ(st.detail, 8u);
}

TEST(DriveSetup, ADriveThatNeverEnablesTimesOutAfterTheEnableTimeoutNotBefore) {
  DriveSetup s;
  s.begin(0);
  s.on_done(0, 0, 1000);
  s.on_done(10, 0, 1000);
  SetupStep st = s.on_done(0x0008, 1000, 1000);  // fault state, at exactly the timeout
  EXPECT_EQ(st.kind, SetupStep::Kind::kRequest);
  s.on_done(0, 1000, 1000);
  st = s.on_done(0x0008, 1001, 1000);
  EXPECT_EQ(st.kind, SetupStep::Kind::kFault);
  EXPECT_EQ(st.fault, TaskFault::kEnableTimeout);
  EXPECT_EQ(st.detail, 0x0008u);
}

// ---- DriveMonitor
TEST(DriveMonitor, CountsEachDriveOnceAndNamesTheMissingOne) {
  DriveMonitor m;
  m.reset(0);
  EXPECT_EQ(m.first_unseen(), 0);
  EXPECT_TRUE(m.on_heartbeat(1, 10));
  EXPECT_FALSE(m.on_heartbeat(1, 20));
  EXPECT_FALSE(m.all_seen());
  EXPECT_EQ(m.first_unseen(), 0);
  EXPECT_TRUE(m.on_heartbeat(0, 30));
  EXPECT_TRUE(m.all_seen());
  m.reset(40);
  EXPECT_FALSE(m.all_seen());
}

TEST(DriveMonitor, AHeartbeatIsLostOnlyAfterTheConsumerTimeWithItsAge) {
  DriveMonitor m;
  m.reset(0);
  m.on_heartbeat(0, 5000);
  m.on_heartbeat(1, 2000);
  uint32_t age_ms = 0;
  EXPECT_EQ(m.lost(2000 + 100000, 100000, age_ms), -1);  // exactly 100 ms: not lost
  EXPECT_EQ(m.lost(2000 + 100001, 100000, age_ms), 1);
  EXPECT_EQ(age_ms, 100u);
  EXPECT_EQ(m.lost(5000 + 2500000, 100000, age_ms), 0);
  EXPECT_EQ(age_ms, 2500u);
}

// ---- CyclicExchange
TEST(CyclicExchange, CompletesWhenBothDrivesAnsweredTheLatestFrameWinsAndLateOnesAreIgnored) {
  CyclicExchange c;
  c.reset();
  canopen::FeedbackPdo p{100, 5};
  EXPECT_EQ(c.on_feedback(0, p), CyclicExchange::Accept::kIgnored);  // no SYNC yet
  c.open(50);
  EXPECT_EQ(c.on_feedback(1, p), CyclicExchange::Accept::kStored);
  // A second frame of drive 1 in the open cycle: the first was the previous
  // cycle's, late; the on-time one replaces it.
  EXPECT_EQ(c.on_feedback(1, canopen::FeedbackPdo{999, 9}), CyclicExchange::Accept::kReplaced);
  EXPECT_EQ(c.feedback(1).position_counts, 999);
  EXPECT_FALSE(c.answered(0));  // drive 0 is the one the cycle still waits for
  EXPECT_TRUE(c.answered(1));
  EXPECT_EQ(c.on_feedback(0, p), CyclicExchange::Accept::kComplete);
  c.close();
  EXPECT_EQ(c.on_feedback(0, p), CyclicExchange::Accept::kIgnored);
  EXPECT_EQ(c.sync_us(), 50u);
}

TEST(CyclicExchange, MissesCountPerDriveAndReachTheLimitExactly) {
  CyclicExchange c;
  c.reset();
  c.open(0);
  c.on_feedback(0, canopen::FeedbackPdo{});
  for (uint32_t n = 1; n < 5; ++n) {
    EXPECT_EQ(c.count_misses(5), -1) << n;
    EXPECT_EQ(c.missed(1), n);
    EXPECT_EQ(c.missed(0), 0u);
  }
  EXPECT_EQ(c.count_misses(5), 1);
  // An answer resets that drive's count.
  c.on_feedback(1, canopen::FeedbackPdo{});
  EXPECT_EQ(c.missed(1), 0u);
}

// ---- check_feedback
TEST(FeedbackCheck, AcceptsMotionWithinTheSpeedLimitAndNamesTheFirstBadDrive) {
  const FeedbackLimits lim{10.0f, 1e-3f, 1e-4f};
  law::Measurement m;
  m.q_rad = Vec2{0.5f, 0.5f};
  m.dq_radps = Vec2{1.0f, -1.0f};
  const Vec2 last{0.5f, 0.5f};
  EXPECT_EQ(check_feedback(m, last, true, 1, lim).verdict, FeedbackVerdict::kOk);
  // Jump limit over one period: 2 * 10 * 1e-3 + 1e-4 = 0.0201 rad.
  m.q_rad[1] = 0.5f + 0.0200f;
  EXPECT_EQ(check_feedback(m, last, true, 1, lim).verdict, FeedbackVerdict::kOk);
  m.q_rad[1] = 0.5f + 0.0203f;
  FeedbackCheck c = check_feedback(m, last, true, 1, lim);
  EXPECT_EQ(c.verdict, FeedbackVerdict::kJump);
  EXPECT_EQ(c.drive, 1);
  EXPECT_EQ(check_feedback(m, last, true, 2, lim).verdict, FeedbackVerdict::kOk);  // two periods allow twice
  EXPECT_EQ(check_feedback(m, last, false, 1, lim).verdict, FeedbackVerdict::kOk);  // first cycle: no jump check
  m.dq_radps[0] = 10.5f;
  c = check_feedback(m, last, true, 2, lim);
  EXPECT_EQ(c.verdict, FeedbackVerdict::kSpeed);
  EXPECT_EQ(c.drive, 0);
  m.dq_radps[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(check_feedback(m, last, false, 1, lim).verdict, FeedbackVerdict::kNonFinite);
  m.dq_radps[0] = 0.0f;
  m.q_rad[1] = std::numeric_limits<float>::infinity();
  c = check_feedback(m, last, false, 1, lim);
  EXPECT_EQ(c.verdict, FeedbackVerdict::kNonFinite);
  EXPECT_EQ(c.drive, 1);
}

// ---- guard_torque
TEST(OutputGuard, ClampsBothSignsPassesInsideAndZeroesNonFinite) {
  EXPECT_EQ(guard_torque(12.5f, 20.0f), 12.5f);
  EXPECT_EQ(guard_torque(-19.99f, 20.0f), -19.99f);
  EXPECT_EQ(guard_torque(20.01f, 20.0f), 20.0f);
  EXPECT_EQ(guard_torque(-1e30f, 20.0f), -20.0f);
  EXPECT_EQ(guard_torque(std::numeric_limits<float>::infinity(), 20.0f), 0.0f);
  EXPECT_EQ(guard_torque(std::numeric_limits<float>::quiet_NaN(), 20.0f), 0.0f);
}

// ---- the 64-bit division without __aeabi_uldivmod, and the tick's late path
TEST(Clock, SmallDivisorDivisionEqualsNativeDivision) {
  const uint32_t divisors[] = {1, 3, 100, 1000, 999999, 1000000, (1u << 20) - 1u};
  uint64_t x = 0x9E3779B97F4A7C15ull;
  for (uint32_t d : divisors) {
    const uint64_t edge[] = {0, 1, d - 1u, d, d + 1u, 0xFFFFFFFFull, 0x100000000ull,
                             ~0ull, ~0ull - 1u};
    for (uint64_t n : edge) EXPECT_EQ(hal::div_u64_by_small(n, d), n / d) << n << "/" << d;
    for (int k = 0; k < 20000; ++k) {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      const uint64_t n = x >> (k % 64);
      ASSERT_EQ(hal::div_u64_by_small(n, d), n / d) << n << "/" << d;
    }
  }
  EXPECT_EQ(hal::div_u64_by_small(5, 0), 0u);          // outside the contract: defined
  EXPECT_EQ(hal::div_u64_by_small(5, 1u << 20), 0u);
}

TEST(PeriodicTick, CountsSkippedDeadlinesWhenTheCallerIsLate) {
  hal::PeriodicTick t(1000, 1000);
  EXPECT_FALSE(t.due(999));
  EXPECT_TRUE(t.due(1000));
  EXPECT_EQ(t.missed(), 0u);
  EXPECT_TRUE(t.due(2999));   // deadline 2000 passed, 3000 not yet
  EXPECT_EQ(t.missed(), 0u);
  EXPECT_EQ(t.next_deadline_us(), 3000u);
  EXPECT_TRUE(t.due(6500));   // 3000 due, 4000, 5000, 6000 passed: 3 skipped
  EXPECT_EQ(t.missed(), 3u);
  EXPECT_EQ(t.count(), 6u);
  EXPECT_EQ(t.next_deadline_us(), 7000u);
  // An hour late (3.6e9 us > 2^32 / 1000 periods): still exact.
  EXPECT_TRUE(t.due(7000 + 3600000000ull + 10));
  EXPECT_EQ(t.missed(), 3u + 3600000u);
  EXPECT_EQ(t.next_deadline_us(), 7000 + 3600000000ull + 1000u);
}

// ---- a port that can drop received frames (hal::has_rx_lost_v)
namespace {
struct LossyPort {
  ScriptedPort inner;
  uint32_t lost = 0;
  hal::CanStatus send(const hal::CanFrame& f) { return inner.send(f); }
  hal::CanStatus receive(hal::CanFrame& f) { return inner.receive(f); }
  hal::BusState bus_state() const { return inner.bus_state(); }
  uint32_t rx_lost() const { return lost; }
};
static_assert(hal::has_rx_lost_v<LossyPort>);
static_assert(!hal::has_rx_lost_v<ScriptedPort>);
}  // namespace

TEST(ControlTaskFramesLost, APortThatDropsAReceivedFrameLatchesFramesLostCountedFromStart) {
  LossyPort port;
  port.lost = 7;  // lost before start(): not this run's
  hal::ManualClock clock;
  const PaperReference ref;
  NullObserver obs;
  ControlTask<LossyPort, hal::ManualClock> task(port, clock, ControlConfig{}, ref, obs);
  task.start();
  for (int n = 0; n < 5; ++n) {
    task.poll();
    clock.advance_us(100);
  }
  EXPECT_EQ(task.state(), TaskState::kWaitBoot);
  EXPECT_EQ(task.fault().fault, TaskFault::kNone);
  port.lost = 9;
  task.poll();
  EXPECT_EQ(task.state(), TaskState::kFaulted);
  EXPECT_EQ(task.fault().fault, TaskFault::kFramesLost);
  EXPECT_EQ(task.fault().detail, 2u);
}

TEST(ControlTaskFramesLost, ALimitToleratesExactlyThatManyLostFramesAndLatchesAtTheNext) {
  LossyPort port;
  hal::ManualClock clock;
  const PaperReference ref;
  NullObserver obs;
  ControlConfig cfg;
  cfg.frames_lost_limit = 3;
  ControlTask<LossyPort, hal::ManualClock> task(port, clock, cfg, ref, obs);
  task.start();
  port.lost = 3;
  for (int n = 0; n < 5; ++n) {
    task.poll();
    clock.advance_us(100);
  }
  EXPECT_EQ(task.fault().fault, TaskFault::kNone);
  EXPECT_EQ(task.state(), TaskState::kWaitBoot);
  port.lost = 4;
  task.poll();
  EXPECT_EQ(task.fault().fault, TaskFault::kFramesLost);
  EXPECT_EQ(task.fault().detail, 4u);
}

// The detail is the count at the poll that latched, with the shipped limit
// (ControlConfig{}: 0): several frames lost between two polls latch once,
// with all of them; the port goes on counting afterwards (the quick stop's
// polls, the controller's drain), and the report keeps the latched count.
// The HIL flood row compares the detail with the port's count read in
// on_fault (the controller summary's rx_lost_at_fault); this pins the rule.
TEST(ControlTaskFramesLost, TheDetailIsTheCountAtTheLatchingPollAndLaterLossesDoNotChangeIt) {
  LossyPort port;
  port.lost = 1;  // before start(): not this run's
  hal::ManualClock clock;
  const PaperReference ref;
  NullObserver obs;
  ControlTask<LossyPort, hal::ManualClock> task(port, clock, ControlConfig{}, ref, obs);
  task.start();
  task.poll();
  EXPECT_EQ(task.fault().fault, TaskFault::kNone);
  port.lost = 4;  // three lost between two polls
  clock.advance_us(100);
  task.poll();
  ASSERT_EQ(task.fault().fault, TaskFault::kFramesLost);
  EXPECT_EQ(task.fault().detail, 3u);
  const uint32_t cycle = task.fault().cycle;
  for (int n = 0; n < 10; ++n) {
    port.lost += 2;
    clock.advance_us(100);
    task.poll();
  }
  EXPECT_EQ(task.fault().fault, TaskFault::kFramesLost);
  EXPECT_EQ(task.fault().detail, 3u);
  EXPECT_EQ(task.fault().cycle, cycle);
}

// ---- Pacing and CycleCount (task/pacing.hpp)
TEST(Pacing, APeriodicSyncAdvancesTheLawTimeByEveryTickPassedSkippedOnesIncluded) {
  PeriodicPacing p;
  p.start(PeriodicPacing::Mode::kPeriodic, 0, 1000);
  EXPECT_FALSE(p.syncs_on_completion());
  EXPECT_EQ(p.due(0, false, 0, 200000), 1u);    // the first tick is at the start
  EXPECT_EQ(p.due(999, true, 0, 200000), 0u);   // the period has not passed
  EXPECT_EQ(p.due(1000, true, 0, 200000), 1u);  // on time: one period
  // Polled late, at 4500: the ticks at 2000 and 3000 were skipped, and the
  // SYNC now is the 4000 tick's, three periods after the one at 1000.
  EXPECT_EQ(p.due(4500, true, 1000, 200000), 3u);
  EXPECT_EQ(p.missed(), 2u);
  EXPECT_EQ(p.due(5000, true, 4500, 200000), 1u);
  EXPECT_EQ(p.deadline_us(1000000), 6000u);  // the next tick, sooner than the coarse wait
  EXPECT_EQ(p.deadline_us(5500), 5500u);
  EXPECT_EQ(p.period_us(), 1000u);
}

TEST(Pacing, ALockstepSyncIsDueOnlyWhenTheOpenCycleWaitedLongerThanTheFeedbackTimeout) {
  Pacing p;
  ASSERT_TRUE(Pacing::can_run(Pacing::Mode::kLockstep));
  p.start(Pacing::Mode::kLockstep, 0, 1000);
  EXPECT_TRUE(p.syncs_on_completion());
  EXPECT_EQ(p.due(1200, true, 1000, 200), 0u);  // waited exactly the timeout
  EXPECT_EQ(p.due(1201, true, 1000, 200), 1u);  // one microsecond more: missed, one period
  EXPECT_EQ(p.due(9000, false, 1000, 200), 0u);  // no open cycle: nothing to time out
  EXPECT_EQ(p.deadline_us(3000), 3000u);         // no tick: the coarse wait
  EXPECT_EQ(p.missed(), 0u);
}

TEST(CycleCount, UntilTheLawIsArmedEverySyncOpensCycleZeroAndARunEndsAfterItsLastCycle) {
  CycleCount c;
  c.k = 5;
  EXPECT_EQ(c.next(false, 7), 0u);  // not armed: law time has not started
  EXPECT_EQ(c.next(true, 3), 8u);
  EXPECT_EQ(c.next(true, uint64_t{1} << 40), (uint64_t{1} << 40) + 5u);  // no wrap in 32 bits
  EXPECT_FALSE(CycleCount::ends_before(9u, 10u));  // cycle 9 is the 10th: it runs
  EXPECT_TRUE(CycleCount::ends_before(10u, 10u));
  EXPECT_TRUE(CycleCount::ends_before(uint64_t{1} << 40, 10u));
  EXPECT_FALSE(CycleCount::ends_before(uint64_t{1} << 40, 0u));  // 0: until stop()
}

TEST(ControlTaskPacing, ATaskBuiltWithPeriodicPacingOnlyRefusesLockstepAtStartAndRunsPeriodic) {
  hal::ManualClock clock;
  const PaperReference ref;
  NullObserver obs;
  ControlConfig cfg;
  cfg.lockstep = true;
  ScriptedPort refused_port;
  ControlTask<ScriptedPort, hal::ManualClock, NullObserver, PaperReference, PeriodicPacing> refused(
      refused_port, clock, cfg, ref, obs);
  refused.start();
  EXPECT_EQ(refused.state(), TaskState::kFaulted);
  EXPECT_EQ(refused.fault().fault, TaskFault::kInvalidConfig);
  EXPECT_EQ(refused.fault().detail, static_cast<uint32_t>(ConfigStatus::kPacingNotBuiltIn));
  EXPECT_TRUE(refused_port.sent.empty());  // not even the NMT reset

  cfg.lockstep = false;
  ScriptedPort port;
  ControlTask<ScriptedPort, hal::ManualClock, NullObserver, PaperReference, PeriodicPacing> task(
      port, clock, cfg, ref, obs);
  task.start();
  EXPECT_EQ(task.state(), TaskState::kWaitBoot);
  EXPECT_EQ(task.fault().fault, TaskFault::kNone);
}
