#include "ftsmc/control_task.hpp"

namespace ftsmc {

const char* to_string(TaskFault f) {
  switch (f) {
    case TaskFault::kNone: return "none";
    case TaskFault::kInvalidConfig: return "invalid_config";
    case TaskFault::kBootTimeout: return "boot_timeout";
    case TaskFault::kSdoTimeout: return "sdo_timeout";
    case TaskFault::kSdoAbort: return "sdo_abort";
    case TaskFault::kModeNotAccepted: return "mode_not_accepted";
    case TaskFault::kEnableTimeout: return "enable_timeout";
    case TaskFault::kFeedbackMissing: return "feedback_missing";
    case TaskFault::kHeartbeatLost: return "heartbeat_lost";
    case TaskFault::kEmcyReceived: return "emcy_received";
    case TaskFault::kMalformedFeedback: return "malformed_feedback";
    case TaskFault::kImplausibleFeedback: return "implausible_feedback";
    case TaskFault::kLawFault: return "law_fault";
    case TaskFault::kBusOff: return "bus_off";
    case TaskFault::kSendFailed: return "send_failed";
    case TaskFault::kDriveNotOperational: return "drive_not_operational";
    case TaskFault::kDriveLeftOperationEnabled: return "drive_left_operation_enabled";
    case TaskFault::kFramesLost: return "frames_lost";
  }
  return "unknown";
}

const char* to_string(TaskState s) {
  switch (s) {
    case TaskState::kIdle: return "idle";
    case TaskState::kWaitBoot: return "wait_boot";
    case TaskState::kConfigure: return "configure";
    case TaskState::kRunning: return "running";
    case TaskState::kStopped: return "stopped";
    case TaskState::kFaulted: return "faulted";
    case TaskState::kParked: return "parked";
  }
  return "unknown";
}

const char* to_string(ConfigStatus s) {
  switch (s) {
    case ConfigStatus::kOk: return "ok";
    case ConfigStatus::kInvalidLawParams: return "invalid_law_params";
    case ConfigStatus::kRateOutOfRange: return "rate_out_of_range";
    case ConfigStatus::kNodeIdInvalid: return "node_id_invalid";
    case ConfigStatus::kTorqueLimitInvalid: return "torque_limit_invalid";
    case ConfigStatus::kTimeoutInvalid: return "timeout_invalid";
    case ConfigStatus::kTooManyCycles: return "too_many_cycles";
    case ConfigStatus::kTelemetryDividerTooSmall: return "telemetry_divider_too_small";
    case ConfigStatus::kPacingNotBuiltIn: return "pacing_not_built_in";
    case ConfigStatus::kServiceNotBuiltIn: return "service_not_built_in";
    case ConfigStatus::kServiceWithCycleCount: return "service_with_cycle_count";
    case ConfigStatus::kInvalidMotionParams: return "invalid_motion_params";
    case ConfigStatus::kLawPeriodNotTheRate: return "law_period_not_the_rate";
  }
  return "unknown";
}

}  // namespace ftsmc
