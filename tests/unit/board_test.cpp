// What a board supplies to run the control task: a CAN port (hal/can.hpp,
// is_can_port_v) and a monotonic 64-bit microsecond clock (hal/clock.hpp,
// is_clock_v). ControlTask static_asserts both, so a board that gets a
// signature wrong does not compile; here the traits tell the conforming
// types from the broken ones, and a conforming pair runs the task.
#include <gtest/gtest.h>

#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/hal/clock.hpp"
#include "ftsmc/hal/loopback_can.hpp"
#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace {

using namespace ftsmc::hal;
using Port = LoopbackBus<2>::Port;

struct Ms32 {  // a clock whose now_us() is 32-bit: wraps after 71 minutes
  uint32_t now_us() const { return 0; }
};
struct NoConstClock {  // now_us() must be callable on the const clock the task holds
  uint64_t now_us() { return 0; }
};
struct NotAPort {
  int send(const CanFrame&) { return 0; }  // wrong return type
  CanStatus receive(CanFrame&) { return CanStatus::kOk; }
  BusState bus_state() const { return BusState::kErrorActive; }
};
struct NoBusState {
  CanStatus send(const CanFrame&) { return CanStatus::kOk; }
  CanStatus receive(CanFrame&) { return CanStatus::kOk; }
};

static_assert(is_can_port_v<Port>);
static_assert(is_can_port_v<stm32g4::FdcanPort>);
static_assert(!is_can_port_v<NotAPort> && !is_can_port_v<NoBusState> && !is_can_port_v<int>);
static_assert(is_clock_v<ManualClock>);
static_assert(!is_clock_v<Ms32> && !is_clock_v<NoConstClock> && !is_clock_v<int>);

TEST(BoardContract, ConformingPortsAndClocksPassAndBrokenOnesFail) {
  EXPECT_TRUE(is_can_port<Port>::value);
  EXPECT_TRUE(is_can_port<stm32g4::FdcanPort>::value);
  EXPECT_FALSE(is_can_port<NotAPort>::value);
  EXPECT_FALSE(is_can_port<NoBusState>::value);
  EXPECT_TRUE(is_clock<ManualClock>::value);
  EXPECT_FALSE(is_clock<Ms32>::value);
  EXPECT_FALSE(is_clock<NoConstClock>::value);
}

TEST(BoardContract, AConformingPortAndClockStartTheControlTask) {
  LoopbackBus<2> bus;
  ManualClock clock;
  clock.advance_us(250);
  ftsmc::PaperReference ref;
  ftsmc::NullObserver obs;
  ftsmc::ControlTask<Port, ManualClock, ftsmc::NullObserver, ftsmc::PaperReference> task(
      bus.port(0), clock, ftsmc::ControlConfig{}, ref, obs);
  task.start();
  task.poll();
  EXPECT_EQ(task.state(), ftsmc::TaskState::kWaitBoot);
  // The task's first frame on the port: NMT reset communication of all nodes.
  CanFrame g;
  ASSERT_EQ(bus.port(1).receive(g), CanStatus::kOk);
  EXPECT_EQ(g.id, 0x000u);
  ASSERT_EQ(g.dlc, 2u);
  EXPECT_EQ(g.data[0], static_cast<uint8_t>(ftsmc::canopen::NmtCommand::kResetCommunication));
  EXPECT_EQ(g.data[1], 0u);
}

}  // namespace
