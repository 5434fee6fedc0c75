// CiA 402 (IEC 61800-7-201) drive state machine: statusword decoding,
// controlword commands, the master-side walk to "operation enabled" (the
// controller) and the slave-side state machine (the drive simulator).
// Only cyclic synchronous torque mode (0x6060 = 10) is supported.
#pragma once

#include <cstdint>

namespace ftsmc::canopen {

// Object indices used by ftsmc (see host_sim/drive_sim/ftsmc-drive.eds).
constexpr uint16_t kObjControlword = 0x6040;
constexpr uint16_t kObjStatusword = 0x6041;
constexpr uint16_t kObjModesOfOperation = 0x6060;
constexpr uint16_t kObjModesDisplay = 0x6061;
constexpr uint16_t kObjPositionActual = 0x6064;
constexpr uint16_t kObjVelocityActual = 0x606C;
constexpr uint16_t kObjTargetTorque = 0x6071;
constexpr uint16_t kObjMaxTorque = 0x6072;
constexpr uint16_t kObjRatedTorque = 0x6076;
constexpr uint16_t kObjTorqueActual = 0x6077;

constexpr int8_t kModeCyclicSyncTorque = 10;  // CST

// Controlword commands (CiA 402 table 5, "x" bits zero). Bit 2 (quick stop)
// is active low: 0x0002 is "quick stop", 0x0006 "shutdown".
constexpr uint16_t kCwDisableVoltage = 0x0000;
constexpr uint16_t kCwQuickStop = 0x0002;
constexpr uint16_t kCwShutdown = 0x0006;
constexpr uint16_t kCwSwitchOn = 0x0007;
constexpr uint16_t kCwDisableOperation = 0x0007;
constexpr uint16_t kCwEnableOperation = 0x000F;
constexpr uint16_t kCwFaultReset = 0x0080;  // acts on the 0 -> 1 edge of bit 7

// Numbered, never renumbered.
enum class DriveState : uint8_t {
  kNotReadyToSwitchOn = 0,
  kSwitchOnDisabled = 1,
  kReadyToSwitchOn = 2,
  kSwitchedOn = 3,
  kOperationEnabled = 4,
  kQuickStopActive = 5,
  kFaultReactionActive = 6,
  kFault = 7,
  kUnknown = 8,  // a statusword matching no pattern of CiA 402 table 30
};
const char* to_string(DriveState s);

// Statusword bits 0..3, 5, 6 per CiA 402 table 30. Bit 4 (voltage enabled),
// 7 (warning), 9 (remote) and up do not take part in the state.
DriveState decode_statusword(uint16_t statusword);
// decode_statusword(sw) == kOperationEnabled, without the call (checked every
// control cycle): table 30's pattern xxxx xxxx x01x 0111.
constexpr bool statusword_operation_enabled(uint16_t sw) { return (sw & 0x006Fu) == 0x0027u; }
uint16_t statusword_for(DriveState s);  // the canonical pattern (remote bit 9 set)

// Master side: the controlword that moves a drive in state `s` one step
// towards operation enabled. `last_cw` is the previous controlword sent: a
// fault reset needs a rising edge of bit 7, so from kFault the walk answers
// kCwDisableVoltage first when the last word already had bit 7 set.
uint16_t next_controlword_towards_enabled(DriveState s, uint16_t last_cw);

// Slave side (what a drive does with a controlword). The application calls
// set_fault() on an internal error; the fault reaction completes at the next
// tick(); a quick stop completes at the next tick() too (the simulated drive
// holds the axis with its brake: quick-stop option code 2, "slow down, then
// switch on disabled").
class Cia402Slave {
 public:
  DriveState state() const { return state_; }
  uint16_t statusword() const;
  // Returns true when the state changed.
  bool on_controlword(uint16_t cw);
  void set_fault();
  // Called once per control period by the drive application.
  void tick();
  // Power stage may produce torque.
  bool torque_enabled() const { return state_ == DriveState::kOperationEnabled; }
  // Start-up: "not ready to switch on" -> "switch on disabled" after self-test.
  void power_up() {
    if (state_ == DriveState::kNotReadyToSwitchOn) state_ = DriveState::kSwitchOnDisabled;
  }
  void reset() {
    state_ = DriveState::kNotReadyToSwitchOn;
    last_cw_ = 0;
  }

 private:
  DriveState state_ = DriveState::kNotReadyToSwitchOn;
  uint16_t last_cw_ = 0;
};

}  // namespace ftsmc::canopen
