// The control task over the STM32G4 FDCAN driver: ControlTask on the driver
// boots and runs the simulated CiA 402 drives (host_sim/drive_sim) through
// the behavioural model of the peripheral (fdcan_model.hpp): the 3-element
// TX FIFO drains at 1 Mbit/s onto the wire, the drives' frames pass RM0440's
// acceptance-filter path (44.3.6, fdcan_oracle.hpp) into RX FIFO 0 (44.3.8)
// and raise interrupt line 0. A frame the filter rejects never reaches the
// task, so a filter list that misses one of the task's ids shows up as a
// protocol failure.
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

#include "drive_core.hpp"
#include "fdcan_model.hpp"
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

using ModelPort = BasicFdcanPort<fdcan_model::ModelIo>;
using Task = ControlTask<ModelPort, hal::ManualClock, Recorder>;

// One 10 us step: the drives' frames arrive one by one (the handler runs
// after each, as an interrupt would well within a frame time), the task
// polls, the modelled bus runs 10 us (10 bits at 1 Mbit/s: the TX FIFO
// drains one frame per 47..111 bits), what it sent reaches the drives.
struct G4Rig {
  explicit G4Rig(const ControlConfig& c, const StdIdList& accept) : cfg(c) {
    FdcanConfig fc;
    fc.kernel_clock_hz = 170000000;
    fc.bitrate = 1000000;
    fc.accept = accept;
    init_status = port.init(fc);
    hw.settle();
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
    hal::CanFrame f;
    while (wire.port(0).receive(f) == hal::CanStatus::kOk) {
      hw.deliver(f);
      hw.service(port);
    }
    task->poll();
    hw.advance_us(10);
    for (const hal::CanFrame& s : hw.take_sent()) {
      wire.port(0).send(s);
      ++frames_sent;
    }
    hw.service(port);
    drives->poll(clock.now_us());
    clock.advance_us(10);
  }
  bool run_until_done(uint64_t max_us) {
    const uint64_t end = clock.now_us() + max_us;
    while (clock.now_us() < end && !task->done()) step();
    return task->done();
  }

  ControlConfig cfg;
  uint32_t ram[ram::kWords] = {};
  fdcan_model::Model hw{ram};
  ModelPort port{fdcan_model::ModelIo{&hw}, ram};
  FdcanStatus init_status = FdcanStatus::kTimeout;
  Wire wire;
  hal::ManualClock clock;
  PaperReference ref;
  Recorder obs;
  uint32_t frames_sent = 0;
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
  EXPECT_EQ(r.port.rx_overflows(), 0u);
  EXPECT_EQ(r.port.rx_fifo_lost(), 0u);
  EXPECT_EQ(r.hw.rx_dropped, 0u);
  EXPECT_GT(r.hw.rx_accepted, 40u);  // at least 2 TPDO1 per cycle came through
  // The 3-deep TX FIFO is really used: a cycle's SYNC and two RPDO1 are
  // requested in one poll, none on a pending buffer or off the put index,
  // and every request left on the bus.
  EXPECT_EQ(r.hw.max_add_requests_between_bits, 3u);
  EXPECT_EQ(r.hw.add_requests_ignored, 0u);
  EXPECT_EQ(r.hw.add_requests_off_put_index, 0u);
  EXPECT_EQ(r.frames_sent, r.hw.add_requests);
  EXPECT_EQ(r.task->tx_dropped(), 0u);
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
  EXPECT_GT(r.hw.rx_rejected, 0u);
}

TEST(FdcanControlTask, BusOffReportedByTheControllerLatchesTheBusOffFault) {
  G4Rig r(lockstep(0), accept_list(task::rx_ids(lockstep(0).node_id)));
  ASSERT_EQ(r.init_status, FdcanStatus::kOk);
  // Run until cycling, then the controller goes bus-off (44.4.13: BO set,
  // INIT set by hardware) and raises IR.BO.
  for (int i = 0; i < 300000 && r.obs.cycles < 10; ++i) r.step();
  ASSERT_GE(r.obs.cycles, 10u);
  ASSERT_FALSE(r.task->done());
  r.hw.bus_off();
  r.hw.service(r.port);
  for (int i = 0; i < 1000 && !r.task->done(); ++i) r.step();
  ASSERT_TRUE(r.task->done());
  EXPECT_EQ(r.task->fault().fault, TaskFault::kBusOff);
  EXPECT_TRUE(r.port.start_bus_off_recovery());  // the application's decision, afterwards
  // Whatever the task queued before and after the bus-off stays off the
  // bus after the recovery (1419 bits) and 2 ms more.
  r.hw.settle();
  const uint32_t sent_before = r.frames_sent;
  for (int i = 0; i < 400; ++i) r.step();
  EXPECT_FALSE(r.hw.recovering());
  EXPECT_EQ(r.frames_sent, sent_before);
}

TEST(FdcanControlTask, AMessageRamAccessFailureLatchesSendFailedWithTheErrorStatus) {
  G4Rig r(lockstep(0), accept_list(task::rx_ids(lockstep(0).node_id)));
  ASSERT_EQ(r.init_status, FdcanStatus::kOk);
  for (int i = 0; i < 300000 && r.obs.cycles < 10; ++i) r.step();
  ASSERT_GE(r.obs.cycles, 10u);
  r.hw.message_ram_access_failure();
  r.hw.service(r.port);
  const uint64_t t0 = r.clock.now_us();
  for (int i = 0; i < 100000 && !r.task->done(); ++i) r.step();
  // The fault comes with the task's first send after the failure. In
  // lockstep the cycle's SYNC is stuck in the FIFO, no feedback comes, so
  // that send is the task's own heartbeat: within one heartbeat period
  // (plus the 1 ms tick it is issued on) of the failure, not before it.
  const uint64_t latency_us = r.clock.now_us() - t0;
  EXPECT_GT(latency_us, 0u);
  EXPECT_LE(latency_us, r.cfg.heartbeat_period_ms * 1000u + 1000u);
  ASSERT_TRUE(r.task->done());
  EXPECT_EQ(r.task->fault().fault, TaskFault::kSendFailed) << int(r.task->fault().fault);
  EXPECT_EQ(r.task->fault().detail, static_cast<uint32_t>(hal::CanStatus::kError));
}

}  // namespace
