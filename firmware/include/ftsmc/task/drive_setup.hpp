// Configuration of one CiA 402 drive by SDO, as a pure sequence: set the
// mode of operation to cyclic synchronous torque (0x6060 = 10), read it back
// (0x6061), then walk the state machine to "operation enabled" by reading
// the statusword (0x6041) and writing the next controlword (0x6040) until it
// is reached or enable_timeout passes. The caller runs the SDO transfers.
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/task/sdo_client.hpp"
#include "ftsmc/task/types.hpp"

namespace ftsmc::task {

struct SetupStep {
  // Numbered, never renumbered.
  enum class Kind : uint8_t {
    kRequest = 0,   // run `request` next
    kEnabled = 1,   // the drive is operation enabled: this drive is done
    kFault = 2,     // `fault` with `detail`
  };
  Kind kind = Kind::kRequest;
  SdoRequest request;
  TaskFault fault = TaskFault::kNone;
  uint32_t detail = 0;
  // Set when a statusword was just read (for the caller's log).
  bool have_status = false;
  canopen::DriveState drive_state = canopen::DriveState::kNotReadyToSwitchOn;
  uint16_t statusword = 0;
};

class DriveSetup {
 public:
  // Starts the sequence for a drive; returns the first request.
  SdoRequest begin(uint64_t now_us) {
    step_ = Step::kSetMode;
    since_us_ = now_us;
    last_cw_ = 0;
    return set_mode();
  }

  // Feeds the confirmed value of the last request.
  SetupStep on_done(uint32_t value, uint64_t now_us, uint64_t enable_timeout_us) {
    SetupStep out;
    switch (step_) {
      case Step::kSetMode:
        step_ = Step::kReadMode;
        out.request = read(canopen::kObjModesDisplay);
        return out;
      case Step::kReadMode:
        if (static_cast<int8_t>(value & 0xFFu) != canopen::kModeCyclicSyncTorque) {
          return fault(TaskFault::kModeNotAccepted, value);
        }
        step_ = Step::kReadStatus;
        out.request = read(canopen::kObjStatusword);
        return out;
      case Step::kReadStatus: {
        const uint16_t sw = static_cast<uint16_t>(value);
        const canopen::DriveState ds = canopen::decode_statusword(sw);
        out.have_status = true;
        out.statusword = sw;
        out.drive_state = ds;
        if (ds == canopen::DriveState::kOperationEnabled) {
          out.kind = SetupStep::Kind::kEnabled;
          return out;
        }
        if (now_us - since_us_ > enable_timeout_us) {
          SetupStep f = fault(TaskFault::kEnableTimeout, sw);
          f.have_status = true;
          f.statusword = sw;
          f.drive_state = ds;
          return f;
        }
        last_cw_ = canopen::next_controlword_towards_enabled(ds, last_cw_);
        step_ = Step::kWriteControl;
        out.request = SdoRequest{true, canopen::kObjControlword, 0, last_cw_, 2};
        return out;
      }
      case Step::kWriteControl:
        step_ = Step::kReadStatus;
        out.request = read(canopen::kObjStatusword);
        return out;
    }
    return fault(TaskFault::kEnableTimeout, 0);  // unreachable: every Step is handled
  }

 private:
  enum class Step : uint8_t { kSetMode, kReadMode, kReadStatus, kWriteControl };

  static SdoRequest set_mode() {
    return SdoRequest{true, canopen::kObjModesOfOperation, 0,
                      static_cast<uint8_t>(canopen::kModeCyclicSyncTorque), 1};
  }
  static SdoRequest read(uint16_t index) { return SdoRequest{false, index, 0, 0, 0}; }
  static SetupStep fault(TaskFault f, uint32_t detail) {
    SetupStep s;
    s.kind = SetupStep::Kind::kFault;
    s.fault = f;
    s.detail = detail;
    return s;
  }

  Step step_ = Step::kSetMode;
  uint64_t since_us_ = 0;
  uint16_t last_cw_ = 0;
};

}  // namespace ftsmc::task
