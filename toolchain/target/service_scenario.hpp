// The control task in service mode on the target: ftsmc::ControlTask<...,
// kService = true> over an in-memory CAN bus, against the on-target drive
// model (drive_model.hpp) and an on-target master model that commands it
// with the frames a CiA 301 master sends on the bus: SDO expedited
// downloads to the controller's node (0x2000:2..4, then 0x2000:1), at fixed
// cycle indices (kServiceScript in service_scenario.cpp). Portable, like
// task_scenario.hpp: the MCU image runs it with a SysTick clock
// (service_main.cpp), the host build with a manual clock
// (tests/mcu/service_host_main.cpp); both print the same lines, and
// tests/mcu/mcu_checks.py service demands that every one is identical.
//
// The script: hold after the CiA 402 walk; a move; waypoints queued during
// it; waypoints started after it arrives and fed at 10 Hz while they are
// followed (the underflow that follows them reported); hold; a move the
// torque check refuses; a move re-targeted during the move; stop, which
// ends the run. No waypoint PDO exists yet, so the points reach the queue
// through ControlTask::push_waypoint() at the cycle the script says, as a
// board's PDO handler would call it.
//
// The move's torque check runs outside the cycle: the configuration has
// motion_check_samples_per_cycle = 0, and after each completed cycle the
// loop calls ControlTask::advance_admission(kIdleCheckSamples) (what a
// board's idle loop does; a fixed count per period, so that the cycle a
// move starts in is the same on host and target).
#pragma once

#include <cstddef>
#include <cstdint>

#include "bus_config.hpp"  // kIdleCheckSamples
#include "drive_model.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/loopback_can.hpp"
#include "ftsmc/task/controller_od.hpp"
#include "scenario.hpp"
#include "task_scenario.hpp"  // NoHook

namespace ftsmc::mcu {

// Port 0: the controller; port 1: the drives and the master, which share
// it (MasterTap below), so that every frame the controller sends is queued
// once, as in the control-task image: the in-memory bus's copying is the
// harness's cost, and a third port would add it to the cycle's figure.
using ServiceBus = hal::LoopbackBus<2, 32>;

// The drives' view of port 1: the controller's SDO answers (0x580 + its
// node) are taken out for the master, everything else passes.
template <class P>
class MasterTap {
 public:
  MasterTap(P& port, uint32_t answer_id) : port_(port), answer_id_(answer_id) {}
  hal::CanStatus send(const hal::CanFrame& f) { return port_.send(f); }
  hal::CanStatus receive(hal::CanFrame& f) {
    for (;;) {
      const hal::CanStatus st = port_.receive(f);
      if (st != hal::CanStatus::kOk || f.id != answer_id_) return st;
      if (count_ < kDepth) {
        answers_[count_++] = f;
      } else {
        ++lost_;
      }
    }
  }
  hal::BusState bus_state() const { return port_.bus_state(); }
  // The answers taken out since the last call, in order.
  int take(hal::CanFrame (&out)[8]) {
    const int n = count_;
    for (int i = 0; i < n; ++i) out[i] = answers_[i];
    count_ = 0;
    return n;
  }
  uint32_t lost() const { return lost_; }

 private:
  static constexpr int kDepth = 8;
  P& port_;
  uint32_t answer_id_;
  hal::CanFrame answers_[kDepth];
  int count_ = 0;
  uint32_t lost_ = 0;
};

ControlConfig service_config();

// One step of the script: at the first loop pass after `k` cycles are done,
// an SDO download to the controller (index, sub, value of `size` bytes), an
// SDO upload (index, sub), or a waypoint pushed into the queue.
struct ScriptStep {
  enum class Kind : uint8_t { kSdo = 0, kWaypoint = 1, kSdoUpload = 2 };
  uint32_t k;
  Kind kind;
  uint16_t index;
  uint8_t sub;
  uint8_t size;  // data bytes of the object (0x2000:1 UNSIGNED16: 2; REAL32: 4)
  uint32_t value;
  motion::Waypoint point;
};
const ScriptStep* service_script(size_t& count);

constexpr int kMaxEvents = 48;

struct ServiceSummary {
  uint32_t cycles = 0;
  TaskState state = TaskState::kIdle;
  FaultReport fault;
  uint32_t tick_misses = 0;
  uint32_t incomplete_cycles = 0;
  uint32_t drive_send_failures = 0;
  uint32_t tx_dropped = 0;
  bool plant_ok = true;
  Vec2 max_abs_u;
  Vec2 q_final;
  // FNV-1a over every cycle's k, measured q and dq, torque sent, law phase
  // and motion state (their bits): one differing cycle changes it.
  uint32_t trace_hash = 2166136261u;
  uint32_t script_steps_done = 0;
  uint32_t waypoint_refusals = 0;   // pushes the queue refused (the script expects 0)
  uint32_t cycles_waypoint_underflow = 0;  // following, past the last point (holding it)
  uint32_t cycles_in_state[8] = {};  // per motion::MotionState
  uint32_t cycles_checking = 0;      // cycles with a torque check pending
  // Motion state changes and the SDO answers the master received, in order.
  struct Event {
    uint32_t k;
    uint8_t what;    // 0 state change, 1 SDO answer
    uint8_t state;   // what 0: the new motion::MotionState
    uint16_t index;  // what 1
    uint8_t sub;
    uint32_t abort;  // what 1: the abort code, 0 = confirmed
    uint32_t value;  // what 1: an upload's value
    Vec2 e_at_tf;    // what 0, arrived / deadline missed
  };
  Event events[kMaxEvents];
  int n_events = 0;
  uint32_t events_lost = 0;
  void add(const Event& e) {
    if (n_events < kMaxEvents) {
      events[n_events++] = e;
    } else {
      ++events_lost;
    }
  }
};

// Sees every cycle record: keeps the last one for the loop (which hashes it
// outside the cycle) and the torque statistics. Hook as TaskObserver's.
template <class Hook = NoHook>
class ServiceObserver {
 public:
  explicit ServiceObserver(Hook* hook) : hook_(hook) {}
  void on_cycle(const CycleRecord& r) {
    if (hook_ != nullptr) hook_->enter();
    last = r;
    for (int i = 0; i < 2; ++i) {
      if (abs_f(r.torque_Nm[i]) > max_abs_u[i]) max_abs_u[i] = abs_f(r.torque_Nm[i]);
    }
    if (hook_ != nullptr) hook_->on_cycle(r);
  }
  void on_state(TaskState) {}
  void on_fault(const FaultReport&) {}
  void on_note(const char*, uint8_t, uint32_t) {}
  CycleRecord last;
  Vec2 max_abs_u;

 private:
  Hook* hook_;
};

inline void fnv(uint32_t& h, uint32_t v) {
  for (int i = 0; i < 4; ++i) {
    h ^= (v >> (8 * i)) & 0xFFu;
    h *= 16777619u;
  }
}
inline uint32_t bits(float f) { return __builtin_bit_cast(uint32_t, f); }

// The class of a completed cycle for the cost meter: the law phase
// (1 TVSMC with alpha, 2 TVSMC, 3 NTSMC) and whether the command path is
// active (moving, following, or a torque check pending).
// A command cycle is one that took an SDO request from the master or
// re-armed the law (a command applied, a move activated): counted apart.
struct CycleClass {
  uint8_t law_phase = 0;
  bool command_path = false;
  bool command_cycle = false;
  motion::MotionState state = motion::MotionState::kIdle;
};

struct NullServiceMeter {
  void begin() {}
  void end(bool, uint32_t, TaskState, const CycleClass&) {}
  void idle_begin() {}
  void idle_end(bool /*check was pending*/) {}
};

// Runs the script to its stop command (or a fault, or kMaxCycles).
template <class Clock, class Idle, class Meter = NullServiceMeter, class Hook = NoHook>
ServiceSummary run_service_case(const ControlConfig& cfg, const Clock& clock, Idle idle, Meter* meter = nullptr,
                                Hook* hook = nullptr) {
  constexpr uint32_t kMaxCycles = 20000;  // a script that never stops ends here (and fails)
  ServiceBus bus;
  DriveModelConfig dm;
  dm.node_id[0] = cfg.node_id[0];
  dm.node_id[1] = cfg.node_id[1];
  dm.rate_hz = cfg.rate_hz;
  dm.wire = cfg.wire;
  dm.x0.dq_radps = Vec2{};  // the arm at rest at the paper's start pose
  using Tap = MasterTap<ServiceBus::Port>;
  Tap tap(bus.port(1), canopen::cob_id(canopen::kCobSdoTx, cfg.own_node_id));
  DriveModel<Tap> drives(tap, dm);
  const PaperReference ref;  // unused in service mode: the supervisor's reference is followed
  ServiceObserver<Hook> obs(hook);
  ControlTask<ServiceBus::Port, Clock, ServiceObserver<Hook>, PaperReference, task::PeriodicPacing, true> task(
      bus.port(0), clock, cfg, ref, obs);
  size_t n_script = 0;
  const ScriptStep* script = service_script(n_script);
  size_t next = 0;
  ServiceSummary s;
  motion::MotionState last_state = motion::MotionState::kIdle;
  uint32_t seen = 0;
  bool request_sent = false;  // an SDO request went out since the last completed cycle
  drives.power_on(clock.now_us());
  task.start();
  while (!task.done() && task.cycles_done() < kMaxCycles) {
    const size_t to_receive = bus.port(0).pending();
    const size_t sent_before = bus.port(1).pending();
    if (meter != nullptr) meter->begin();
    task.poll();
    // The script's stop parks the task (drives quick-stopped, SDO still
    // served, as on the bus); the scripted run ends there.
    if (task.state() == TaskState::kParked) task.stop();
    const uint32_t done = task.cycles_done();
    if (done != seen && !task.done()) {
      // The cycle that just completed: its class, hash and events.
      const motion::Output& o = task.motion_output();
      const CycleRecord& r = obs.last;
      CycleClass c;
      c.law_phase = static_cast<uint8_t>(r.cmd.phase);
      c.state = o.state;
      c.command_path = o.state == motion::MotionState::kMoving || o.state == motion::MotionState::kFollowing ||
                       o.check_pending;
      c.command_cycle = request_sent || o.arm;
      request_sent = false;
      if (meter != nullptr) meter->end(to_receive > 0 || bus.port(1).pending() != sent_before, done, task.state(), c);
      fnv(s.trace_hash, r.k);
      for (int i = 0; i < 2; ++i) {
        fnv(s.trace_hash, bits(r.m.q_rad[i]));
        fnv(s.trace_hash, bits(r.m.dq_radps[i]));
        fnv(s.trace_hash, static_cast<uint32_t>(static_cast<int32_t>(r.torque_raw[i])));
      }
      fnv(s.trace_hash, static_cast<uint32_t>(c.law_phase) | (static_cast<uint32_t>(o.state) << 8));
      s.cycles_in_state[static_cast<int>(o.state) & 7] += 1;
      if (o.check_pending) ++s.cycles_checking;
      if (o.waypoint_underflow) ++s.cycles_waypoint_underflow;
      if (o.state != last_state) {
        ServiceSummary::Event e{};
        e.k = r.k;
        e.what = 0;
        e.state = static_cast<uint8_t>(o.state);
        e.e_at_tf = o.e_at_tf_rad;
        s.add(e);
        last_state = o.state;
      }
      // The idle loop's share: the pending torque check, a fixed slice.
      if (meter != nullptr) meter->idle_begin();
      const bool pending = o.check_pending;
      (void)task.advance_admission(kIdleCheckSamples);
      if (meter != nullptr) meter->idle_end(pending);
      seen = done;
    } else if (meter != nullptr) {
      meter->end(to_receive > 0 || bus.port(1).pending() != sent_before, done, task.state(), CycleClass{});
    }
    drives.poll(clock.now_us());
    // The master: what the script says is due, then the controller's answers.
    while (next < n_script && script[next].k <= seen && task.state() == TaskState::kRunning) {
      const ScriptStep& st = script[next++];
      ++s.script_steps_done;
      if (st.kind != ScriptStep::Kind::kWaypoint) {
        const hal::CanFrame req =
            st.kind == ScriptStep::Kind::kSdo
                ? canopen::encode_sdo_download(cfg.own_node_id, st.index, st.sub, st.value, st.size)
                : canopen::encode_sdo_upload_request(cfg.own_node_id, st.index, st.sub);
        if (tap.send(req) != hal::CanStatus::kOk) ++s.drive_send_failures;
        request_sent = true;
      } else if (task.push_waypoint(st.point) != motion::WaypointRefusal::kNone) {
        ++s.waypoint_refusals;
      }
    }
    hal::CanFrame answers[8];
    const int n_answers = tap.take(answers);
    for (int a = 0; a < n_answers; ++a) {
      canopen::SdoMessage m;
      if (canopen::decode_sdo_response(answers[a], cfg.own_node_id, m) != canopen::DecodeStatus::kOk) continue;
      ServiceSummary::Event e{};
      e.k = seen;
      e.what = 1;
      e.index = m.index;
      e.sub = m.subindex;
      e.abort = m.kind == canopen::SdoKind::kAbort ? m.value : 0u;
      e.value = m.kind == canopen::SdoKind::kUpload ? m.value : 0u;
      s.add(e);
    }
    if (bus.port(0).pending() == 0 && bus.port(1).pending() == 0) idle(task.next_deadline_us());
  }
  s.cycles = task.cycles_done();
  s.state = task.state();
  s.fault = task.fault();
  s.tick_misses = static_cast<uint32_t>(task.tick_misses());
  s.incomplete_cycles = task.incomplete_cycles();
  s.drive_send_failures += drives.send_failures() + tap.lost();
  s.tx_dropped = task.tx_dropped();
  s.plant_ok = !drives.plant_failed();
  s.max_abs_u = obs.max_abs_u;
  s.q_final = obs.last.m.q_rad;
  return s;
}

void write_service_summary(const char* name, const ServiceSummary& s, LineSink put, void* ctx);

// 0 when the run ended by the script's stop with no fault and no real-time
// slip, every step done, every waypoint queued; 1 + fault code on a fault;
// 40 for a slip or a drive-side failure; 41 otherwise.
int service_exit_status(const ServiceSummary& s);

}  // namespace ftsmc::mcu
