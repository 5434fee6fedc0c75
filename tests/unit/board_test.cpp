// hal/board.hpp: is_board_v tells a board that supplies a CAN port, a clock
// and a tick from types that miss one of them or get a signature wrong.
#include "ftsmc/hal/board.hpp"

#include <gtest/gtest.h>

#include <cstdint>

#include "ftsmc/hal/loopback_can.hpp"
#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace {

using namespace ftsmc::hal;
using Port = LoopbackBus<2>::Port;

struct GoodBoard {
  LoopbackBus<2> bus;
  ManualClock clk;
  uint32_t pending = 0;
  Port& can_port() { return bus.port(0); }
  const ManualClock& clock() const { return clk; }
  uint32_t tick_period_us() const { return 1000; }
  uint32_t take_ticks() {
    const uint32_t n = pending;
    pending = 0;
    return n;
  }
};

// The FDCAN driver as a board's port.
struct G4Board {
  stm32g4::FdcanPort* fdcan;
  ManualClock clk;
  stm32g4::FdcanPort& can_port() { return *fdcan; }
  const ManualClock& clock() const { return clk; }
  uint32_t tick_period_us() const { return 1000; }
  uint32_t take_ticks() { return 0; }
};

struct NoClock {
  LoopbackBus<2> bus;
  Port& can_port() { return bus.port(0); }
  uint32_t tick_period_us() const { return 1000; }
  uint32_t take_ticks() { return 0; }
};

struct ClockWithMillis {  // a clock whose now_us() is 32-bit: wraps after 71 minutes
  struct Ms32 {
    uint32_t now_us() const { return 0; }
  } c;
  LoopbackBus<2> bus;
  Port& can_port() { return bus.port(0); }
  const Ms32& clock() const { return c; }
  uint32_t tick_period_us() const { return 1000; }
  uint32_t take_ticks() { return 0; }
};

struct PortByValue {  // a copy of the port is not the port the ISR fills
  ManualClock clk;
  LoopbackBus<2> bus;
  LoopbackBus<2>::Port can_port();
  const ManualClock& clock() const { return clk; }
  uint32_t tick_period_us() const { return 1000; }
  uint32_t take_ticks() { return 0; }
};

struct NotAPort {
  int send(const CanFrame&) { return 0; }  // wrong return type
  CanStatus receive(CanFrame&) { return CanStatus::kOk; }
  BusState bus_state() const { return BusState::kErrorActive; }
};
struct WrongPort {
  NotAPort p;
  ManualClock clk;
  NotAPort& can_port() { return p; }
  const ManualClock& clock() const { return clk; }
  uint32_t tick_period_us() const { return 1000; }
  uint32_t take_ticks() { return 0; }
};

struct BoolTick {  // a tick that hides missed periods
  LoopbackBus<2> bus;
  ManualClock clk;
  Port& can_port() { return bus.port(0); }
  const ManualClock& clock() const { return clk; }
  uint32_t tick_period_us() const { return 1000; }
  bool take_ticks() { return false; }
};

struct NoTickPeriod {
  LoopbackBus<2> bus;
  ManualClock clk;
  Port& can_port() { return bus.port(0); }
  const ManualClock& clock() const { return clk; }
  uint32_t take_ticks() { return 0; }
};

// The compile-time check itself, as a board would write it.
static_assert(is_board_v<GoodBoard>);
static_assert(is_board_v<G4Board>);
static_assert(!is_board_v<NoClock> && board_has_can_port_v<NoClock> && !board_has_clock_v<NoClock>);
static_assert(!is_board_v<ClockWithMillis> && !board_has_clock_v<ClockWithMillis>);
static_assert(!is_board_v<PortByValue> && !board_has_can_port_v<PortByValue>);
static_assert(!is_board_v<WrongPort> && !board_has_can_port_v<WrongPort> && board_has_clock_v<WrongPort>);
static_assert(!is_board_v<BoolTick> && !board_has_tick_v<BoolTick> && board_has_can_port_v<BoolTick>);
static_assert(!is_board_v<NoTickPeriod> && !board_has_tick_v<NoTickPeriod>);
static_assert(!is_board_v<int>);
static_assert(std::is_same_v<board_port_t<GoodBoard>, Port>);
static_assert(std::is_same_v<board_clock_t<GoodBoard>, ManualClock>);

TEST(Board, ConformingBoardsPassAndEachMissingPartIsNamed) {
  EXPECT_TRUE(is_board<GoodBoard>::value);
  EXPECT_TRUE(is_board<G4Board>::value);
  EXPECT_FALSE(is_board<NoClock>::value);
  EXPECT_FALSE(is_board<ClockWithMillis>::value);
  EXPECT_FALSE(is_board<PortByValue>::value);
  EXPECT_FALSE(is_board<WrongPort>::value);
  EXPECT_FALSE(is_board<BoolTick>::value);
  EXPECT_FALSE(is_board<NoTickPeriod>::value);
}

TEST(Board, AConformingBoardIsUsableThroughTheContract) {
  GoodBoard b;
  b.pending = 3;
  EXPECT_EQ(b.take_ticks(), 3u);
  EXPECT_EQ(b.take_ticks(), 0u);
  b.clk.advance_us(250);
  EXPECT_EQ(b.clock().now_us(), 250u);
  CanFrame f;
  f.id = 0x080;
  EXPECT_EQ(b.can_port().send(f), CanStatus::kOk);
  CanFrame g;
  ASSERT_EQ(b.bus.port(1).receive(g), CanStatus::kOk);
  EXPECT_EQ(g.id, 0x080u);
}

}  // namespace
