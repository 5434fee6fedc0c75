// Service mode of the control task (ControlConfig::service, kService built
// in) against the simulated drives over the in-memory bus with a manual
// clock, lockstep: the hold on the measured pose at enable, moves commanded
// over SDO to node 127, the abort codes of every refusal, configuration
// writes, malformed requests, and the abort table against docs/motion.md;
// the configuration record over SDO (ServiceStore: 0x1010, 0x1011, 0x2102,
// a restart as a new task on the same hal::MemorySlots).
// Each test names the wrong behaviour it catches.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "drive_core.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/storage.hpp"
#include "ftsmc/motion/config.hpp"
#include "ftsmc/task/motion_aborts.hpp"
#include "ftsmc/task/rx_ids.hpp"
#include "task_rig.hpp"

using namespace ftsmc;
using namespace ftsmc::canopen;

namespace {

using Bus = task_rig::RigBus;

struct Recorder {
  std::vector<CycleRecord> cycles;
  std::vector<FaultReport> faults;
  void on_cycle(const CycleRecord& r) { cycles.push_back(r); }
  void on_state(TaskState) {}
  void on_fault(const FaultReport& f) { faults.push_back(f); }
  void on_note(const char*, uint8_t, uint32_t) {}
};

using Task = ControlTask<Bus::Port, hal::ManualClock, Recorder, Reference, task::Pacing, true>;

constexpr uint8_t kOwn = 127;

uint32_t bits(float f) {
  uint32_t b = 0;
  std::memcpy(&b, &f, sizeof b);
  return b;
}
float real(uint32_t b) {
  float f = 0.0f;
  std::memcpy(&f, &b, sizeof f);
  return f;
}

ControlConfig service_config() {
  ControlConfig c;
  c.lockstep = true;
  c.cycles = 0;
  c.service = true;
  c.law = law::kBusTuning;
  return c;
}

struct SdoReply {
  bool answered = false;
  bool abort = false;
  uint32_t value = 0;  // upload data or abort code
  uint8_t size = 0;
};

struct Rig {
  explicit Rig(ControlConfig c = service_config(), bool start_at_rest = true,
               const task::ConfigStorage* storage = nullptr)
      : cfg(c) {
    drive::DriveConfig d;
    if (start_at_rest) d.x0.dq_radps = {0.0, 0.0};
    d.lockstep = c.lockstep;
    d.rate_hz = c.rate_hz;
    task = std::make_unique<Task>(bus.port(0), clock, cfg, ref, obs);
    drive_port = std::make_unique<task_rig::DropPort>(bus.port(1));
    drives = std::make_unique<drive::DriveSim>(*drive_port, d);
    drives->power_on(clock.now_us());
    task->start(storage);
  }
  void step() {
    task->poll();
    hal::CanFrame f;
    while (bus.port(2).receive(f) == hal::CanStatus::kOk) tapped.push_back(f);
    drives->poll(clock.now_us());
    clock.advance_us(10);
  }
  bool run_until(const std::function<bool()>& pred, uint64_t max_us) {
    return task_rig::run_until(clock, [this] { step(); }, pred, max_us);
  }
  // Runs until n more cycles completed.
  void run_cycles(size_t n) {
    const size_t want = obs.cycles.size() + n;
    ASSERT_TRUE(run_until([&] { return obs.cycles.size() >= want || task->done(); }, 60'000'000));
    ASSERT_FALSE(task->done());
  }
  bool running() {
    return run_until([&] { return task->state() == TaskState::kRunning && obs.cycles.size() >= 2; }, 5'000'000);
  }
  // One request to node 127 and its answer (the first 0x5FF frame after it).
  SdoReply request(const hal::CanFrame& f, uint64_t max_us = 2'000'000) {
    const size_t from = tapped.size();
    bus.port(2).send(f);
    SdoReply r;
    run_until(
        [&] {
          for (size_t k = from; k < tapped.size(); ++k) {
            if (tapped[k].id != cob_id(kCobSdoTx, kOwn)) continue;
            SdoMessage m;
            EXPECT_EQ(decode_sdo_response(tapped[k], kOwn, m), DecodeStatus::kOk);
            r.answered = true;
            r.abort = m.kind == SdoKind::kAbort;
            r.value = m.value;
            r.size = m.size;
            return true;
          }
          return false;
        },
        max_us);
    return r;
  }
  // 0 or the abort code; ~0u when unanswered.
  uint32_t write(uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
    const SdoReply r = request(encode_sdo_download(kOwn, index, sub, value, size));
    if (!r.answered) return ~0u;
    return r.abort ? r.value : 0u;
  }
  uint32_t write_real(uint16_t index, uint8_t sub, float v) { return write(index, sub, bits(v), 4); }
  uint32_t read(uint16_t index, uint8_t sub) {
    const SdoReply r = request(encode_sdo_upload_request(kOwn, index, sub));
    EXPECT_TRUE(r.answered && !r.abort) << std::hex << index << ":" << int(sub) << " abort " << r.value;
    return r.value;
  }
  float read_real(uint16_t index, uint8_t sub) { return real(read(index, sub)); }
  uint32_t state() { return read(0x2001, 1); }
  // Writes the move's arguments, then the controlword.
  uint32_t move(float q1, float q2, float D) {
    EXPECT_EQ(write_real(0x2000, 2, q1), 0u);
    EXPECT_EQ(write_real(0x2000, 3, q2), 0u);
    EXPECT_EQ(write_real(0x2000, 4, D), 0u);
    return write(0x2000, 1, static_cast<uint32_t>(motion::Command::kMove), 2);
  }

  ControlConfig cfg;
  Bus bus;
  hal::ManualClock clock;
  PaperReference ref;  // what a run without service follows; service mode must not
  Recorder obs;
  std::unique_ptr<Task> task;
  std::unique_ptr<task_rig::DropPort> drive_port;
  std::unique_ptr<drive::DriveSim> drives;
  std::vector<hal::CanFrame> tapped;
};

constexpr uint32_t kMoving = static_cast<uint32_t>(motion::MotionState::kMoving);
constexpr uint32_t kHolding = static_cast<uint32_t>(motion::MotionState::kHolding);
constexpr uint32_t kArrived = static_cast<uint32_t>(motion::MotionState::kArrived);

}  // namespace

// Catches: the law armed on a reference other than the measured pose (the
// paper's trajectory, a stale pose), a velocity reference at enable, a
// switching torque at enable, a run that ends after a cycle count.
// Bound: the hold arms with e = q - q_ref = 0, so alpha makes S1(0) = 0 and
// the first torque has no switching term: it is the nominal model's
// u0 = M0(q0) a0 + C0(q0, dq0) dq0 + G0(q0) with a0 = -dq0 ((n - 1)/tf + 2/T)
// (docs/motion.md, fault reset). So |u0 - G0(q0)| is at most what the
// measured speed requires, and zero at rest. The test computes u0 from the
// measured q0, dq0 with law::nominal_torque and requires the commanded
// torque to equal it within 1e-3 N m: at rest (G0(q0), what gravity needs)
// and from the paper's moving start (20 deg/s per joint).
void expect_hold_from_measured_pose(bool at_rest) {
  Rig r(service_config(), at_rest);
  ASSERT_TRUE(r.running());
  r.run_cycles(6000);  // past the configured tf (5 s): the run goes on
  ASSERT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.task->state(), TaskState::kRunning);
  const CycleRecord& c0 = r.obs.cycles[0];
  const law::Params& p = r.cfg.law;
  for (int i = 0; i < 2; ++i) EXPECT_EQ(c0.ref.q_rad[i], c0.m.q_rad[i]) << "joint " << i;
  Vec2 a0;
  for (int i = 0; i < 2; ++i) a0[i] = -c0.m.dq_radps[i] * ((p.n - 1.0f) / p.tf_s + 2.0f / p.T_s);
  const law::NominalConstants k = law::nominal_constants(p.nominal);
  const Vec2 u0 = law::nominal_torque(k, c0.m.q_rad, c0.m.dq_radps, a0);
  const Vec2 g0 = law::nominal_torque(k, c0.m.q_rad, Vec2{}, Vec2{});
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(c0.torque_Nm[i], u0[i], 1e-3f) << "joint " << i;
    if (at_rest) {
      EXPECT_NEAR(c0.torque_Nm[i], g0[i], 1e-3f) << "joint " << i;
    }
  }
  float max_err = 0.0f;
  for (const CycleRecord& c : r.obs.cycles) {
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(c.ref.q_rad[i], c0.m.q_rad[i]) << "k=" << c.k;
      ASSERT_EQ(c.ref.dq_radps[i], 0.0f) << "k=" << c.k;
      ASSERT_EQ(c.ref.ddq_radps2[i], 0.0f) << "k=" << c.k;
      max_err = std::fmax(max_err, std::fabs(c.m.q_rad[i] - c0.m.q_rad[i]));
    }
  }
  const float last_err = max_abs(r.obs.cycles.back().m.q_rad - c0.m.q_rad);
  std::printf("hold from %s: max |q - q0| %.4f rad, at %.1f s %.2e rad; u0 %.3f %.3f N m, G0 %.3f %.3f N m\n",
              at_rest ? "rest" : "moving", static_cast<double>(max_err),
              static_cast<double>(r.obs.cycles.size()) / 1000.0, static_cast<double>(last_err),
              static_cast<double>(c0.torque_Nm[0]), static_cast<double>(c0.torque_Nm[1]),
              static_cast<double>(g0[0]), static_cast<double>(g0[1]));
  EXPECT_LT(last_err, 0.01f) << "the hold does not return to the pose";
  EXPECT_EQ(r.state(), kHolding);
}

TEST(ServiceMode, HoldsTheMeasuredPoseAtRestWithZeroVelocityAndGravityTorqueAtEnable) {
  expect_hold_from_measured_pose(true);
}

TEST(ServiceMode, HoldsTheMeasuredPoseFromAMovingStartWithTheModelTorqueAtEnable) {
  expect_hold_from_measured_pose(false);
}

// Catches: a move not started by the write of 0x2000:1, an answer before
// the admission check accepted it, a move that does not arrive by tf, a
// wrong statusword, the supervisor's time-to-tf not reported.
TEST(ServiceMode, AMoveOverSdoIsMovingThenArrivesByTf) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(50);
  const Vec2 q0 = r.obs.cycles.back().m.q_rad;
  const float D = 1.0f;
  const size_t before = r.obs.cycles.size();
  ASSERT_EQ(r.move(q0[0] + 0.2f, q0[1] - 0.1f, D), 0u);
  // The answer waited for the torque check (8 samples per cycle: 257 samples).
  EXPECT_GE(r.obs.cycles.size() - before, 32u);
  EXPECT_EQ(r.state(), kMoving);
  EXPECT_GT(r.read_real(0x2001, 5), 0.5f * D);
  const size_t armed = r.obs.cycles.size();
  r.run_cycles(static_cast<size_t>(D * 1000.0f) + 5);
  EXPECT_EQ(r.state(), kArrived);
  const float e1 = r.read_real(0x2001, 6), e2 = r.read_real(0x2001, 7);
  EXPECT_LE(std::fabs(e1), r.cfg.motion_limits.arrival_tolerance_rad);
  EXPECT_LE(std::fabs(e2), r.cfg.motion_limits.arrival_tolerance_rad);
  // The reference is the target at rest from the move's arming on.
  const CycleRecord& last = r.obs.cycles.back();
  EXPECT_FLOAT_EQ(last.ref.q_rad[0], q0[0] + 0.2f);
  EXPECT_FLOAT_EQ(last.ref.q_rad[1], q0[1] - 0.1f);
  EXPECT_GT(r.obs.cycles.size(), armed);
  std::printf("move: answered after %zu cycles, %zu cycles in all, e(tf) %.2e %.2e rad\n", armed - before,
              r.obs.cycles.size(), static_cast<double>(e1), static_cast<double>(e2));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: a refusal answered with another abort code than docs/motion.md's,
// a refused move that changes the state, re-arms the law or moves the
// reference, and refusals not reported in 0x2001:2..4.
TEST(ServiceMode, EachAdmissionRefusalGivesItsAbortCodeAndChangesNothing) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(20);
  const Vec2 q0 = r.obs.cycles.back().m.q_rad;
  const Vec2 ref0 = r.obs.cycles.back().ref.q_rad;
  struct Case {
    const char* what;
    float q1, q2, D;
    uint32_t abort;
    motion::MoveRefusal refusal;
    uint32_t detail;
  };
  const Case cases[] = {
      {"q1 above its range", 4.0f, q0[1], 1.0f, 0x06090031u, motion::MoveRefusal::kTargetOutsideJointLimits, 0x100u},
      {"q2 below its range", q0[0], -4.0f, 1.0f, 0x06090032u, motion::MoveRefusal::kTargetOutsideJointLimits, 1u},
      {"D below D_min", q0[0], q0[1], 0.1f, 0x06090032u, motion::MoveRefusal::kDurationOutOfRange, 0u},
      {"D above D_max", q0[0], q0[1], 100.0f, 0x06090031u, motion::MoveRefusal::kDurationOutOfRange, 0x100u},
      {"torque above the limit", q0[0] + 3.0f > 3.4f ? q0[0] - 3.0f : q0[0] + 3.0f, q0[1], 0.5f, 0x06040043u,
       motion::MoveRefusal::kTorqueLimitExceeded, 0u},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const size_t k_before = r.obs.cycles.size();
    EXPECT_EQ(r.move(c.q1, c.q2, c.D), c.abort);
    EXPECT_EQ(r.state(), kHolding);
    EXPECT_EQ(r.read(0x2001, 2), static_cast<uint32_t>(motion::CommandRefusal::kMoveRefused));
    EXPECT_EQ(r.read(0x2001, 3), static_cast<uint32_t>(c.refusal));
    if (c.refusal != motion::MoveRefusal::kTorqueLimitExceeded) {
      EXPECT_EQ(r.read(0x2001, 4), c.detail);
    }
    EXPECT_EQ(r.read(0x2001, 10), 0u);
    for (size_t k = k_before; k < r.obs.cycles.size(); ++k) {
      ASSERT_EQ(r.obs.cycles[k].ref.q_rad[0], ref0[0]);
      ASSERT_EQ(r.obs.cycles[k].ref.q_rad[1], ref0[1]);
      // Not re-armed: the law's time goes on (a re-arming restarts it at 0).
      ASSERT_GT(r.obs.cycles[k].t_s, r.obs.cycles[k_before - 1].t_s);
    }
  }
  // Start state: an error limit below the move's error (a configuration write).
  ASSERT_EQ(r.write_real(0x2100, 20, 0.5f), 0u);
  r.run_cycles(5);
  EXPECT_EQ(r.move(q0[0] + (q0[0] > 0.0f ? -1.0f : 1.0f), q0[1], 2.0f), 0x08000022u);
  EXPECT_EQ(r.read(0x2001, 3), static_cast<uint32_t>(motion::MoveRefusal::kStartStateInvalid));
  EXPECT_EQ(r.read(0x2001, 4), static_cast<uint32_t>(law::Fault::kErrorOutOfRange));
  EXPECT_EQ(r.state(), kHolding);
  // Command refusals: an unknown controlword, a fault reset while not faulted.
  EXPECT_EQ(r.write(0x2000, 1, 6, 2), 0x06090030u);
  EXPECT_EQ(r.read(0x2001, 2), static_cast<uint32_t>(motion::CommandRefusal::kUnknownCommand));
  EXPECT_EQ(r.write(0x2000, 1, static_cast<uint32_t>(motion::Command::kFaultReset), 2), 0x08000022u);
  EXPECT_EQ(r.read(0x2001, 2), static_cast<uint32_t>(motion::CommandRefusal::kNotAllowedInState));
  EXPECT_EQ(r.state(), kHolding);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: configuration accepted while moving (the law would fault with
// kParamsChangedSinceArming or the move change under way), a refused write
// that keeps the new value.
TEST(ServiceMode, AConfigurationWriteWhileMovingIsRefusedAndChangesNothing) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(20);
  const Vec2 q0 = r.obs.cycles.back().m.q_rad;
  ASSERT_EQ(r.move(q0[0] + 0.2f, q0[1], 2.0f), 0u);
  ASSERT_EQ(r.state(), kMoving);
  const uint32_t tol = r.read(0x2101, 8);
  EXPECT_EQ(r.write_real(0x2101, 8, 0.02f), 0x08000022u);
  EXPECT_EQ(r.write_real(0x2100, 8, 20.0f), 0x08000022u);
  EXPECT_EQ(r.read(0x2101, 8), tol);
  EXPECT_EQ(r.read_real(0x2100, 8), r.cfg.law.v);
  EXPECT_EQ(r.read(0x2001, 2), static_cast<uint32_t>(motion::CommandRefusal::kBusyMoving));
  EXPECT_EQ(r.state(), kMoving);
  r.run_cycles(2100);
  EXPECT_EQ(r.state(), kArrived);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  // Once arrived the write is taken and the hold re-armed with it.
  EXPECT_EQ(r.write_real(0x2101, 8, 0.02f), 0u);
  EXPECT_EQ(r.read_real(0x2101, 8), 0.02f);
  r.run_cycles(50);
  EXPECT_EQ(r.state(), kHolding);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: a hold during a move that keeps the move's target (docs/motion.md:
// a hold stops at the measured pose), a stop command that leaves torque on,
// ends the run or stops serving SDO, torque or SYNC sent while stopped, a
// stop answered before its quick stop is on the bus.
TEST(ServiceMode, AHoldDuringAMoveHoldsTheMeasuredPoseAndAStopParksTheTaskServingSdo) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(20);
  const Vec2 q0 = r.obs.cycles.back().m.q_rad;
  ASSERT_EQ(r.move(q0[0] + 0.3f, q0[1], 2.0f), 0u);
  r.run_cycles(500);
  ASSERT_EQ(r.state(), kMoving);
  const size_t from = r.obs.cycles.size();
  ASSERT_EQ(r.write(0x2000, 1, static_cast<uint32_t>(motion::Command::kHold), 2), 0u);
  EXPECT_EQ(r.state(), kHolding);
  // The cycle that applied the hold re-armed on its own measurement.
  size_t k = from;
  while (k < r.obs.cycles.size() && r.obs.cycles[k].t_s != 0.0f) ++k;
  ASSERT_LT(k, r.obs.cycles.size()) << "no re-arming after the hold";
  EXPECT_EQ(r.obs.cycles[k].ref.q_rad[0], r.obs.cycles[k].m.q_rad[0]);
  EXPECT_EQ(r.obs.cycles[k].ref.q_rad[1], r.obs.cycles[k].m.q_rad[1]);
  EXPECT_LT(r.obs.cycles[k].ref.q_rad[0], q0[0] + 0.3f - 0.01f);
  const size_t before_stop = r.tapped.size();
  ASSERT_EQ(r.write(0x2000, 1, static_cast<uint32_t>(motion::Command::kStop), 2), 0u);
  // The answer follows both drives' quick-stop RPDO1s and their SYNC.
  size_t answer = before_stop, qs = 0;
  while (answer < r.tapped.size() && r.tapped[answer].id != cob_id(kCobSdoTx, kOwn)) {
    CommandPdo p;
    for (uint8_t node : r.cfg.node_id) {
      if (decode_rpdo1(r.tapped[answer], node, p) == DecodeStatus::kOk && p.controlword == kCwQuickStop) ++qs;
    }
    ++answer;
  }
  ASSERT_LT(answer, r.tapped.size());
  EXPECT_EQ(qs, 2u) << "the stop answered before its quick stop";
  EXPECT_EQ(r.tapped[answer - 1].id, kCobSync);
  // Two heartbeat timeouts later the task is alive, parked, serving SDO.
  const size_t cycles_at_stop = r.obs.cycles.size();
  const size_t after_stop = r.tapped.size();
  ASSERT_FALSE(r.run_until([&] { return r.task->done(); }, 2'000'000 + 2'000'000));
  EXPECT_EQ(r.task->state(), TaskState::kParked);
  EXPECT_EQ(r.state(), static_cast<uint32_t>(motion::MotionState::kStopped));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.obs.cycles.size(), cycles_at_stop);
  size_t heartbeats = 0;
  for (size_t n = after_stop; n < r.tapped.size(); ++n) {
    const hal::CanFrame& f = r.tapped[n];
    EXPECT_NE(f.id, kCobSync) << "a SYNC while stopped";
    for (uint8_t node : r.cfg.node_id) EXPECT_NE(f.id, cob_id(kCobRpdo1, node)) << "an RPDO1 while stopped";
    if (f.id == cob_id(kCobHeartbeat, kOwn)) ++heartbeats;
  }
  EXPECT_GT(heartbeats, 10u) << "the producer heartbeat stopped";
  for (int i = 0; i < 2; ++i) EXPECT_EQ(r.drives->state(i), DriveState::kQuickStopActive) << "drive " << i;
  for (uint8_t node : r.cfg.node_id) {
    CommandPdo p;
    bool found = false;
    for (auto it = r.tapped.rbegin(); it != r.tapped.rend() && !found; ++it) {
      found = decode_rpdo1(*it, node, p) == DecodeStatus::kOk;
    }
    ASSERT_TRUE(found);
    EXPECT_EQ(p.torque_raw, 0);
    EXPECT_EQ(p.controlword, kCwQuickStop);
  }
  // stop() (SIGINT) ends the parked run.
  r.task->stop();
  EXPECT_TRUE(r.task->done());
  EXPECT_EQ(r.task->state(), TaskState::kStopped);
}

namespace {

constexpr uint32_t kStopped = static_cast<uint32_t>(motion::MotionState::kStopped);
constexpr uint32_t kFaultedState = static_cast<uint32_t>(motion::MotionState::kFaulted);
constexpr uint32_t kIdleState = static_cast<uint32_t>(motion::MotionState::kIdle);

uint32_t command(Rig& r, motion::Command c) { return r.write(0x2000, 1, static_cast<uint32_t>(c), 2); }

// An EMCY of `node` on the bus (the task latches kEmcyReceived).
void emcy_from(Rig& r, uint8_t node, uint16_t code) {
  Emcy e;
  e.error_code = code;
  r.bus.port(2).send(encode_emcy(node, e));
}

// The task's SDO requests to `node` in tapped[from..]: (index, written
// controlword or 0x10000 for a read / another object's write).
struct WalkStep {
  uint16_t index;
  bool write;
  uint32_t value;
  size_t at;  // position in tapped
};
std::vector<WalkStep> requests_to(const Rig& r, uint8_t node, size_t from) {
  std::vector<WalkStep> out;
  for (size_t n = from; n < r.tapped.size(); ++n) {
    const hal::CanFrame& f = r.tapped[n];
    if (f.id != cob_id(kCobSdoRx, node) || f.dlc != 8) continue;
    const uint8_t ccs = f.data[0] >> 5;
    out.push_back({get_u16(&f.data[1]), ccs == 1, get_u32(&f.data[4]), n});
  }
  return out;
}

// The boot's walk of one drive from quick stop active, as task/drive_setup.hpp
// runs it: CST mode, its read-back, then statusword reads and the
// controlwords of transitions 12, 2, 3, 4 (disable voltage, shutdown,
// switch on, enable operation).
void expect_walk_from_quick_stop(const std::vector<WalkStep>& w, uint8_t node) {
  const std::vector<std::pair<uint16_t, bool>> want = {
      {kObjModesOfOperation, true}, {kObjModesDisplay, false}, {kObjStatusword, false},
      {kObjControlword, true},      {kObjStatusword, false},  {kObjControlword, true},
      {kObjStatusword, false},      {kObjControlword, true},  {kObjStatusword, false},
      {kObjControlword, true},      {kObjStatusword, false}};
  ASSERT_EQ(w.size(), want.size()) << "node " << int(node);
  std::vector<uint32_t> cws;
  for (size_t n = 0; n < w.size(); ++n) {
    EXPECT_EQ(w[n].index, want[n].first) << "node " << int(node) << " request " << n;
    EXPECT_EQ(w[n].write, want[n].second) << "node " << int(node) << " request " << n;
    if (w[n].index == kObjControlword) cws.push_back(w[n].value & 0xFFFFu);
  }
  EXPECT_EQ(cws, (std::vector<uint32_t>{kCwDisableVoltage, kCwShutdown, kCwSwitchOn, kCwEnableOperation}))
      << "node " << int(node);
}

// What the first cycle after an arming on the measured pose commands: the
// nominal model's u0 = M0(q0) a0 + C0(q0, dq0) dq0 + G0(q0),
// a0 = -dq0 ((n - 1)/tf + 2/T) (expect_hold_from_measured_pose).
Vec2 hold_torque(const law::Params& p, const CycleRecord& c) {
  Vec2 a0;
  for (int i = 0; i < 2; ++i) a0[i] = -c.m.dq_radps[i] * ((p.n - 1.0f) / p.tf_s + 2.0f / p.T_s);
  return law::nominal_torque(law::nominal_constants(p.nominal), c.m.q_rad, c.m.dq_radps, a0);
}

// The first cycle at or after `from` re-armed on its own measurement (law
// time 0, reference = measured q at rest) and its torque the hold's u0
// within 1e-3 N m (float rounding of the same formula in the law and here):
// the step from the zero torque of the quick stop is u0, bounded from both
// sides. Returns its index.
size_t expect_fresh_hold(const Rig& r, size_t from) {
  EXPECT_LT(from, r.obs.cycles.size());
  if (from >= r.obs.cycles.size()) return from;
  const CycleRecord& c = r.obs.cycles[from];
  EXPECT_EQ(c.k, 0u);
  EXPECT_EQ(c.t_s, 0.0f);
  const Vec2 u0 = hold_torque(r.cfg.law, c);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(c.ref.q_rad[i], c.m.q_rad[i]) << "joint " << i;
    EXPECT_EQ(c.ref.dq_radps[i], 0.0f) << "joint " << i;
    EXPECT_NEAR(c.torque_Nm[i], u0[i], 1e-3f) << "joint " << i;
  }
  EXPECT_GT(max_abs(u0), 0.1f) << "a pose where gravity needs torque: a zero command would pass too";
  return from;
}

}  // namespace

// Catches: a fault that ends the run in service mode, a fault not reported
// in 0x2001 (code, node), the SDO server stopping with it, torque or SYNC
// after it, a command other than a fault reset taken while faulted (a stop
// that would hide the fault).
TEST(ServiceMode, AFaultParksTheTaskFaultedWithCodeAndNodeReadableBySdo) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(50);
  emcy_from(r, r.cfg.node_id[1], 0x3210);
  ASSERT_TRUE(r.run_until([&] { return r.task->state() == TaskState::kParked; }, 100'000));
  const size_t after = r.tapped.size();
  ASSERT_FALSE(r.run_until([&] { return r.task->done(); }, 1'500'000));
  EXPECT_EQ(r.task->state(), TaskState::kParked);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kEmcyReceived);
  EXPECT_EQ(r.task->fault().node, r.cfg.node_id[1]);
  EXPECT_EQ(r.state(), kFaultedState);
  EXPECT_EQ(r.read(0x2001, 8), static_cast<uint32_t>(TaskFault::kEmcyReceived));
  EXPECT_EQ(r.read(0x2001, 9), uint32_t{r.cfg.node_id[1]});
  for (size_t n = after; n < r.tapped.size(); ++n) {
    EXPECT_NE(r.tapped[n].id, kCobSync) << "a SYNC while faulted";
    for (uint8_t node : r.cfg.node_id) EXPECT_NE(r.tapped[n].id, cob_id(kCobRpdo1, node));
  }
  for (int i = 0; i < 2; ++i) EXPECT_EQ(r.drives->state(i), DriveState::kQuickStopActive) << "drive " << i;
  const Vec2 q = r.obs.cycles.back().m.q_rad;
  EXPECT_EQ(r.move(q[0] + 0.1f, q[1], 2.0f), 0x08000022u);
  EXPECT_EQ(command(r, motion::Command::kHold), 0x08000022u);
  EXPECT_EQ(command(r, motion::Command::kStop), 0x08000022u);
  EXPECT_EQ(r.read(0x2001, 2), static_cast<uint32_t>(motion::CommandRefusal::kNotAllowedInState));
  EXPECT_EQ(r.state(), kFaultedState);
  EXPECT_EQ(r.read(0x2001, 8), static_cast<uint32_t>(TaskFault::kEmcyReceived));
  EXPECT_EQ(r.obs.faults.size(), 1u);
}

// Catches: a fault reset that does not walk the drives (they stay in quick
// stop active: the next cycle would fault kDriveLeftOperationEnabled), a
// second copy of the walk that differs from the boot's, a re-armed run that
// is not a fresh start (law time, reference, plausibility state: a fault at
// the first cycle), the answer sent before the walk ended, a torque jump.
TEST(ServiceMode, AFaultResetWalksTheDrivesAgainAndReArmsOnTheMeasuredPose) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(50);
  emcy_from(r, r.cfg.node_id[0], 0x3210);
  ASSERT_TRUE(r.run_until([&] { return r.task->state() == TaskState::kParked; }, 100'000));
  r.run_until([] { return false; }, 200'000);
  const size_t cycles_before = r.obs.cycles.size();
  const uint32_t done_before = r.task->cycles_done();
  const size_t from = r.tapped.size();
  ASSERT_EQ(command(r, motion::Command::kFaultReset), 0u);
  EXPECT_EQ(r.task->state(), TaskState::kRunning);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  const std::vector<WalkStep> w1 = requests_to(r, r.cfg.node_id[0], from);
  const std::vector<WalkStep> w2 = requests_to(r, r.cfg.node_id[1], from);
  expect_walk_from_quick_stop(w1, r.cfg.node_id[0]);
  expect_walk_from_quick_stop(w2, r.cfg.node_id[1]);
  ASSERT_FALSE(w1.empty() || w2.empty());
  EXPECT_LT(w1.back().at, w2.front().at) << "the drives walked one after the other, as at boot";
  // No SYNC before the walk ended; the answer after the first cycle's SYNC.
  size_t first_sync = from;
  while (first_sync < r.tapped.size() && r.tapped[first_sync].id != kCobSync) ++first_sync;
  EXPECT_GT(first_sync, w2.back().at);
  size_t answer = from;
  while (answer < r.tapped.size() && r.tapped[answer].id != cob_id(kCobSdoTx, kOwn)) ++answer;
  EXPECT_GT(answer, first_sync) << "the reset answered before it took effect";
  ASSERT_GT(r.obs.cycles.size(), cycles_before);
  expect_fresh_hold(r, cycles_before);
  r.run_cycles(2000);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.state(), kHolding);
  EXPECT_EQ(r.read(0x2001, 8), 0u);
  EXPECT_EQ(r.task->cycles_done(), done_before + (r.obs.cycles.size() - cycles_before));
  // And moves again.
  const Vec2 q = r.obs.cycles.back().m.q_rad;
  ASSERT_EQ(r.move(q[0] + 0.2f, q[1], 1.0f), 0u);
  r.run_cycles(1100);
  EXPECT_EQ(r.state(), kArrived);
}

// Catches: a fault reset taken while not faulted (a walk, a state change),
// a move while stopped, a hold from stopped that re-enables without a walk
// or does not re-arm on the measured pose, a heartbeat not watched while
// stopped.
TEST(ServiceMode, WhileStoppedAFaultResetIsRefusedAHoldWalksAndAMissingHeartbeatFaults) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(50);
  ASSERT_EQ(command(r, motion::Command::kStop), 0u);
  ASSERT_EQ(r.task->state(), TaskState::kParked);
  size_t from = r.tapped.size();
  EXPECT_EQ(command(r, motion::Command::kFaultReset), 0x08000022u);
  EXPECT_EQ(r.read(0x2001, 2), static_cast<uint32_t>(motion::CommandRefusal::kNotAllowedInState));
  const Vec2 q = r.obs.cycles.back().m.q_rad;
  EXPECT_EQ(r.move(q[0] + 0.1f, q[1], 2.0f), 0x08000022u);
  EXPECT_EQ(command(r, motion::Command::kWaypointsStart), 0x08000022u);
  EXPECT_EQ(r.state(), kStopped);
  EXPECT_EQ(r.task->state(), TaskState::kParked);
  for (uint8_t node : r.cfg.node_id) EXPECT_TRUE(requests_to(r, node, from).empty()) << "a walk of node " << int(node);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(r.drives->state(i), DriveState::kQuickStopActive);
  // A hold brings it back: the walk, then the hold on the measured pose.
  const size_t cycles_before = r.obs.cycles.size();
  from = r.tapped.size();
  ASSERT_EQ(command(r, motion::Command::kHold), 0u);
  expect_walk_from_quick_stop(requests_to(r, r.cfg.node_id[0], from), r.cfg.node_id[0]);
  expect_walk_from_quick_stop(requests_to(r, r.cfg.node_id[1], from), r.cfg.node_id[1]);
  expect_fresh_hold(r, cycles_before);
  r.run_cycles(200);
  EXPECT_EQ(r.state(), kHolding);
  // Stopped again; drive 2's heartbeat goes missing.
  ASSERT_EQ(command(r, motion::Command::kStop), 0u);
  r.drive_port->drop_id = cob_id(kCobHeartbeat, r.cfg.node_id[1]);
  ASSERT_TRUE(r.run_until([&] { return r.task->fault().fault != TaskFault::kNone; },
                          uint64_t{r.cfg.heartbeat_timeout_ms} * 1000u + 500'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kHeartbeatLost);
  EXPECT_EQ(r.task->state(), TaskState::kParked);
  EXPECT_EQ(r.state(), kFaultedState);
  EXPECT_EQ(r.read(0x2001, 8), static_cast<uint32_t>(TaskFault::kHeartbeatLost));
  EXPECT_EQ(r.read(0x2001, 9), uint32_t{r.cfg.node_id[1]});
}

// Catches: a reset in real-time pacing that keeps the old period grid or
// law time (the first cycle after the walk would not be k = 0, or SYNCs
// would burst to catch up the parked time), the same fresh hold as in
// lockstep.
TEST(ServiceMode, AFaultResetInPeriodicPacingRestartsThePeriodGridAndTheLawTime) {
  ControlConfig c = service_config();
  c.lockstep = false;
  Rig r(c);
  ASSERT_TRUE(r.running());
  r.run_cycles(50);
  emcy_from(r, r.cfg.node_id[1], 0x3210);
  ASSERT_TRUE(r.run_until([&] { return r.task->state() == TaskState::kParked; }, 100'000));
  r.run_until([] { return false; }, 300'000);  // 300 periods parked
  const size_t cycles_before = r.obs.cycles.size();
  const uint64_t syncs_before = r.task->syncs_sent();
  ASSERT_EQ(command(r, motion::Command::kFaultReset), 0u);
  expect_fresh_hold(r, cycles_before);
  const uint64_t t0 = r.clock.now_us();
  r.run_cycles(100);
  const uint64_t periods = (r.clock.now_us() - t0) / 1000u;
  // One SYNC per period from the walk's end, none for the parked time: the
  // SYNCs since the reset are the 100 cycles' periods plus those before t0
  // (the pacing's first SYNC at the walk's end and the first cycle's, whose
  // completion answered the reset): at most 3 more than the periods.
  const uint64_t syncs = r.task->syncs_sent() - syncs_before;
  std::printf("periodic reset: %llu SYNCs in %llu periods after the answer\n",
              static_cast<unsigned long long>(syncs), static_cast<unsigned long long>(periods));
  EXPECT_GE(syncs, periods);
  EXPECT_LE(syncs, periods + 3u);
  EXPECT_EQ(r.obs.cycles.back().k, r.obs.cycles[cycles_before].k + (r.obs.cycles.size() - 1 - cycles_before));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.state(), kHolding);
}

// Catches: a fault in the walk after a reset that is lost (first fault wins
// across episodes) or ends the run, the reset answered as done anyway, a
// fault the supervisor does not report because it was idle in the walk.
TEST(ServiceMode, AFaultDuringTheWalkAfterAResetLatchesAgainAndASecondResetRecovers) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(50);
  emcy_from(r, r.cfg.node_id[1], 0x3210);
  ASSERT_TRUE(r.run_until([&] { return r.task->state() == TaskState::kParked; }, 100'000));
  r.drive_port->drop_id = cob_id(kCobSdoTx, r.cfg.node_id[0]);  // drive 1's SDO answers lost
  const SdoReply a = r.request(encode_sdo_download(kOwn, 0x2000, 1, static_cast<uint32_t>(motion::Command::kFaultReset), 2),
                               uint64_t{r.cfg.sdo_timeout_ms} * 1000u + 500'000);
  ASSERT_TRUE(a.answered);
  EXPECT_TRUE(a.abort);
  EXPECT_EQ(a.value, task::kResetAbortWalkFailed);
  EXPECT_EQ(r.task->state(), TaskState::kParked);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kSdoTimeout);
  EXPECT_EQ(r.task->fault().state, TaskState::kConfigure);
  EXPECT_EQ(r.state(), kFaultedState);
  EXPECT_EQ(r.read(0x2001, 8), static_cast<uint32_t>(TaskFault::kSdoTimeout));
  EXPECT_EQ(r.read(0x2001, 9), uint32_t{r.cfg.node_id[0]});
  EXPECT_EQ(r.obs.faults.size(), 2u);
  r.drive_port->drop_id = 0xFFFFFFFFu;
  const size_t cycles_before = r.obs.cycles.size();
  ASSERT_EQ(command(r, motion::Command::kFaultReset), 0u);
  expect_fresh_hold(r, cycles_before);
  r.run_cycles(100);
  EXPECT_EQ(r.state(), kHolding);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: a reset that walks while the port is bus-off (nothing could
// leave it), a refusal without its documented code, a bus-off that can
// never be reset once the port recovered.
TEST(ServiceMode, AFaultResetOfABusOffIsRefusedUntilThePortRecovers) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(50);
  r.bus.port(0).set_bus_state(hal::BusState::kBusOff);
  hal::CanFrame err;
  err.flags = hal::kCanFlagError;
  r.bus.port(2).send(err);
  ASSERT_TRUE(r.run_until([&] { return r.task->state() == TaskState::kParked; }, 100'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kBusOff);
  EXPECT_EQ(r.read(0x2001, 8), static_cast<uint32_t>(TaskFault::kBusOff));
  EXPECT_EQ(r.read(0x2001, 9), 0xFFu) << "INTEGER8 -1: a fault of no drive";
  const size_t from = r.tapped.size();
  EXPECT_EQ(command(r, motion::Command::kFaultReset), 0x06060000u);
  EXPECT_EQ(r.read(0x2001, 2), static_cast<uint32_t>(motion::CommandRefusal::kNotResettable));
  EXPECT_EQ(r.state(), kFaultedState);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kBusOff);
  for (uint8_t node : r.cfg.node_id) EXPECT_TRUE(requests_to(r, node, from).empty());
  r.bus.port(0).set_bus_state(hal::BusState::kErrorActive);
  const size_t cycles_before = r.obs.cycles.size();
  ASSERT_EQ(command(r, motion::Command::kFaultReset), 0u);
  expect_fresh_hold(r, cycles_before);
}

// Catches: the parking leaking into a run without service mode: a fault
// there still ends the run (the process exits with it), a stop() too.
TEST(ServiceMode, WithoutServiceModeAFaultStillEndsTheRun) {
  ControlConfig c = service_config();
  c.service = false;
  Rig r(c);
  ASSERT_TRUE(r.running());
  r.run_cycles(50);
  emcy_from(r, r.cfg.node_id[1], 0x3210);
  ASSERT_TRUE(r.run_until([&] { return r.task->done(); }, 100'000));
  EXPECT_EQ(r.task->state(), TaskState::kFaulted);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kEmcyReceived);
  const size_t n = r.tapped.size();
  r.run_until([] { return false; }, 1'500'000);
  for (size_t k = n; k < r.tapped.size(); ++k) EXPECT_NE(r.tapped[k].id, cob_id(kCobHeartbeat, kOwn));
}

// Catches: a configuration value that validate() refuses being stored, a
// status answered with the wrong abort code or direction.
TEST(ServiceMode, ConfigurationWritesAreValidatedByTheSameValidateAndMapped) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(5);
  struct Case {
    const char* what;
    uint16_t index;
    uint8_t sub;
    float v;
    uint32_t abort;
  };
  const Case cases[] = {
      {"T not before tf (5)", 0x2100, 2, 6.0f, 0x06040043u},
      {"n not above 1 (2)", 0x2100, 1, 0.5f, 0x06090032u},
      {"tf above 1000 s (18)", 0x2100, 3, 2000.0f, 0x06090031u},
      {"error limit above (14)", 0x2100, 20, 30.0f, 0x06090031u},
      {"error limit below (14)", 0x2100, 20, -1.0f, 0x06090032u},
      {"period below (20)", 0x2100, 13, -1.0f, 0x06090032u},
      {"joint range empty (2)", 0x2101, 1, 3.6f, 0x06090036u},
      {"joint bound above 10 (3)", 0x2101, 2, 11.0f, 0x06090031u},
      {"joint bound below -10 (3)", 0x2101, 1, -11.0f, 0x06090032u},
      {"D_max above 1000 s (6)", 0x2101, 6, 2000.0f, 0x06090031u},
      {"torque limit not positive (7)", 0x2101, 7, 0.0f, 0x06090032u},
      {"non-finite (1)", 0x2101, 8, NAN, 0x06090030u},
      {"non-finite law (1)", 0x2100, 2, INFINITY, 0x06090030u},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const uint32_t old = r.read(c.index, c.sub);
    EXPECT_EQ(r.write_real(c.index, c.sub, c.v), c.abort);
    EXPECT_EQ(r.read(c.index, c.sub), old);
  }
  // An integer field: beta_p1 even (6).
  EXPECT_EQ(r.write(0x2100, 4, 4, 4), 0x06090030u);
  EXPECT_EQ(r.read(0x2100, 4), static_cast<uint32_t>(r.cfg.law.beta_p1));
  r.run_cycles(5);
  EXPECT_EQ(r.state(), kHolding);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// With delay compensation the law predicts over law.period_s, so the
// period must be the task's (1/rate_hz as a float). Catches: a write of
// 0x2100:13 that leaves the predictor on another period, delay
// compensation switched on over a stale period, a check that also refuses
// the period while compensation is off (the law ignores it then), and a
// start that accepts a configuration whose period is not the rate.
TEST(ServiceMode, WithDelayCompensationThePeriodMustBeTheTasksAndAWriteOutsideItIsRefused) {
  ControlConfig c = service_config();
  c.law.delay_periods = 1;
  c.law.period_s = task_period_s(c.rate_hz);
  ControlConfig wrong = c;
  wrong.law.period_s = 2.0f * c.law.period_s;
  EXPECT_EQ(validate(wrong), ConfigStatus::kLawPeriodNotTheRate);
  EXPECT_EQ(validate(c), ConfigStatus::kOk);
  Rig r(c);
  ASSERT_TRUE(r.running());
  const float h = c.law.period_s;
  EXPECT_EQ(r.write_real(0x2100, 13, 2.0f * h), 0x06090031u);
  EXPECT_EQ(r.write_real(0x2100, 13, 0.5f * h), 0x06090032u);
  EXPECT_EQ(r.read_real(0x2100, 13), h);
  EXPECT_EQ(r.write_real(0x2100, 13, h), 0u);
  ASSERT_EQ(r.write(0x2100, 12, 0, 4), 0u);  // compensation off: the period is free
  EXPECT_EQ(r.write_real(0x2100, 13, 2.0f * h), 0u);
  EXPECT_EQ(r.write(0x2100, 12, 1, 4), 0x06090031u);  // on again over a period above the task's
  EXPECT_EQ(r.read(0x2100, 12), 0u);
  r.run_cycles(5);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: a malformed request that changes a value or the state, a wrong
// CiA 301 abort code, a request left unanswered.
TEST(ServiceMode, MalformedRequestsGiveTheCia301AbortAndChangeNothing) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(5);
  const uint32_t q1 = r.read(0x2000, 2);
  hal::CanFrame shortf = encode_sdo_download(kOwn, 0x2000, 2, bits(1.0f), 4);
  shortf.dlc = 6;
  SdoReply a = r.request(shortf);
  ASSERT_TRUE(a.answered);
  EXPECT_TRUE(a.abort);
  EXPECT_EQ(a.value, kSdoAbortCommand);
  EXPECT_EQ(r.read(0x2000, 2), q1);
  hal::CanFrame bad = encode_sdo_upload_request(kOwn, 0x2000, 2);
  bad.data[0] = 0xE0;  // ccs 7: no such command specifier
  a = r.request(bad);
  EXPECT_TRUE(a.answered && a.abort && a.value == kSdoAbortCommand);
  EXPECT_EQ(r.write(0x2004, 1, 0, 4), kSdoAbortNoObject);
  EXPECT_EQ(r.write(0x2000, 5, 0, 4), kSdoAbortNoSubindex);
  EXPECT_EQ(r.request(encode_sdo_upload_request(kOwn, 0x2000, 5)).value, kSdoAbortNoSubindex);
  EXPECT_EQ(r.write_real(0x2000, 2, NAN), 0x06090030u);
  EXPECT_EQ(r.write_real(0x2000, 4, -INFINITY), 0x06090030u);
  EXPECT_EQ(r.read(0x2000, 2), q1);
  EXPECT_EQ(r.read(0x2001, 2), static_cast<uint32_t>(motion::CommandRefusal::kNonFiniteValue));
  EXPECT_EQ(r.write(0x2000, 2, 0, 2), kSdoAbortLength);
  EXPECT_EQ(r.write(0x2001, 1, 2, 1), kSdoAbortReadOnly);
  EXPECT_EQ(r.state(), kHolding);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: the SDO server's or the waypoint RPDO's id missing from the
// receive list (the SocketCAN and FDCAN filters would drop every request or
// point), an own id that is a drive's, a task without service mode
// accepting the option, service mode with a cycle count.
TEST(ServiceMode, ReceiveListConfigurationAndBuildChecks) {
  const uint8_t nodes[2] = {1, 2};
  const task::RxIds l = task::rx_ids(nodes, kOwn);
  const task::RxIds drives_only = task::rx_ids(nodes);
  ASSERT_EQ(l.count, drives_only.count + 2);
  EXPECT_EQ(l.id[l.count - 2], 0x67Fu);
  EXPECT_EQ(l.id[l.count - 1], 0x27Fu);
  for (size_t k = 0; k < drives_only.count; ++k) {
    EXPECT_NE(drives_only.id[k], 0x67Fu);
    EXPECT_NE(drives_only.id[k], 0x27Fu);
  }
  EXPECT_EQ(task::rx_ids(nodes, 0).count, 0u);
  ControlConfig c = service_config();
  EXPECT_EQ(validate(c), ConfigStatus::kOk);
  c.cycles = 10;
  EXPECT_EQ(validate(c), ConfigStatus::kServiceWithCycleCount);
  c = service_config();
  c.motion_limits.torque_limit_Nm = -1.0f;
  EXPECT_EQ(validate(c), ConfigStatus::kInvalidMotionParams);
  Bus bus;
  hal::ManualClock clock;
  PaperReference ref;
  Recorder obs;
  const ControlConfig sc = service_config();
  ControlTask<Bus::Port, hal::ManualClock, Recorder> plain(bus.port(0), clock, sc, ref, obs);
  plain.start();
  EXPECT_EQ(plain.fault().fault, TaskFault::kInvalidConfig);
  EXPECT_EQ(plain.fault().detail, static_cast<uint32_t>(ConfigStatus::kServiceNotBuiltIn));
}

// Catches: the code's abort table and docs/motion.md's tables disagreeing
// (a row missing on either side, another code, the above/below order).
TEST(ServiceMode, AbortTableIsTheDocsTable) {
  std::ifstream in(FTSMC_DOCS_MOTION);
  ASSERT_TRUE(in) << FTSMC_DOCS_MOTION;
  std::string line;
  bool in_section = false;
  task::RefusalKind table_kind = task::RefusalKind::kCommand;
  bool status_table = false;
  // (kind, code) -> the abort codes of its docs rows, in row order.
  std::map<std::pair<int, int>, std::vector<std::vector<uint32_t>>> docs;
  std::map<std::pair<int, int>, bool> zero_row;  // the row names "0 with" (ParamStatus 20)
  const std::regex code_re("0x[0-9A-Fa-f]{8}");
  const std::regex lead_re("^\\s*(\\d+)(?:/(\\d+))?\\b");
  while (std::getline(in, line)) {
    if (line.rfind("### SDO abort codes", 0) == 0) in_section = true;
    if (!in_section || line.size() < 2 || line[0] != '|' || line.find("---") != std::string::npos) continue;
    const size_t bar = line.find('|', 1);
    std::string left = line.substr(1, bar - 1), right = line.substr(bar + 1);
    if (left.find("ParamStatus") != std::string::npos && right.find("abort") != std::string::npos) {
      status_table = true;
      table_kind = task::RefusalKind::kParam;
      continue;
    }
    if (left.find("LimitsStatus") != std::string::npos && right.find("abort") != std::string::npos) {
      status_table = true;
      table_kind = task::RefusalKind::kLimits;
      continue;
    }
    if (left.find("refusal") != std::string::npos && right.find("abort code") != std::string::npos) continue;
    task::RefusalKind kind = table_kind;
    if (!status_table) {
      static const std::pair<const char*, task::RefusalKind> prefixes[] = {
          {"CommandRefusal", task::RefusalKind::kCommand},
          {"MoveRefusal", task::RefusalKind::kMove},
          {"WaypointRefusal", task::RefusalKind::kWaypoint}};
      bool found = false;
      for (const auto& p : prefixes) {
        const size_t at = left.find(p.first);
        if (at != std::string::npos) {
          kind = p.second;
          left = left.substr(at + std::strlen(p.first));
          found = true;
        }
      }
      if (!found) continue;  // 0x1010 / 0x1011: not a refusal enum
    }
    std::vector<uint32_t> codes;
    for (std::sregex_iterator it(right.begin(), right.end(), code_re), end; it != end; ++it) {
      codes.push_back(static_cast<uint32_t>(std::stoul(it->str(), nullptr, 16)));
    }
    ASSERT_FALSE(codes.empty()) << line;
    left = std::regex_replace(left, std::regex("\\([^)]*\\)"), "");
    std::stringstream items(left);
    std::string item;
    while (std::getline(items, item, ',')) {
      std::smatch m;
      if (!std::regex_search(item, m, lead_re)) continue;
      for (int g = 1; g <= 2; ++g) {
        if (!m[g].matched) continue;
        const std::pair<int, int> key{static_cast<int>(kind), std::stoi(m[g].str())};
        docs[key].push_back(codes);
        if (item.find("0 with") != std::string::npos) zero_row[key] = true;
      }
    }
  }
  ASSERT_GT(docs.size(), 40u);
  std::set<std::pair<int, int>> in_code;
  for (const task::RefusalAbort& r : task::kRefusalAborts) {
    const std::pair<int, int> key{static_cast<int>(r.kind), r.code};
    in_code.insert(key);
    SCOPED_TRACE(testing::Message() << "kind " << key.first << " code " << key.second);
    ASSERT_TRUE(docs.count(key)) << "not in docs/motion.md";
    for (const std::vector<uint32_t>& codes : docs[key]) {
      if (codes.size() == 2) {
        EXPECT_EQ(r.above, codes[0]);
        EXPECT_EQ(r.below, codes[1]);
      } else if (zero_row[key] && docs[key].size() > 1) {
        EXPECT_EQ(r.at_zero, codes[0]);
      } else {
        EXPECT_EQ(r.above, codes[0]);
        EXPECT_EQ(r.below, codes[0]);
        EXPECT_EQ(r.at_zero, codes[0]);
      }
    }
  }
  for (const auto& d : docs) EXPECT_TRUE(in_code.count(d.first)) << d.first.first << "/" << d.first.second;
}

// ---- the configuration record: 0x1010 store, 0x1011 restore defaults,
// 0x2102 the source at start. A restart is a new task on the same storage.
namespace {

constexpr uint32_t kSave = 0x65766173;  // "save"
constexpr uint32_t kLoad = 0x64616F6C;  // "load"
constexpr uint32_t kSource = static_cast<uint32_t>(motion::ConfigSource::kStored);

struct Storage {
  using Slots = hal::MemorySlots<256>;
  Slots slots;
  hal::RecordStore<Slots> records{slots, motion::kConfigVersion};
  task::ConfigStorage storage = task::config_storage(records);
  bool same_bytes(const Slots& other) const { return std::memcmp(slots.bytes, other.bytes, sizeof slots.bytes) == 0; }
};

uint32_t source(motion::ConfigSource s) { return static_cast<uint32_t>(s); }

// v of the bus tuning plus one: valid, and not the default.
float changed_v() { return service_config().law.v + 1.0f; }

}  // namespace

// Catches: a store that does not write the configuration in use (the
// written v), a start that ignores the stored record (v back to
// ControlConfig's) or reports another source in 0x2102, reads of
// 0x1010:1 / 0x1011:1 other than CiA 301's 1.
TEST(ServiceStore, AStoredVIsInUseAfterARestartAndReportedAsStored) {
  Storage st;
  {
    Rig r(service_config(), true, &st.storage);
    EXPECT_EQ(r.read(0x2102, 1), source(motion::ConfigSource::kDefaultsEmpty));
    EXPECT_EQ(r.read(0x1010, 1), 1u);
    EXPECT_EQ(r.read(0x1011, 1), 1u);
    ASSERT_TRUE(r.running());
    ASSERT_EQ(r.write_real(0x2100, 8, changed_v()), 0u);
    EXPECT_EQ(r.write(0x1010, 1, kSave, 4), 0u);
  }
  Rig r(service_config(), true, &st.storage);
  EXPECT_EQ(r.read(0x2102, 1), kSource);
  EXPECT_EQ(r.read(0x2102, 2), 0u);
  EXPECT_EQ(r.read_real(0x2100, 8), changed_v());
  ASSERT_TRUE(r.running());
  EXPECT_EQ(r.read_real(0x2100, 8), changed_v());
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// A record stored with delay compensation at 1 kHz, loaded by a task at
// 500 Hz: its period would not elapse there. Catches: a start that uses it
// (the predictor on 1 ms while 2 ms elapse) or reports it as stored; and,
// from the other side, a check that rejects the record at its own rate.
TEST(ServiceStore, ARecordWithDelayCompensationForAnotherRateGivesTheDefaultsWithOtherPeriod) {
  Storage st;
  ControlConfig c = service_config();
  c.law.delay_periods = 1;
  c.law.period_s = task_period_s(c.rate_hz);
  {
    Rig r(c, true, &st.storage);
    ASSERT_TRUE(r.running());
    ASSERT_EQ(r.write_real(0x2100, 8, changed_v()), 0u);
    ASSERT_EQ(r.write(0x1010, 1, kSave, 4), 0u);
  }
  ControlConfig slow = c;
  slow.rate_hz = 500;
  slow.law.period_s = task_period_s(slow.rate_hz);
  {
    Rig r(slow, true, &st.storage);
    EXPECT_EQ(r.read(0x2102, 1), source(motion::ConfigSource::kDefaultsOtherPeriod));
    EXPECT_EQ(r.read_real(0x2100, 13), slow.law.period_s);
    EXPECT_EQ(r.read_real(0x2100, 8), slow.law.v);
    ASSERT_TRUE(r.running());
    EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  }
  Rig r(c, true, &st.storage);
  EXPECT_EQ(r.read(0x2102, 1), kSource);
  EXPECT_EQ(r.read_real(0x2100, 8), changed_v());
}

// Catches: 0x1011 that changes the configuration in use at once (CiA 301:
// after the next reset), that stores anything but the defaults, or that
// leaves the stored record in place.
TEST(ServiceStore, RestoreDefaultsThenARestartGivesTheDefaults) {
  Storage st;
  {
    Rig r(service_config(), true, &st.storage);
    ASSERT_TRUE(r.running());
    ASSERT_EQ(r.write_real(0x2100, 8, changed_v()), 0u);
    ASSERT_EQ(r.write(0x1010, 1, kSave, 4), 0u);
    EXPECT_EQ(r.write(0x1011, 1, kLoad, 4), 0u);
    EXPECT_EQ(r.read_real(0x2100, 8), changed_v());  // in use until the restart
  }
  Rig r(service_config(), true, &st.storage);
  EXPECT_EQ(r.read_real(0x2100, 8), service_config().law.v);
  EXPECT_EQ(r.read(0x2102, 1), kSource);  // the defaults, as the stored record
}

// Catches: a record with a changed byte used (or half used) instead of the
// defaults, a corrupt record reported as empty or stored.
TEST(ServiceStore, ACorruptedRecordGivesTheDefaultsWithDefaultsCorrupt) {
  Storage st;
  {
    Rig r(service_config(), true, &st.storage);
    ASSERT_EQ(r.write_real(0x2100, 8, changed_v()), 0u);
    ASSERT_EQ(r.write(0x1010, 1, kSave, 4), 0u);
  }
  int flipped = 0;
  for (auto& slot : st.slots.bytes) {
    if (slot[0] == 0xFFu) continue;  // erased: no record
    slot[hal::kRecordHeaderBytes + 28] ^= 0x01u;  // inside v's bits
    ++flipped;
  }
  ASSERT_EQ(flipped, 1);
  Rig r(service_config(), true, &st.storage);
  EXPECT_EQ(r.read(0x2102, 1), source(motion::ConfigSource::kDefaultsCorrupt));
  EXPECT_EQ(r.read_real(0x2100, 8), service_config().law.v);
}

// Catches: a store or restore under another signature, a store while a
// move is under way, a backend failure answered as success or that loses
// the previous record; each refusal with its docs/motion.md abort code.
TEST(ServiceStore, WrongSignatureStoreWhileMovingAndBackendFailureAreRefusedAndChangeNothing) {
  Storage st;
  {
    Rig r(service_config(), true, &st.storage);
    ASSERT_TRUE(r.running());
    r.run_cycles(20);
    ASSERT_EQ(r.write(0x1010, 1, kSave, 4), 0u);  // the bus tuning's v, stored
    ASSERT_EQ(r.write_real(0x2100, 8, changed_v()), 0u);
    const Storage::Slots before = st.slots;
    EXPECT_EQ(r.write(0x1010, 1, kLoad, 4), 0x08000020u);
    EXPECT_EQ(r.write(0x1011, 1, kSave, 4), 0x08000020u);
    EXPECT_EQ(r.write(0x1010, 1, 0, 4), 0x08000020u);
    EXPECT_TRUE(st.same_bytes(before));
    const Vec2 q0 = r.obs.cycles.back().m.q_rad;
    ASSERT_EQ(r.move(q0[0] + 0.2f, q0[1], 2.0f), 0u);
    ASSERT_EQ(r.state(), kMoving);
    EXPECT_EQ(r.write(0x1010, 1, kSave, 4), 0x08000022u);
    EXPECT_TRUE(st.same_bytes(before));
    EXPECT_EQ(r.state(), kMoving);
    r.run_cycles(2100);
    ASSERT_EQ(r.state(), kArrived);
    st.slots.fail_after = 40;  // the power fails inside the payload
    EXPECT_EQ(r.write(0x1010, 1, kSave, 4), 0x06060000u);
    EXPECT_EQ(r.write(0x1011, 1, kLoad, 4), 0x06060000u);
    EXPECT_EQ(r.read_real(0x2100, 8), changed_v());
    EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  }
  st.slots.fail_after = -1;
  Rig r(service_config(), true, &st.storage);
  EXPECT_EQ(r.read(0x2102, 1), kSource);
  EXPECT_EQ(r.read_real(0x2100, 8), service_config().law.v);  // the record stored before the failures
}

// Catches: a task without storage that claims to store (or crashes), and
// one that reports a source it never loaded.
TEST(ServiceStore, ATaskWithoutStorageRefusesStoreAndRestoreWithBackendFailed) {
  Rig r;
  EXPECT_EQ(r.read(0x2102, 1), source(motion::ConfigSource::kDefaultsBackendFailed));
  EXPECT_EQ(r.write(0x1010, 1, kSave, 4), 0x06060000u);
  EXPECT_EQ(r.write(0x1011, 1, kLoad, 4), 0x06060000u);
  EXPECT_EQ(r.read_real(0x2100, 8), service_config().law.v);
}

// Catches: the store's abort codes and docs/motion.md's 0x1010 / 0x1011
// rows disagreeing.
TEST(ServiceStore, StoreAbortCodesAreTheDocsRows) {
  std::ifstream in(FTSMC_DOCS_MOTION);
  ASSERT_TRUE(in) << FTSMC_DOCS_MOTION;
  std::map<std::string, uint32_t> rows;
  std::string line;
  const std::regex row_re("^\\| 0x1010 (?:/ 0x1011 )?([a-z ]+?) \\| (0x[0-9A-Fa-f]{8})");
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, row_re)) rows[m[1].str()] = static_cast<uint32_t>(std::stoul(m[2].str(), nullptr, 16));
  }
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows["wrong signature"], task::kStoreAbortSignature);
  EXPECT_EQ(rows["storage backend failed"], task::kStoreAbortBackend);
  EXPECT_EQ(rows["while moving"], task::kStoreAbortMoving);
}

// Catches: a stored record whose content fails validate() put in use, and
// 0x2102:2 not naming why it was rejected (status << 5 | detail).
TEST(ServiceStore, AnInvalidStoredRecordGivesTheDefaultsAndItsCheckIn0x2102) {
  Storage st;
  motion::Config bad{service_config().law, service_config().motion_limits};
  bad.law.v = changed_v();
  bad.limits.arrival_tolerance_rad = 0.0f;
  uint8_t buf[motion::kConfigBytes];
  motion::encode(bad, buf);
  ASSERT_EQ(st.records.save(buf, sizeof buf), hal::StorageStatus::kOk);
  Rig r(service_config(), true, &st.storage);
  EXPECT_EQ(r.read(0x2102, 1), source(motion::ConfigSource::kDefaultsInvalid));
  EXPECT_EQ(r.read(0x2102, 2), (static_cast<uint32_t>(motion::ConfigStatus::kLimitsInvalid) << 5) |
                                   static_cast<uint32_t>(motion::LimitsStatus::kToleranceNotPositive));
  EXPECT_EQ(r.read_real(0x2100, 8), service_config().law.v);
}

// ---- Timed waypoints by RPDO (0x200 + own node), 0x2002 / 0x2003.
namespace {

constexpr uint32_t kFollowing = static_cast<uint32_t>(motion::MotionState::kFollowing);

// The frame of (t, q) as a master rounds it, and the point the controller decodes.
struct WirePoint {
  hal::CanFrame frame;
  motion::Waypoint decoded;
};
WirePoint wire_point(double t_s, double q1, double q2) {
  WaypointPdo p;
  p.t_us = static_cast<uint32_t>(std::llround(t_s * 1e6));
  p.q_raw[0] = static_cast<int16_t>(std::lround(q1 * 8192.0));
  p.q_raw[1] = static_cast<int16_t>(std::lround(q2 * 8192.0));
  return {encode_waypoint_rpdo(kOwn, p), task::Service::waypoint_of(p)};
}

void send(Rig& r, const hal::CanFrame& f) { r.bus.port(2).send(f); }

struct QueueReport {
  uint32_t queued, overflows, underflows, underflow_now, last_refusal, refused;
};
QueueReport queue(Rig& r) {
  return {r.read(0x2003, 1), r.read(0x2003, 2), r.read(0x2003, 3),
          r.read(0x2003, 4), r.read(0x2003, 5), r.read(0x2003, 6)};
}

// The index of the last cycle whose law time is 0 (the waypoints start arms the hold).
size_t start_cycle(const Rig& r) {
  for (size_t k = r.obs.cycles.size(); k-- > 0;) {
    if (r.obs.cycles[k].t_s == 0.0f) return k;
  }
  return 0;
}

}  // namespace

// Catches: points by RPDO that never reach the queue (the id not dispatched
// or not in the receive list), a point taken at another time or position
// than its frame says (unit, byte order), points sent before the start not
// followed, a stream paced by 0x2003:1 that still overflows, the reference
// not passing through the points at their times, and the motion state
// missing from the telemetry TPDO.
// Tolerance at a knot: the reference there is the point itself (the
// quintic's end value); what differs is float rounding. The law time
// (k - k_arm) * 1e-3f and the knot's time from microseconds each carry a
// rounding of a few ulps of t (t < 1 s: below 1e-6 s), which moves the
// sample by at most max|q'| * 1e-6 s, and the evaluation of six
// coefficients of order |q| <= 4 rad rounds to a few ulps of 4 rad (5e-6
// rad). The other side: one cycle away from a knot the reference differs
// from the point by about |q'| * 1 ms, far above that tolerance wherever
// |q'| > 0.01 rad/s, so a reference one cycle early or late fails.
TEST(ServiceWaypoints, AStreamByRpdoIsFollowedThroughThePointsAtTheirTimes) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(20);
  const Vec2 q0 = r.obs.cycles.back().ref.q_rad;
  const int kPoints = 40;  // 50 Hz for 0.8 s, more than two queues' worth
  std::vector<WirePoint> pts;
  for (int i = 0; i < kPoints; ++i) {
    const double t = 0.02 * (i + 1);
    pts.push_back(wire_point(t, q0[0] + 0.2 * std::sin(2.0 * M_PI * 0.8 * t),
                             q0[1] - 0.1 * std::sin(2.0 * M_PI * 0.8 * t)));
  }
  // The master's sequence (docs/motion.md): the first points while holding,
  // the start, then the rest while 0x2003:1 is below the capacity.
  size_t next = 0;
  for (; next < static_cast<size_t>(motion::kWaypointCapacity); ++next) send(r, pts[next].frame);
  r.run_cycles(2);
  EXPECT_EQ(r.read(0x2003, 1), static_cast<uint32_t>(motion::kWaypointCapacity));
  ASSERT_EQ(r.write(0x2000, 1, static_cast<uint32_t>(motion::Command::kWaypointsStart), 2), 0u);
  EXPECT_EQ(r.state(), kFollowing);
  const size_t k0 = start_cycle(r);
  while (next < pts.size()) {
    const uint32_t queued = r.read(0x2003, 1);
    for (uint32_t n = queued; n < static_cast<uint32_t>(motion::kWaypointCapacity) && next < pts.size(); ++n) {
      send(r, pts[next++].frame);
    }
    r.run_cycles(5);
  }
  r.run_cycles(static_cast<size_t>(1000.0 * pts.back().decoded.t_s) + 50 - (r.obs.cycles.size() - k0));
  const QueueReport q = queue(r);
  EXPECT_EQ(q.overflows, 0u);
  EXPECT_EQ(q.refused, 0u);
  EXPECT_EQ(q.queued, 0u);
  EXPECT_EQ(q.underflow_now, 1u);  // past the last point
  EXPECT_EQ(r.state(), kFollowing);
  // 0x2002: the last point received.
  EXPECT_EQ(r.read(0x2002, 1), static_cast<uint32_t>(std::llround(0.02 * kPoints * 1e6)));
  float max_dq = 0.0f;
  for (size_t k = k0; k < r.obs.cycles.size(); ++k) max_dq = std::fmax(max_dq, max_abs(r.obs.cycles[k].ref.dq_radps));
  const float tol = max_dq * 1e-6f + 5e-6f;
  int checked = 0, shifted_caught = 0;
  float max_track = 0.0f;
  for (const WirePoint& p : pts) {
    const size_t k = k0 + static_cast<size_t>(std::lround(p.decoded.t_s * 1000.0f));
    ASSERT_LT(k + 1, r.obs.cycles.size());
    const CycleRecord& c = r.obs.cycles[k];
    ASSERT_NEAR(c.t_s, p.decoded.t_s, 1e-6f) << "the cycle of the knot";
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(c.ref.q_rad[i], p.decoded.q_rad[i], tol) << "t " << p.decoded.t_s << " joint " << i;
      if (std::fabs(c.ref.dq_radps[i]) > 0.01f) {
        ++shifted_caught;
        EXPECT_GT(std::fabs(r.obs.cycles[k + 1].ref.q_rad[i] - p.decoded.q_rad[i]), tol);
        EXPECT_GT(std::fabs(r.obs.cycles[k - 1].ref.q_rad[i] - p.decoded.q_rad[i]), tol);
      }
      max_track = std::fmax(max_track, std::fabs(c.m.q_rad[i] - c.ref.q_rad[i]));
    }
    ++checked;
  }
  EXPECT_EQ(checked, kPoints);
  EXPECT_GT(shifted_caught, kPoints);  // most knots move: the one-cycle check has teeth
  // Telemetry TPDO (0x1FF): the motion state in the high nibble of byte 7.
  int following_frames = 0;
  for (const hal::CanFrame& f : r.tapped) {
    if (f.id == 0x1FF && (f.data[7] >> 4) == kFollowing) ++following_frames;
  }
  EXPECT_GT(following_frames, 0);
  std::printf("waypoints: %d knots within %.2e rad, max |q - ref| at the knots %.4f rad\n", checked,
              static_cast<double>(tol), static_cast<double>(max_track));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: a point beyond the queue's capacity queued (or silently
// dropped: not counted), the burst of one cycle beyond the task's inbox
// lost without a count, a refusal not reported in 0x2003:5, and a refused
// point that changes the queue. Every point sent is either queued or counted:
// sent = queued + overflow count.
TEST(ServiceWaypoints, AFullQueueRefusesThePointCountedAndReportedIn0x2003) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(20);
  const Vec2 q0 = r.obs.cycles.back().ref.q_rad;
  const int cap = motion::kWaypointCapacity;
  for (int i = 0; i < cap; ++i) send(r, wire_point(0.02 * (i + 1), q0[0], q0[1]).frame);
  r.run_cycles(2);
  QueueReport q = queue(r);
  EXPECT_EQ(q.queued, static_cast<uint32_t>(cap));
  EXPECT_EQ(q.overflows, 0u);
  EXPECT_EQ(q.last_refusal, 0u);
  send(r, wire_point(0.02 * (cap + 1), q0[0], q0[1]).frame);
  r.run_cycles(2);
  q = queue(r);
  EXPECT_EQ(q.queued, static_cast<uint32_t>(cap));
  EXPECT_EQ(q.overflows, 1u);
  EXPECT_EQ(q.refused, 1u);
  EXPECT_EQ(q.last_refusal, static_cast<uint32_t>(motion::WaypointRefusal::kQueueFull));
  // cap + 1 frames within one cycle: the inbox takes cap, refuses one on
  // arrival, and the queue refuses the cap it holds.
  for (int i = 0; i < cap + 1; ++i) send(r, wire_point(0.02 * (cap + 2 + i), q0[0], q0[1]).frame);
  r.run_cycles(2);
  q = queue(r);
  EXPECT_EQ(q.queued, static_cast<uint32_t>(cap));
  EXPECT_EQ(q.overflows, static_cast<uint32_t>(2 + cap));
  EXPECT_EQ(q.refused, static_cast<uint32_t>(2 + cap));
  EXPECT_EQ(q.queued + q.overflows, static_cast<uint32_t>(2 * cap + 2)) << "every point sent is accounted for";
  EXPECT_EQ(r.state(), kHolding);
  // The queue is still the first cap points: a start follows them (the
  // refused ones would come later in time).
  ASSERT_EQ(r.write(0x2000, 1, static_cast<uint32_t>(motion::Command::kWaypointsStart), 2), 0u);
  r.run_cycles(static_cast<size_t>(1000.0 * 0.02 * cap) + 20);
  EXPECT_EQ(r.read(0x2003, 1), 0u);
  EXPECT_EQ(r.read(0x2003, 4), 1u);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: an underflow not reported (0x2003:3 / :4), a reference that
// drifts or keeps a velocity past the last point, an underflow counted every
// cycle instead of once per entry, and a point after the underflow not
// followed.
TEST(ServiceWaypoints, AnUnderflowIsReportedAndHoldsTheLastPointAtRest) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(20);
  const Vec2 q0 = r.obs.cycles.back().ref.q_rad;
  const WirePoint pts[] = {wire_point(0.05, q0[0] + 0.05, q0[1]), wire_point(0.10, q0[0] + 0.1, q0[1] - 0.05),
                           wire_point(0.15, q0[0] + 0.12, q0[1] - 0.1)};
  for (const WirePoint& p : pts) send(r, p.frame);
  r.run_cycles(2);
  ASSERT_EQ(r.write(0x2000, 1, static_cast<uint32_t>(motion::Command::kWaypointsStart), 2), 0u);
  const size_t k0 = start_cycle(r);
  EXPECT_EQ(r.read(0x2003, 4), 0u);
  r.run_cycles(400);
  QueueReport q = queue(r);
  EXPECT_EQ(q.underflow_now, 1u);
  EXPECT_EQ(q.underflows, 1u);
  EXPECT_EQ(q.queued, 0u);
  EXPECT_EQ(r.state(), kFollowing);
  const motion::Waypoint& last = pts[2].decoded;
  size_t held = 0;
  for (size_t k = k0; k < r.obs.cycles.size(); ++k) {
    const CycleRecord& c = r.obs.cycles[k];
    if (c.t_s < last.t_s) continue;
    ++held;
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(c.ref.q_rad[i], last.q_rad[i]) << "k " << k;
      ASSERT_EQ(c.ref.dq_radps[i], 0.0f) << "k " << k;
      ASSERT_EQ(c.ref.ddq_radps2[i], 0.0f) << "k " << k;
    }
  }
  EXPECT_GT(held, 200u);  // 400 cycles from about the start, the last point at 150
  // A later point ends the underflow and is followed from the held pose.
  const WirePoint again = wire_point(r.obs.cycles.back().t_s + 0.1, q0[0], q0[1]);
  send(r, again.frame);
  r.run_cycles(3);
  EXPECT_EQ(r.read(0x2003, 4), 0u);
  r.run_cycles(150);
  q = queue(r);
  EXPECT_EQ(q.underflow_now, 1u);
  EXPECT_EQ(q.underflows, 2u);
  EXPECT_EQ(r.obs.cycles.back().ref.q_rad[0], again.decoded.q_rad[0]);
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
}

// Catches: a malformed waypoint frame (another length, an RTR frame, a time
// beyond 1000 s) or a point outside the joint limits that reaches the queue,
// changes 0x2002, the state or the reference, or faults the task; a refusal
// without its code in 0x2003:5 or not counted in 0x2003:6.
TEST(ServiceWaypoints, MalformedWaypointFramesAreRefusedWithTheirCodeAndChangeNothing) {
  Rig r;
  ASSERT_TRUE(r.running());
  r.run_cycles(20);
  const Vec2 q0 = r.obs.cycles.back().ref.q_rad;
  const WirePoint good = wire_point(0.5, q0[0], q0[1]);
  send(r, good.frame);
  r.run_cycles(2);
  ASSERT_EQ(r.read(0x2003, 1), 1u);
  const Vec2 ref0 = r.obs.cycles.back().ref.q_rad;
  struct Case {
    const char* what;
    hal::CanFrame f;
    motion::WaypointRefusal code;
  };
  std::vector<Case> cases;
  hal::CanFrame f = wire_point(1.0, q0[0], q0[1]).frame;
  f.dlc = 7;
  cases.push_back({"7 bytes", f, motion::WaypointRefusal::kMalformedFrame});
  f.dlc = 0;
  cases.push_back({"no data", f, motion::WaypointRefusal::kMalformedFrame});
  f = wire_point(1.0, q0[0], q0[1]).frame;
  f.flags = hal::kCanFlagRtr;
  cases.push_back({"RTR", f, motion::WaypointRefusal::kMalformedFrame});
  f = wire_point(1.0, q0[0], q0[1]).frame;
  put_u32(&f.data[0], kWaypointMaxT_us + 1u);
  cases.push_back({"t beyond 1000 s", f, motion::WaypointRefusal::kTimeTooLarge});
  cases.push_back({"q1 above its joint range", wire_point(1.0, 3.9, q0[1]).frame,
                   motion::WaypointRefusal::kOutsideJointLimits});
  cases.push_back({"t before the last point", wire_point(0.4, q0[0], q0[1]).frame,
                   motion::WaypointRefusal::kOutOfTimeOrder});
  cases.push_back({"t 1 ms after the last point", wire_point(0.501, q0[0], q0[1]).frame,
                   motion::WaypointRefusal::kTooClose});
  uint32_t refused = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const size_t k_before = r.obs.cycles.size();
    const bool decodes = c.code != motion::WaypointRefusal::kMalformedFrame && c.code != motion::WaypointRefusal::kTimeTooLarge;
    send(r, c.f);
    r.run_cycles(2);
    const QueueReport q = queue(r);
    EXPECT_EQ(q.last_refusal, static_cast<uint32_t>(c.code));
    EXPECT_EQ(q.refused, ++refused);
    EXPECT_EQ(q.queued, 1u);
    EXPECT_EQ(q.overflows, 0u);
    // 0x2002 holds the last frame decoded: a frame refused on arrival leaves it.
    const uint32_t t_last = r.read(0x2002, 1);
    if (!decodes) {
      EXPECT_EQ(t_last, static_cast<uint32_t>(std::llround(good.decoded.t_s * 1e6f)));
    }
    EXPECT_EQ(r.state(), kHolding);
    for (size_t k = k_before; k < r.obs.cycles.size(); ++k) {
      ASSERT_EQ(r.obs.cycles[k].ref.q_rad[0], ref0[0]);
      ASSERT_EQ(r.obs.cycles[k].ref.q_rad[1], ref0[1]);
    }
  }
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone);
  EXPECT_EQ(r.task->state(), TaskState::kRunning);
}

// Catches: the wire's time or position read with another unit (ms, 2^-12
// rad), q rounded on the way (it is exact: an int16 times a power of two).
// Bound: three float roundings of 2^-24 relative each (service.hpp).
TEST(ServiceWaypoints, TheWirePointIsItsTimeToFloatRoundingAndItsExactPosition) {
  WaypointPdo p;
  p.q_raw[0] = -32768;
  p.q_raw[1] = 1;
  for (uint32_t t_us : {0u, 5000u, 20000u, 1234567u, 999999999u, kWaypointMaxT_us}) {
    p.t_us = t_us;
    const motion::Waypoint w = task::Service::waypoint_of(p);
    const double t = t_us * 1e-6;
    EXPECT_NEAR(static_cast<double>(w.t_s), t, 3.0 * std::ldexp(t, -24)) << t_us;
  }
  const motion::Waypoint w = task::Service::waypoint_of(p);
  EXPECT_EQ(w.q_rad[0], -4.0f);
  EXPECT_EQ(w.q_rad[1], std::ldexp(1.0f, -13));
}
