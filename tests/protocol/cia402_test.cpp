#include <gtest/gtest.h>

#include "ftsmc/canopen/cia402.hpp"

using namespace ftsmc::canopen;

TEST(Cia402, StatuswordPatternsDecodeToTheirStates) {
  for (DriveState s : {DriveState::kNotReadyToSwitchOn, DriveState::kSwitchOnDisabled,
                       DriveState::kReadyToSwitchOn, DriveState::kSwitchedOn,
                       DriveState::kOperationEnabled, DriveState::kQuickStopActive,
                       DriveState::kFaultReactionActive, DriveState::kFault}) {
    EXPECT_EQ(decode_statusword(statusword_for(s)), s) << to_string(s);
  }
  // Bits outside the state pattern (warning bit 7, manufacturer bits) are ignored.
  EXPECT_EQ(decode_statusword(0x0027 | 0x0080 | 0x8000), DriveState::kOperationEnabled);
  EXPECT_EQ(decode_statusword(0x0001), DriveState::kUnknown);
}

TEST(Cia402, SlaveWalksToOperationEnabledWithShutdownSwitchOnEnable) {
  Cia402Slave d;
  d.power_up();
  EXPECT_EQ(d.state(), DriveState::kSwitchOnDisabled);
  EXPECT_FALSE(d.torque_enabled());
  d.on_controlword(kCwShutdown);
  EXPECT_EQ(d.state(), DriveState::kReadyToSwitchOn);
  d.on_controlword(kCwSwitchOn);
  EXPECT_EQ(d.state(), DriveState::kSwitchedOn);
  d.on_controlword(kCwEnableOperation);
  EXPECT_EQ(d.state(), DriveState::kOperationEnabled);
  EXPECT_TRUE(d.torque_enabled());
}

TEST(Cia402, EnableOperationBeforeShutdownIsIgnored) {
  Cia402Slave d;
  d.power_up();
  d.on_controlword(kCwEnableOperation);
  EXPECT_EQ(d.state(), DriveState::kSwitchOnDisabled);
}

TEST(Cia402, QuickStopFromOperationEnabledEndsSwitchOnDisabled) {
  Cia402Slave d;
  d.power_up();
  d.on_controlword(kCwShutdown);
  d.on_controlword(kCwEnableOperation);
  ASSERT_EQ(d.state(), DriveState::kOperationEnabled);
  d.on_controlword(kCwQuickStop);
  EXPECT_EQ(d.state(), DriveState::kQuickStopActive);
  EXPECT_FALSE(d.torque_enabled());
  d.tick();
  EXPECT_EQ(d.state(), DriveState::kSwitchOnDisabled);
}

TEST(Cia402, FaultNeedsARisingEdgeOfTheResetBit) {
  Cia402Slave d;
  d.power_up();
  d.on_controlword(kCwFaultReset);  // bit 7 set before the fault
  d.set_fault();
  EXPECT_EQ(d.state(), DriveState::kFaultReactionActive);
  d.tick();
  EXPECT_EQ(d.state(), DriveState::kFault);
  d.on_controlword(kCwFaultReset);  // still high: no edge
  EXPECT_EQ(d.state(), DriveState::kFault);
  d.on_controlword(kCwDisableVoltage);
  d.on_controlword(kCwFaultReset);
  EXPECT_EQ(d.state(), DriveState::kSwitchOnDisabled);
}

TEST(Cia402, MasterWalkReachesOperationEnabledFromEveryState) {
  for (DriveState start : {DriveState::kSwitchOnDisabled, DriveState::kReadyToSwitchOn,
                           DriveState::kSwitchedOn, DriveState::kOperationEnabled,
                           DriveState::kQuickStopActive, DriveState::kFault}) {
    Cia402Slave d;
    d.power_up();
    if (start == DriveState::kFault) {
      d.set_fault();
      d.tick();
    } else if (start != DriveState::kSwitchOnDisabled) {
      d.on_controlword(kCwShutdown);
      if (start != DriveState::kReadyToSwitchOn) d.on_controlword(kCwSwitchOn);
      if (start == DriveState::kOperationEnabled || start == DriveState::kQuickStopActive)
        d.on_controlword(kCwEnableOperation);
      if (start == DriveState::kQuickStopActive) d.on_controlword(kCwQuickStop);
    }
    ASSERT_EQ(d.state(), start);
    uint16_t cw = 0;
    for (int n = 0; n < 10 && d.state() != DriveState::kOperationEnabled; ++n) {
      cw = next_controlword_towards_enabled(decode_statusword(d.statusword()), cw);
      d.on_controlword(cw);
    }
    EXPECT_EQ(d.state(), DriveState::kOperationEnabled) << "from " << to_string(start);
  }
}
