#include "ftsmc/canopen/cia402.hpp"

namespace ftsmc::canopen {

const char* to_string(DriveState s) {
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return "not_ready_to_switch_on";
    case DriveState::kSwitchOnDisabled: return "switch_on_disabled";
    case DriveState::kReadyToSwitchOn: return "ready_to_switch_on";
    case DriveState::kSwitchedOn: return "switched_on";
    case DriveState::kOperationEnabled: return "operation_enabled";
    case DriveState::kQuickStopActive: return "quick_stop_active";
    case DriveState::kFaultReactionActive: return "fault_reaction_active";
    case DriveState::kFault: return "fault";
    case DriveState::kUnknown: return "unknown";
  }
  return "unknown";
}

DriveState decode_statusword(uint16_t sw) {
  // CiA 402 table 30: bit 0 ready to switch on, 1 switched on, 2 operation
  // enabled, 3 fault, 5 quick stop (active low), 6 switch on disabled.
  const uint16_t m4f = sw & 0x004Fu;
  const uint16_t m6f = sw & 0x006Fu;
  if (m4f == 0x0000u) return DriveState::kNotReadyToSwitchOn;
  if (m4f == 0x0040u) return DriveState::kSwitchOnDisabled;
  if (m6f == 0x0021u) return DriveState::kReadyToSwitchOn;
  if (m6f == 0x0023u) return DriveState::kSwitchedOn;
  if (m6f == 0x0027u) return DriveState::kOperationEnabled;
  if (m6f == 0x0007u) return DriveState::kQuickStopActive;
  if (m4f == 0x000Fu) return DriveState::kFaultReactionActive;
  if (m4f == 0x0008u) return DriveState::kFault;
  return DriveState::kUnknown;
}

uint16_t statusword_for(DriveState s) {
  constexpr uint16_t kRemote = 0x0200;         // bit 9: controlled over the bus
  constexpr uint16_t kVoltageEnabled = 0x0010;  // bit 4
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return kRemote | 0x0000u;
    case DriveState::kSwitchOnDisabled: return kRemote | 0x0040u;
    case DriveState::kReadyToSwitchOn: return kRemote | kVoltageEnabled | 0x0021u;
    case DriveState::kSwitchedOn: return kRemote | kVoltageEnabled | 0x0023u;
    case DriveState::kOperationEnabled: return kRemote | kVoltageEnabled | 0x0027u;
    case DriveState::kQuickStopActive: return kRemote | kVoltageEnabled | 0x0007u;
    case DriveState::kFaultReactionActive: return kRemote | 0x000Fu;
    case DriveState::kFault: return kRemote | 0x0008u;
    case DriveState::kUnknown: return 0xFFFFu;
  }
  return 0xFFFFu;
}

uint16_t next_controlword_towards_enabled(DriveState s, uint16_t last_cw) {
  switch (s) {
    case DriveState::kSwitchOnDisabled: return kCwShutdown;        // transition 2
    case DriveState::kReadyToSwitchOn: return kCwSwitchOn;         // transition 3
    case DriveState::kSwitchedOn: return kCwEnableOperation;       // transition 4
    case DriveState::kOperationEnabled: return kCwEnableOperation; // hold
    case DriveState::kQuickStopActive: return kCwDisableVoltage;   // transition 12
    case DriveState::kFault:                                        // transition 15
      return (last_cw & kCwFaultReset) != 0 ? kCwDisableVoltage : kCwFaultReset;
    case DriveState::kNotReadyToSwitchOn:    // the drive moves on by itself
    case DriveState::kFaultReactionActive:
    case DriveState::kUnknown:
      return kCwDisableVoltage;
  }
  return kCwDisableVoltage;
}

uint16_t Cia402Slave::statusword() const { return statusword_for(state_); }

bool Cia402Slave::on_controlword(uint16_t cw) {
  const DriveState before = state_;
  const bool fault_reset_edge = (cw & kCwFaultReset) != 0 && (last_cw_ & kCwFaultReset) == 0;
  last_cw_ = cw;
  // Command decoding, CiA 402 table 5 (bit 7 takes precedence only in fault).
  const bool disable_voltage = (cw & 0x0002u) == 0;              // xxxx xx0x
  const bool quick_stop = !disable_voltage && (cw & 0x0004u) == 0;  // xxxx x01x
  const bool shutdown = (cw & 0x0087u) == 0x0006u;               // 0xxx x110
  const bool switch_on = (cw & 0x008Fu) == 0x0007u;              // 0xxx 0111
  const bool enable_op = (cw & 0x008Fu) == 0x000Fu;              // 0xxx 1111
  switch (state_) {
    case DriveState::kNotReadyToSwitchOn:
    case DriveState::kFaultReactionActive:
    case DriveState::kUnknown:
      break;
    case DriveState::kSwitchOnDisabled:
      if (shutdown) state_ = DriveState::kReadyToSwitchOn;  // 2
      break;
    case DriveState::kReadyToSwitchOn:
      if (disable_voltage || quick_stop) state_ = DriveState::kSwitchOnDisabled;  // 7
      else if (switch_on) state_ = DriveState::kSwitchedOn;                        // 3
      else if (enable_op) state_ = DriveState::kOperationEnabled;                  // 3 + 4
      break;
    case DriveState::kSwitchedOn:
      if (disable_voltage || quick_stop) state_ = DriveState::kSwitchOnDisabled;  // 10
      else if (shutdown) state_ = DriveState::kReadyToSwitchOn;                    // 6
      else if (enable_op) state_ = DriveState::kOperationEnabled;                  // 4
      break;
    case DriveState::kOperationEnabled:
      if (disable_voltage) state_ = DriveState::kSwitchOnDisabled;     // 9
      else if (quick_stop) state_ = DriveState::kQuickStopActive;      // 11
      else if (shutdown) state_ = DriveState::kReadyToSwitchOn;        // 8
      else if (switch_on) state_ = DriveState::kSwitchedOn;            // 5
      break;
    case DriveState::kQuickStopActive:
      if (disable_voltage) state_ = DriveState::kSwitchOnDisabled;     // 12
      break;
    case DriveState::kFault:
      if (fault_reset_edge) state_ = DriveState::kSwitchOnDisabled;    // 15
      break;
  }
  return state_ != before;
}

void Cia402Slave::set_fault() {
  if (state_ != DriveState::kFault) state_ = DriveState::kFaultReactionActive;  // 13
}

void Cia402Slave::tick() {
  if (state_ == DriveState::kFaultReactionActive) state_ = DriveState::kFault;   // 14
  else if (state_ == DriveState::kQuickStopActive) state_ = DriveState::kSwitchOnDisabled;  // 12
  else if (state_ == DriveState::kNotReadyToSwitchOn) state_ = DriveState::kSwitchOnDisabled;  // 1
}

}  // namespace ftsmc::canopen
