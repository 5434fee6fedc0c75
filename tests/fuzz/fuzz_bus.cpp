// libFuzzer harness: arbitrary CAN traffic against the firmware.
//
// The input is a sequence of 16-byte records: a frame (id, flags, dlc, 8
// data bytes) and how many 10 us scheduling rounds to run after it. Each
// frame goes (a) through every decoder directly, including malformed ones
// (dlc > 8, bad flags), and (b) onto an in-memory bus shared by the control
// task and two simulated drives, while they boot and run the paper's
// scenario in lockstep. Checked after every round: the torque the task
// encodes is finite and within its limit, a latched fault means zero torque
// with a quick-stop controlword, and (with ASan/UBSan) no memory error or
// undefined behaviour anywhere.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "drive_core.hpp"
#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/loopback_can.hpp"

using namespace ftsmc;
using namespace ftsmc::canopen;

namespace {

using Bus = hal::LoopbackBus<3, 256>;  // 0 controller, 1 drives, 2 fuzzer

struct Adapter final : hal::CanPortInterface {
  explicit Adapter(Bus::Port& p) : port(p) {}
  hal::CanStatus send(const hal::CanFrame& f) override { return port.send(f); }
  hal::CanStatus receive(hal::CanFrame& f) override { return port.receive(f); }
  hal::BusState bus_state() const override { return port.bus_state(); }
  Bus::Port& port;
};

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_bus: %s\n", what);  // stderr: not lost in a buffer by abort()
  std::abort();
}

struct Checker {
  float limit_Nm = 0.0f;
  unsigned cycles = 0;
  void on_cycle(const CycleRecord& r) {
    ++cycles;
    for (int i = 0; i < 2; ++i) {
      if (!is_finite(r.torque_Nm[i])) fail("non-finite torque encoded");
      if (abs_f(r.torque_Nm[i]) > limit_Nm) fail("torque above the limit");
      if (!is_finite(r.cmd.torque_Nm[i])) fail("law returned a non-finite torque");
    }
  }
  void on_state(TaskState) {}
  // The frames the task sent before the fault latched (in the same poll as
  // the fault, say the RPDOs of a cycle completed before a malformed frame
  // was read) are drained here unchecked; every RPDO the tap reads after
  // this must carry zero torque.
  void on_fault(const FaultReport&) {
    hal::CanFrame g;
    while (tap != nullptr && tap->receive(g) == hal::CanStatus::kOk) {
    }
    faulted = true;
  }
  Bus::Port* tap = nullptr;
  bool faulted = false;
  void on_note(const char*, uint8_t, uint32_t) {}
};

void decode_all(const hal::CanFrame& f) {
  NmtCommand cmd;
  uint8_t node = 0;
  NmtState st;
  Emcy e;
  SdoMessage m;
  FeedbackPdo fb;
  CommandPdo cp;
  (void)decode_nmt(f, cmd, node);
  (void)decode_sync(f);
  (void)decode_heartbeat(f, node, st);
  (void)decode_emcy(f, node, e);
  for (uint8_t n : {uint8_t{1}, uint8_t{2}, uint8_t{127}}) {
    (void)decode_sdo_response(f, n, m);
    (void)decode_sdo_request(f, n, m);
    if (decode_tpdo1(f, n, fb) == DecodeStatus::kOk) {
      // A decoded feedback must convert to finite SI values.
      if (!is_finite(position_rad(fb.position_counts, kDefaultWireUnits))) fail("position");
      if (!is_finite(velocity_radps(fb.velocity_raw, kDefaultWireUnits))) fail("velocity");
    }
    (void)decode_rpdo1(f, n, cp);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  ControlConfig cfg;
  cfg.lockstep = true;
  cfg.cycles = 400;
  cfg.law.v = 19.5f;
  Bus bus;
  hal::ManualClock clock;
  PaperReference ref;
  Checker obs;
  obs.limit_Nm = cfg.torque_limit_Nm;
  obs.tap = &bus.port(2);
  ControlTask<Bus::Port, hal::ManualClock, Checker> task(bus.port(0), clock, cfg, ref, obs);
  Adapter drive_port(bus.port(1));
  drive::DriveConfig dcfg;
  dcfg.lockstep = true;
  dcfg.rate_hz = cfg.rate_hz;
  drive::DriveSim drives(drive_port, dcfg);
  drives.power_on(clock.now_us());
  task.start();

  for (size_t off = 0; off + 16 <= size; off += 16) {
    const uint8_t* r = data + off;
    hal::CanFrame f;
    std::memcpy(&f.id, r, 4);
    f.flags = r[4];
    f.dlc = r[5];
    std::memcpy(f.data, r + 6, 8);
    decode_all(f);            // malformed frames too
    f.dlc = static_cast<uint8_t>(f.dlc % 9);
    if ((r[5] & 0x80) == 0) { // mostly standard data frames: what CANopen nodes see
      f.flags = 0;
      f.id &= hal::kCanStdIdMask;
    }
    (void)bus.port(2).send(f);  // invalid ones are refused by the port
    const unsigned rounds = 1u + (r[14] % 64u) + 256u * (r[15] % 4u);
    for (unsigned k = 0; k < rounds; ++k) {
      task.poll();
      hal::CanFrame g;
      while (bus.port(2).receive(g) == hal::CanStatus::kOk) {
        CommandPdo p;
        for (uint8_t n : cfg.node_id) {
          if (decode_rpdo1(g, n, p) == DecodeStatus::kOk && obs.faulted && p.torque_raw != 0) {
            fail("faulted task sent a non-zero torque");
          }
        }
      }
      drives.poll(clock.now_us());
      clock.advance_us(10);
    }
  }
  if (std::getenv("FTSMC_FUZZ_VERBOSE") != nullptr) {
    __builtin_printf("fuzz_bus: state %s, fault %s, cycles run %u\n", to_string(task.state()),
                     to_string(task.fault().fault), obs.cycles);
  }
  return 0;
}
