// The control task's vocabulary: fault and state codes, its configuration
// and what it reports to its observer. Shared by every unit under task/ and
// by callers (ftsmc-controller, the MCU image, tests). No behaviour here
// except validate().
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/motion/supervisor.hpp"
#include "ftsmc/reference.hpp"
#include "ftsmc/wire_units.hpp"

namespace ftsmc {

constexpr int kDrives = 2;

// Why the task stopped commanding torque. Numbered: printed, logged and
// returned by ftsmc-controller; never renumber.
enum class TaskFault : uint8_t {
  kNone = 0,
  kInvalidConfig = 1,        // detail: ConfigStatus
  kBootTimeout = 2,          // no boot-up/heartbeat from `node` within boot_timeout_ms
  kSdoTimeout = 3,           // no SDO answer from `node` within sdo_timeout_ms; detail: index
  kSdoAbort = 4,             // `node` aborted an SDO; detail: abort code
  kModeNotAccepted = 5,      // 0x6061 read back != 10; detail: value read
  kEnableTimeout = 6,        // `node` not operation enabled within enable_timeout_ms; detail: statusword
  kFeedbackMissing = 7,      // no TPDO1 from `node` for feedback_miss_limit cycles in a row; detail: count
  kHeartbeatLost = 8,        // no heartbeat from `node` within heartbeat_timeout_ms
  kEmcyReceived = 9,         // EMCY from `node`; detail: error code
  kMalformedFeedback = 10,   // TPDO1-id frame from `node` that does not decode; detail: DecodeStatus
  kImplausibleFeedback = 11, // feedback of `node` non-finite or jumping; detail: 1 jump, 2 speed, 3 non-finite
  kLawFault = 12,            // law::arm/step failed; detail: law::Fault
  kBusOff = 13,              // CAN controller bus-off
  kSendFailed = 14,          // the port refused a frame (hard error or TX queue full); detail: CanStatus
  kDriveNotOperational = 15, // `node` left NMT operational (heartbeat/boot-up); detail: NMT state
  kDriveLeftOperationEnabled = 16,  // TPDO2 statusword of `node` is not operation enabled; detail: statusword
  kFramesLost = 17,          // the port dropped received frames (ISR ring / hardware FIFO overflow,
                             // hal::has_rx_lost_v); detail: frames lost since start()
};
const char* to_string(TaskFault f);

// Numbered, never renumbered.
enum class TaskState : uint8_t {
  kIdle = 0,        // before start()
  kWaitBoot = 1,    // waiting for boot-up or heartbeat of all drives
  kConfigure = 2,   // SDO: mode of operation, 402 walk
  kRunning = 3,     // cyclic exchange
  kStopped = 4,     // finished or stopped on request: drives quick-stopped
  kFaulted = 5,     // fault latched: zero torque, quick stop
  kParked = 6,      // service mode only: stopped or faulted (the supervisor says which), drives
                    // quick-stopped; the run goes on (SDO served, heartbeats watched) until a
                    // hold or fault reset walks the drives again (task/running.hpp)
};
const char* to_string(TaskState s);

// Numbered configuration check results.
enum class ConfigStatus : uint8_t {
  kOk = 0,
  kInvalidLawParams = 1,
  kRateOutOfRange = 2,       // 1 <= rate_hz <= 10000
  kNodeIdInvalid = 3,        // 1..127, distinct, not the controller's own id
  kTorqueLimitInvalid = 4,   // finite, > 0
  kTimeoutInvalid = 5,       // every timeout > 0
  kTooManyCycles = 6,        // cycles <= 2^24: float(k) stays exact
  kTelemetryDividerTooSmall = 7,  // telemetry_divider 0 (off) or >= kTelemetryMinDivider
  kPacingNotBuiltIn = 8,     // lockstep asked of a task built with periodic pacing only (task/pacing.hpp)
  kServiceNotBuiltIn = 9,    // service asked of a task built without it (control_task.hpp)
  kServiceWithCycleCount = 10,  // service runs until stopped: cycles must be 0
  kInvalidMotionParams = 11,    // service: motion::validate(motion_params(c)) fails
  kLawPeriodNotTheRate = 12,    // delay compensation with law.period_s other than 1/rate_hz (period_fits)
};

// Telemetry (task/telemetry.hpp): 2 frames of 135 bit per divider cycles. At
// 8 that is 33.75 bit per cycle: 665 + 33.75 = 69.9 % of 1 Mbit/s at 1 kHz,
// just inside the 70 % budget (bus_load.hpp).
constexpr uint32_t kTelemetryMinDivider = 8;
const char* to_string(ConfigStatus s);

struct ControlConfig {
  uint8_t node_id[kDrives] = {1, 2};
  // The controller's own heartbeat id (consumed by the drives' watchdog).
  uint8_t own_node_id = 127;
  uint32_t rate_hz = 1000;
  // Cycles to run; 0 = until stop(). 2^24 max so that float(k) * dt is exact in k.
  uint32_t cycles = 0;
  // Lockstep: SYNC k+1 goes out as soon as cycle k's RPDOs are sent
  // (deterministic, as fast as the bus allows); otherwise on the period tick.
  bool lockstep = false;
  uint32_t boot_timeout_ms = 3000;
  uint32_t sdo_timeout_ms = 500;
  uint32_t enable_timeout_ms = 3000;
  uint32_t heartbeat_period_ms = 50;    // producer
  // Consumer: 10 producer periods of the drive (100 ms); generous because
  // the HIL rig runs under software emulation, about 10x slower.
  uint32_t heartbeat_timeout_ms = 1000;
  // Consecutive cycles without a TPDO1 of a drive -> fault (both modes).
  // A cycle without both TPDO1s computes nothing: before the next SYNC the
  // task sends both drives their previous torque again (hold), so that the
  // drives' own RPDO watchdog does not count a controller that is alive.
  // Hold, not zero: zero torque drops the arm under gravity (it falls
  // further every cycle), while the last torque is at most one sample stale; as
  // ODrive's watchdog and moteus' timeout mode, the last command stands until
  // the limit, then the fault (zero torque, quick stop) latches. 20 cycles =
  // 20 ms at 1 kHz: the hold covers lost frames and bus-off recovery, not a
  // dead drive.
  uint32_t feedback_miss_limit = 20;
  // Lockstep mode: how long a cycle waits for both TPDO1s before it counts as
  // missed and the next SYNC goes out (lockstep has no period). 200 ms: a
  // margin over the SYNC->RPDO latency of an emulated guest (docs/hil.md).
  uint32_t lockstep_feedback_timeout_ms = 200;
  // Output guard, applied after the law and before the wire. 300 N m is
  // below the int16 wire range (327.67 N m) and above what the paper's run
  // needs.
  float torque_limit_Nm = 300.0f;
  law::Params law = law::kPaperParams;
  WireUnits wire = kDefaultWireUnits;
  // Received frames a port may drop (hal::has_rx_lost_v) before
  // TaskFault::kFramesLost latches, counted from start(). 0: the first lost
  // frame latches. Each loss the protocol repairs by itself (a TPDO1 within
  // the miss limit, an EMCY by the TPDO2 statusword of the same drive
  // within a cycle, a heartbeat by the next one) but a port that drops is
  // overloaded, so the default stops. The HIL rig's SJA1000 pair raises it
  // as a margin: under TCG a stalled vCPU overruns the chip's 5-frame FIFO.
  uint32_t frames_lost_limit = 0;
  // Telemetry TPDOs of own_node_id every this many cycles (task/telemetry.hpp);
  // 0 = off. The default gives 50 Hz at 1 kHz.
  uint32_t telemetry_divider = 20;
  // Service mode: after the CiA 402 walk the motion supervisor
  // (motion/supervisor.hpp) holds the measured pose and takes commands over
  // SDO (task/service.hpp); the run ends on stop() or a fault only. Off:
  // the law runs `law` on its reference from cycle 0 for `cycles` cycles.
  bool service = false;
  // Service mode: what a move may ask for (0x2101).
  motion::Limits motion_limits = motion::kDefaultLimits;
  // Service mode: samples of a move's torque check per cycle
  // (motion::Params::check_samples_per_cycle).
  int32_t motion_check_samples_per_cycle = 8;
};

// The period the task runs at, as the float the law and the supervisor use.
constexpr float task_period_s(uint32_t rate_hz) { return rate_hz == 0 ? 0.0f : 1.0f / static_cast<float>(rate_hz); }

// With delay compensation the law predicts over law.period_s, so it must be
// the period that elapses between cycles: exactly the task's. Without it
// the law ignores the period.
constexpr bool period_fits(const law::Params& l, uint32_t rate_hz) {
  return l.delay_periods == 0 || l.period_s == task_period_s(rate_hz);
}

// The supervisor's Params of a configuration: its law, its limits, its period.
inline motion::Params motion_params(const ControlConfig& c) {
  motion::Params p;
  p.law = c.law;
  p.limits = c.motion_limits;
  p.period_s = task_period_s(c.rate_hz);
  p.check_samples_per_cycle = c.motion_check_samples_per_cycle;
  return p;
}

inline ConfigStatus validate(const ControlConfig& c) {
  if (law::validate(c.law) != law::ParamStatus::kOk) return ConfigStatus::kInvalidLawParams;
  if (c.rate_hz < 1 || c.rate_hz > 10000) return ConfigStatus::kRateOutOfRange;
  for (int i = 0; i < kDrives; ++i) {
    if (!canopen::node_id_valid(c.node_id[i]) || c.node_id[i] == c.own_node_id) {
      return ConfigStatus::kNodeIdInvalid;
    }
  }
  if (c.node_id[0] == c.node_id[1] || !canopen::node_id_valid(c.own_node_id)) {
    return ConfigStatus::kNodeIdInvalid;
  }
  if (!is_finite(c.torque_limit_Nm) || !(c.torque_limit_Nm > 0.0f)) {
    return ConfigStatus::kTorqueLimitInvalid;
  }
  if (c.boot_timeout_ms == 0 || c.sdo_timeout_ms == 0 || c.enable_timeout_ms == 0 ||
      c.heartbeat_period_ms == 0 || c.heartbeat_timeout_ms == 0 || c.feedback_miss_limit == 0 ||
      c.lockstep_feedback_timeout_ms == 0) {
    return ConfigStatus::kTimeoutInvalid;
  }
  if (c.cycles > (1u << 24)) return ConfigStatus::kTooManyCycles;
  if (c.telemetry_divider != 0 && c.telemetry_divider < kTelemetryMinDivider) {
    return ConfigStatus::kTelemetryDividerTooSmall;
  }
  if (c.service) {
    if (c.cycles != 0) return ConfigStatus::kServiceWithCycleCount;
    if (motion::validate(motion_params(c)) != motion::ParamsStatus::kOk) return ConfigStatus::kInvalidMotionParams;
    if (!period_fits(c.law, c.rate_hz)) return ConfigStatus::kLawPeriodNotTheRate;
  }
  return ConfigStatus::kOk;
}

struct FaultReport {
  TaskFault fault = TaskFault::kNone;
  uint8_t node = 0;       // 0 = not node specific
  uint32_t detail = 0;    // see TaskFault
  uint32_t cycle = 0;     // cycle index when latched
  TaskState state = TaskState::kIdle;  // state in which it happened
};

// What the task tells its observer after each cycle (task/cycle.hpp).
struct CycleRecord;

// Observer: what the task tells its caller. All calls happen inside poll().
struct NullObserver {
  void on_cycle(const CycleRecord&) {}
  void on_state(TaskState) {}
  void on_fault(const FaultReport&) {}
  // Boot progress: a static string, the node (0 = all) and a value.
  void on_note(const char*, uint8_t, uint32_t) {}
};

}  // namespace ftsmc
