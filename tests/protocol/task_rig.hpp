// What the tests that run the control task against the simulated drives
// share (control_task_test.cpp, shipped_timeouts_test.cpp): the in-memory
// bus, the drives' port that can lose one id on the wire, and the loop that
// runs scheduling rounds until a condition holds.
#pragma once

#include <cstdint>
#include <functional>

#include "ftsmc/hal/can.hpp"
#include "ftsmc/hal/clock.hpp"
#include "ftsmc/hal/loopback_can.hpp"

namespace ftsmc::task_rig {

using RigBus = hal::LoopbackBus<3, 256>;  // 0 controller, 1 drives, 2 test tap

// The drives' port: frames with drop_id are lost on the wire.
struct DropPort final : hal::CanPortInterface {
  explicit DropPort(RigBus::Port& p) : port(p) {}
  hal::CanStatus send(const hal::CanFrame& f) override {
    if (f.id == drop_id) return hal::CanStatus::kOk;
    return port.send(f);
  }
  hal::CanStatus receive(hal::CanFrame& f) override { return port.receive(f); }
  hal::BusState bus_state() const override { return port.bus_state(); }
  RigBus::Port& port;
  uint32_t drop_id = 0xFFFFFFFFu;
};

// Scheduling rounds (`step`, which advances `clock`) until pred() holds or
// max_us have passed; pred() at the end either way.
template <class Step>
bool run_until(const hal::ManualClock& clock, Step&& step, const std::function<bool()>& pred,
               uint64_t max_us) {
  const uint64_t end = clock.now_us() + max_us;
  while (clock.now_us() < end) {
    if (pred()) return true;
    step();
  }
  return pred();
}

}  // namespace ftsmc::task_rig
