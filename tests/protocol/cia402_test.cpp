#include <gtest/gtest.h>

#include "ftsmc/canopen/cia402.hpp"

using namespace ftsmc::canopen;

// CiA 402 (IEC 61800-7-201) table 30, "State coding": the statusword bits
// 6 5 3 2 1 0 that define each state, written out here from the table and not
// from the code under test ("x" = not part of the state).
struct TableRow {
  DriveState state;
  uint16_t mask;   // bits the table specifies
  uint16_t value;  // their values
};
constexpr TableRow kTable30[] = {
    {DriveState::kNotReadyToSwitchOn, 0x004F, 0x0000},   // xxxx xxxx x0xx 0000
    {DriveState::kSwitchOnDisabled, 0x004F, 0x0040},     // xxxx xxxx x1xx 0000
    {DriveState::kReadyToSwitchOn, 0x006F, 0x0021},      // xxxx xxxx x01x 0001
    {DriveState::kSwitchedOn, 0x006F, 0x0023},           // xxxx xxxx x01x 0011
    {DriveState::kOperationEnabled, 0x006F, 0x0027},     // xxxx xxxx x01x 0111
    {DriveState::kQuickStopActive, 0x006F, 0x0007},      // xxxx xxxx x00x 0111
    {DriveState::kFaultReactionActive, 0x004F, 0x000F},  // xxxx xxxx x0xx 1111
    {DriveState::kFault, 0x004F, 0x0008},                // xxxx xxxx x0xx 1000
};

TEST(Cia402, StatuswordsFromTheCia402TableDecodeToTheirStates) {
  // Statusword values as real drives report them (bit 4 voltage enabled,
  // bit 9 remote, bit 7 warning, bit 10 target reached, 14/15 manufacturer).
  struct Case {
    uint16_t sw;
    DriveState want;
  };
  const Case cases[] = {
      {0x0000, DriveState::kNotReadyToSwitchOn}, {0x0040, DriveState::kSwitchOnDisabled},
      {0x0250, DriveState::kSwitchOnDisabled},   {0x0021, DriveState::kReadyToSwitchOn},
      {0x0231, DriveState::kReadyToSwitchOn},    {0x0023, DriveState::kSwitchedOn},
      {0x0233, DriveState::kSwitchedOn},         {0x0027, DriveState::kOperationEnabled},
      {0x0237, DriveState::kOperationEnabled},   {0x1637, DriveState::kOperationEnabled},
      {0x0007, DriveState::kQuickStopActive},    {0x0217, DriveState::kQuickStopActive},
      {0x000F, DriveState::kFaultReactionActive}, {0x021F, DriveState::kFaultReactionActive},
      {0x0008, DriveState::kFault},              {0x0218, DriveState::kFault},
      {0x0238, DriveState::kFault},  // bit 5 is "x" in fault
      {0x0060, DriveState::kSwitchOnDisabled},  // bit 5 is "x" in switch on disabled
      {0x0001, DriveState::kUnknown},            {0x0003, DriveState::kUnknown},
      {0x0041, DriveState::kUnknown},            {0x004F, DriveState::kUnknown},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(decode_statusword(c.sw), c.want) << std::hex << "statusword 0x" << c.sw;
  }
  // Every row of the table, with every combination of the bits the table
  // leaves open in the low byte (4 and 7, and 5 where it is "x") and the
  // high byte all ones or all zeros.
  for (const TableRow& row : kTable30) {
    for (uint16_t v = 0; v < 0x100; ++v) {
      if ((v & row.mask) != row.value) continue;
      for (uint16_t hi : {uint16_t{0x0000}, uint16_t{0xFF00}}) {
        EXPECT_EQ(decode_statusword(static_cast<uint16_t>(hi | v)), row.state)
            << std::hex << "statusword 0x" << (hi | v) << " (" << to_string(row.state) << ")";
      }
    }
  }
}

TEST(Cia402, SlaveStatuswordMatchesTheTablePatternOfItsState) {
  // What the simulated drive reports must satisfy table 30 for its state,
  // checked against the table above (not against decode_statusword).
  for (const TableRow& row : kTable30) {
    if (row.state == DriveState::kUnknown) continue;
    EXPECT_EQ(statusword_for(row.state) & row.mask, row.value) << to_string(row.state);
  }
  Cia402Slave d;
  EXPECT_EQ(d.statusword() & 0x004F, 0x0000);  // not ready to switch on
  d.power_up();
  EXPECT_EQ(d.statusword() & 0x004F, 0x0040);  // switch on disabled
  d.on_controlword(kCwShutdown);
  EXPECT_EQ(d.statusword() & 0x006F, 0x0021);
  d.on_controlword(kCwSwitchOn);
  EXPECT_EQ(d.statusword() & 0x006F, 0x0023);
  d.on_controlword(kCwEnableOperation);
  EXPECT_EQ(d.statusword() & 0x006F, 0x0027);
  EXPECT_NE(d.statusword() & 0x0010, 0);  // voltage enabled while operating
  d.on_controlword(kCwQuickStop);
  EXPECT_EQ(d.statusword() & 0x006F, 0x0007);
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
