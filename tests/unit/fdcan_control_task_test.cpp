// The control task over the STM32G4 FDCAN driver: ControlTask<FdcanPort>
// boots and runs the simulated CiA 402 drives (host_sim/drive_sim) through a
// model of the FDCAN hardware around the fake register block. The model
// takes each TX element the driver requested in TXBAR (RM0440 44.3.9) onto
// the wire, runs the drives' frames through RM0440's acceptance-filter path
// (44.3.6, fdcan_oracle.hpp) into RX FIFO 0 (44.3.8) and raises the
// interrupt. A frame the filter rejects never reaches the task, so a filter
// list that misses one of the task's ids shows up as a protocol failure.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

#include "drive_core.hpp"
#include "fdcan_oracle.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/loopback_can.hpp"
#include "ftsmc/hal/stm32g4/accept_list.hpp"
#include "ftsmc/task/rx_ids.hpp"
#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace {

using namespace ftsmc;
using namespace ftsmc::hal::stm32g4;
namespace cmsis = fdcan_oracle::cmsis;

using Wire = hal::LoopbackBus<2, 256>;  // 0 the controller's transceiver, 1 the drives

struct DriveAdapter final : hal::CanPortInterface {
  explicit DriveAdapter(Wire::Port& p) : port(p) {}
  hal::CanStatus send(const hal::CanFrame& f) override { return port.send(f); }
  hal::CanStatus receive(hal::CanFrame& f) override { return port.receive(f); }
  hal::BusState bus_state() const override { return hal::BusState::kErrorActive; }
  Wire::Port& port;
};

struct Recorder {
  uint32_t cycles = 0;
  void on_cycle(const CycleRecord&) { ++cycles; }
  void on_state(TaskState) {}
  void on_fault(const FaultReport&) {}
  void on_note(const char*, uint8_t, uint32_t) {}
};

// The FDCAN as the driver sees it: registers, message RAM, and what the
// hardware does between two polls.
struct FdcanModel {
  FdcanRegisters regs{};
  uint32_t ram[ram::kWords] = {};
  uint32_t tx_put = 0;
  uint32_t rx_put = 0, rx_get = 0, rx_fill = 0;
  uint32_t accepted = 0, rejected = 0;

  FdcanModel() {
    regs.CCCR = 1;  // reset values (RM0440 44.4.38)
    regs.PSR = 0x707;
    regs.TXFQS = 3;
  }
  // TX: every buffer requested in TXBAR goes onto the wire at once.
  void transmit(Wire::Port& wire) {
    const uint32_t bar = regs.TXBAR;
    regs.TXBAR = 0;
    for (uint32_t b = 0; b < 3; ++b) {
      if ((bar & (1u << b)) == 0) continue;
      const uint32_t* t = ram + cmsis::SRAMCAN_TFQSA / 4 + b * 18;  // 44.3.9 table 413
      hal::CanFrame f;
      if (t[0] & (1u << 30)) {
        f.flags |= hal::kCanFlagExtended;
        f.id = t[0] & 0x1FFFFFFFu;
      } else {
        f.id = (t[0] >> 18) & 0x7FFu;
      }
      f.dlc = static_cast<uint8_t>((t[1] >> 16) & 0xFu);
      for (int i = 0; i < 4; ++i) {
        f.data[i] = static_cast<uint8_t>(t[2] >> (8 * i));
        f.data[4 + i] = static_cast<uint8_t>(t[3] >> (8 * i));
      }
      EXPECT_EQ(b, tx_put) << "driver wrote another buffer than the put index";
      tx_put = (tx_put + 1) % 3;
      wire.send(f);
    }
    regs.TXFQS = (tx_put << cmsis::FDCAN_TXFQS_TFQPI_Pos) | 3u;  // all sent: 3 free
  }
  // RX: up to 3 frames from the wire through the filters into FIFO 0, then
  // the interrupt, then the get index the driver acknowledged.
  void receive(Wire::Port& wire, FdcanPort& port) {
    hal::CanFrame f;
    uint32_t irq = 0;
    while (rx_fill < 3 && wire.receive(f) == hal::CanStatus::kOk) {
      if (fdcan_oracle::filter_std(regs, ram, f.id, f.rtr()) != fdcan_oracle::Dest::kFifo0) {
        ++rejected;
        continue;
      }
      ++accepted;
      uint32_t* e = ram + cmsis::SRAMCAN_RF0SA / 4 + rx_put * 18;  // 44.3.8 table 411
      e[0] = (f.id & 0x7FFu) << 18;
      e[1] = static_cast<uint32_t>(f.dlc) << 16;
      e[2] = f.data[0] | (f.data[1] << 8) | (f.data[2] << 16) | (static_cast<uint32_t>(f.data[3]) << 24);
      e[3] = f.data[4] | (f.data[5] << 8) | (f.data[6] << 16) | (static_cast<uint32_t>(f.data[7]) << 24);
      rx_put = (rx_put + 1) % 3;
      ++rx_fill;
      irq |= 1u << cmsis::FDCAN_IR_RF0N_Pos;
    }
    if (irq == 0) return;
    regs.RXF0S = rx_fill | (rx_get << cmsis::FDCAN_RXF0S_F0GI_Pos) | (rx_put << 16);
    regs.RXF0A = 0xFFu;  // "not written"
    regs.IR = irq;
    port.on_interrupt();
    regs.IR = 0;
    ASSERT_NE(regs.RXF0A, 0xFFu) << "filled FIFO not acknowledged";
    const uint32_t ack = regs.RXF0A;  // get index := ack + 1 (44.4.23)
    const uint32_t read = (ack + 3 - rx_get) % 3 + 1;
    ASSERT_LE(read, rx_fill);
    rx_fill -= read;
    rx_get = (ack + 1) % 3;
  }
};

using Task = ControlTask<FdcanPort, hal::ManualClock, Recorder>;

struct G4Rig {
  explicit G4Rig(const ControlConfig& c, const StdIdList& accept) : cfg(c) {
    FdcanConfig fc;
    fc.kernel_clock_hz = 170000000;
    fc.bitrate = 1000000;
    fc.accept = accept;
    init_status = port.init(fc);
    drive::DriveConfig d;
    d.lockstep = c.lockstep;
    d.rate_hz = c.rate_hz;
    drive_port = std::make_unique<DriveAdapter>(wire.port(1));
    drives = std::make_unique<drive::DriveSim>(*drive_port, d);
    task = std::make_unique<Task>(port, clock, cfg, ref, obs);
    drives->power_on(clock.now_us());
    task->start();
  }
  void step() {
    hw.receive(wire.port(0), port);
    task->poll();
    hw.transmit(wire.port(0));
    drives->poll(clock.now_us());
    clock.advance_us(10);
  }
  bool run_until_done(uint64_t max_us) {
    const uint64_t end = clock.now_us() + max_us;
    while (clock.now_us() < end && !task->done()) step();
    return task->done();
  }

  ControlConfig cfg;
  FdcanModel hw;
  FdcanPort port{hw.regs, hw.ram};
  FdcanStatus init_status = FdcanStatus::kTimeout;
  Wire wire;
  hal::ManualClock clock;
  PaperReference ref;
  Recorder obs;
  std::unique_ptr<DriveAdapter> drive_port;
  std::unique_ptr<drive::DriveSim> drives;
  std::unique_ptr<Task> task;
};

ControlConfig lockstep(uint32_t cycles) {
  ControlConfig c;
  c.lockstep = true;
  c.cycles = cycles;
  return c;
}

TEST(FdcanControlTask, BootsTheDrivesAndRunsTheCyclesThroughTheFilteredFifo) {
  const ControlConfig c = lockstep(20);
  G4Rig r(c, accept_list(task::rx_ids(c.node_id)));
  ASSERT_EQ(r.init_status, FdcanStatus::kOk);
  ASSERT_TRUE(r.run_until_done(3'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kNone) << int(r.task->fault().fault) << " node " << int(r.task->fault().node)
      << " detail " << r.task->fault().detail;
  EXPECT_EQ(r.task->state(), TaskState::kStopped);
  EXPECT_EQ(r.obs.cycles, 20u);
  // The stopping frames (quick stop to both drives, SYNC) leave through
  // the 3-buffer FIFO over the next polls.
  for (int i = 0; i < 100; ++i) r.step();
  EXPECT_EQ(r.drives->syncs(), 21u);  // 20 cycles + the stopping SYNC
  EXPECT_NE(r.drives->state(0), canopen::DriveState::kOperationEnabled);
  EXPECT_NE(r.drives->state(1), canopen::DriveState::kOperationEnabled);
  EXPECT_GT(r.hw.accepted, 40u);      // at least 2 TPDO1 per cycle came through
  EXPECT_EQ(r.port.rx_overflows(), 0u);
  EXPECT_EQ(r.port.rx_fifo_lost(), 0u);
}

TEST(FdcanControlTask, AFilterListWithoutTheHeartbeatIdsMakesTheBootFail) {
  // The same list minus 0x700 + n: the drives' boot-up messages never pass
  // the filter, so the task cannot see them.
  const ControlConfig c = lockstep(20);
  const StdIdList full = accept_list(task::rx_ids(c.node_id));
  StdIdList no_hb;
  for (uint32_t k = 0; k < full.count; ++k) {
    if (canopen::function_code(full.id[k]) != canopen::kCobHeartbeat) no_hb.add(full.id[k]);
  }
  ASSERT_EQ(no_hb.count, 8u);  // 10 ids (5 per node) minus the two heartbeat ids
  ControlConfig c2 = c;
  c2.boot_timeout_ms = 300;
  G4Rig r(c2, no_hb);
  ASSERT_EQ(r.init_status, FdcanStatus::kOk);
  ASSERT_TRUE(r.run_until_done(3'000'000));
  EXPECT_EQ(r.task->fault().fault, TaskFault::kBootTimeout);
  EXPECT_GT(r.hw.rejected, 0u);
}

TEST(FdcanControlTask, BusOffReportedByTheControllerLatchesTheBusOffFault) {
  G4Rig r(lockstep(0), accept_list(task::rx_ids(lockstep(0).node_id)));
  ASSERT_EQ(r.init_status, FdcanStatus::kOk);
  // Run until cycling, then the controller goes bus-off (44.4.13: BO set,
  // INIT set by hardware) and raises IR.BO.
  for (int i = 0; i < 300000 && r.obs.cycles < 10; ++i) r.step();
  ASSERT_GE(r.obs.cycles, 10u);
  ASSERT_FALSE(r.task->done());
  r.hw.regs.PSR = 1u << cmsis::FDCAN_PSR_BO_Pos;
  r.hw.regs.CCCR = r.hw.regs.CCCR | 1u;
  r.hw.regs.RXF0S = 0;
  r.hw.regs.IR = 1u << cmsis::FDCAN_IR_BO_Pos;
  r.port.on_interrupt();
  r.hw.regs.IR = 0;
  for (int i = 0; i < 1000 && !r.task->done(); ++i) r.step();
  ASSERT_TRUE(r.task->done());
  EXPECT_EQ(r.task->fault().fault, TaskFault::kBusOff);
  EXPECT_TRUE(r.port.start_bus_off_recovery());  // the application's decision, afterwards
}

}  // namespace
