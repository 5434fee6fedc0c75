#include "service_scenario.hpp"

namespace ftsmc::mcu {

namespace {

using K = ScriptStep::Kind;
constexpr uint16_t kCmd = task::od::kMotionCommandIndex;
constexpr uint8_t kCw = task::od::kMotionControlwordSub;
constexpr uint32_t f(float x) { return __builtin_bit_cast(uint32_t, x); }
constexpr uint32_t cmd(motion::Command c) { return static_cast<uint32_t>(c); }

constexpr ScriptStep sdo(uint32_t k, uint8_t sub, uint32_t value) { return {k, K::kSdo, kCmd, sub, static_cast<uint8_t>(sub == kCw ? 2 : 4), value, {}}; }
constexpr ScriptStep upload(uint32_t k, uint16_t index, uint8_t sub) {
  return {k, K::kSdoUpload, index, sub, 0, 0, {}};
}
constexpr ScriptStep point(uint32_t k, float t_s, float q1, float q2) {
  return {k, K::kWaypoint, 0, 0, 0, 0, motion::Waypoint{t_s, Vec2{q1, q2}}};
}

// k: cycles done when the step is taken (1 kHz). The arm starts at rest at
// (70, 50) deg = (1.222, 0.873) rad and is held there from cycle 0.
constexpr ScriptStep kServiceScript[] = {
    // A move to (0.6, 0.2) rad in 1.5 s.
    sdo(200, 2, f(0.6f)), sdo(201, 3, f(0.2f)), sdo(202, 4, f(1.5f)), sdo(203, kCw, cmd(motion::Command::kMove)),
    // Waypoints queued during the move (timed from the waypoints' start).
    point(600, 0.1f, 0.62f, 0.18f), point(610, 0.2f, 0.66f, 0.15f), point(620, 0.3f, 0.70f, 0.12f),
    point(630, 0.4f, 0.74f, 0.09f), point(640, 0.5f, 0.78f, 0.06f), point(650, 0.6f, 0.82f, 0.03f),
    point(660, 0.7f, 0.86f, 0.0f), point(670, 0.8f, 0.90f, -0.03f),
    // Arrived: follow them; more at 10 Hz while they are followed.
    sdo(1900, kCw, cmd(motion::Command::kWaypointsStart)),
    point(2000, 0.9f, 0.92f, -0.05f), point(2100, 1.0f, 0.92f, -0.05f), point(2200, 1.1f, 0.90f, -0.04f),
    point(2300, 1.2f, 0.87f, -0.02f), point(2400, 1.3f, 0.84f, 0.0f), point(2500, 1.4f, 0.81f, 0.02f),
    point(2600, 1.5f, 0.78f, 0.04f), point(2700, 1.6f, 0.76f, 0.05f), point(2800, 1.7f, 0.75f, 0.06f),
    point(2900, 1.8f, 0.75f, 0.06f),
    // Past the last point (underflow, holding it): hold.
    sdo(3900, kCw, cmd(motion::Command::kHold)),
    // A move the torque check refuses: 2.5 rad of each joint in 0.5 s.
    sdo(4000, 2, f(-1.75f)), sdo(4001, 3, f(2.5f)), sdo(4002, 4, f(0.5f)),
    sdo(4003, kCw, cmd(motion::Command::kMove)),
    // Why (0x2001:3, motion::MoveRefusal) and the joint (0x2001:4).
    upload(4010, 0x2001, 3), upload(4011, 0x2001, 4),
    // A move to (1.0, 0.5) in 2 s, re-targeted after 0.5 s to (0.8, 0.9) in 1 s.
    sdo(4100, 2, f(1.0f)), sdo(4101, 3, f(0.5f)), sdo(4102, 4, f(2.0f)), sdo(4103, kCw, cmd(motion::Command::kMove)),
    sdo(4600, 2, f(0.8f)), sdo(4601, 3, f(0.9f)), sdo(4602, 4, f(1.0f)), sdo(4603, kCw, cmd(motion::Command::kMove)),
    // Stop: the drives quick-stopped, the run ends.
    sdo(6000, kCw, cmd(motion::Command::kStop)),
};

}  // namespace

const ScriptStep* service_script(size_t& count) {
  count = sizeof(kServiceScript) / sizeof(kServiceScript[0]);
  return kServiceScript;
}

ControlConfig service_config() {
  ControlConfig c;
  c.rate_hz = 1000;
  c.cycles = 0;  // service mode: until the stop command
  c.lockstep = false;
  c.law = law::kBusTuning;
  c.service = true;
  c.motion_check_samples_per_cycle = 0;  // the torque check runs in the idle loop
  return c;
}

void write_service_summary(const char* name, const ServiceSummary& s, LineSink put, void* ctx) {
  const SummaryLines w(name, put, ctx);
  w.str("ftsmc_mcu_summary", "begin");
  w.u32("cycles", s.cycles);
  w.str("state", to_string(s.state));
  w.u32("fault", static_cast<uint32_t>(s.fault.fault));
  w.str("fault_name", to_string(s.fault.fault));
  w.u32("fault_node", s.fault.node);
  w.u32("fault_detail", s.fault.detail);
  w.u32("tick_misses", s.tick_misses);
  w.u32("incomplete_cycles", s.incomplete_cycles);
  w.u32("drive_send_failures", s.drive_send_failures);
  w.u32("tx_dropped", s.tx_dropped);
  w.u32("plant_ok", s.plant_ok ? 1u : 0u);
  w.u32("script_steps_done", s.script_steps_done);
  w.u32("waypoint_refusals", s.waypoint_refusals);
  w.u32("cycles_checking", s.cycles_checking);
  w.u32("cycles_waypoint_underflow", s.cycles_waypoint_underflow);
  static const char* const kStateKeys[8] = {"cycles_idle",   "cycles_holding", "cycles_moving",  "cycles_arrived",
                                            "cycles_missed", "cycles_faulted", "cycles_stopped", "cycles_following"};
  for (int i = 0; i < 8; ++i) w.u32(kStateKeys[i], s.cycles_in_state[i]);
  w.u32("trace_hash", s.trace_hash);
  w.vec("max_abs_u", s.max_abs_u);
  w.vec("q_final", s.q_final);
  w.u32("events", static_cast<uint32_t>(s.n_events));
  w.u32("events_lost", s.events_lost);
  // One line per event: "event_NN=k state S" (with e at tf) or
  // "event_NN=k sdo INDEX:SUB ABORT" (hex, 0 = confirmed).
  for (int i = 0; i < s.n_events; ++i) {
    const ServiceSummary::Event& e = s.events[i];
    char key[12] = "event_";
    key[6] = static_cast<char>('0' + i / 10);
    key[7] = static_cast<char>('0' + i % 10);
    key[8] = '\0';
    char v[96];
    int n = format_u32(e.k, v);
    auto put_s = [&](const char* t) {
      while (*t != '\0' && n < 90) v[n++] = *t++;
    };
    char num[16];
    if (e.what == 0) {
      put_s(" state ");
      put_s(motion::to_string(static_cast<motion::MotionState>(e.state)));
      put_s(" e_at_tf ");
      format_hex32(bits(e.e_at_tf[0]), num);
      put_s(num);
      put_s(" ");
      format_hex32(bits(e.e_at_tf[1]), num);
      put_s(num);
    } else {
      put_s(" sdo ");
      format_hex32(e.index, num);
      put_s(num);
      put_s(":");
      format_u32(e.sub, num);
      put_s(num);
      put_s(" abort ");
      format_hex32(e.abort, num);
      put_s(num);
      put_s(" value ");
      format_hex32(e.value, num);
      put_s(num);
    }
    v[n] = '\0';
    w.str(key, v);
  }
  w.str("ftsmc_mcu_summary", "end");
}

int service_exit_status(const ServiceSummary& s) {
  if (s.fault.fault != TaskFault::kNone) return 1 + static_cast<int>(s.fault.fault);
  if (!s.plant_ok || s.drive_send_failures != 0 || s.tick_misses != 0 || s.incomplete_cycles != 0 ||
      s.tx_dropped != 0) {
    return 40;
  }
  size_t n = 0;
  (void)service_script(n);
  if (s.state != TaskState::kStopped || s.script_steps_done != n || s.waypoint_refusals != 0 || s.events_lost != 0) {
    return 41;
  }
  return 0;
}

}  // namespace ftsmc::mcu
