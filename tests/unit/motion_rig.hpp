// The closed loop of the motion supervisor tests: supervisor, then the law
// on the supervisor's reference, then host_sim's plant for one period.
#pragma once

#include <gtest/gtest.h>

#include "ftsmc/motion/supervisor.hpp"
#include "two_link_plant.hpp"

namespace ftsmc::motion::testing {

// The cycle as the control task will run it: supervisor, then (re-)arm and
// step the law on the supervisor's reference, then the plant for one period.
struct Rig {
  Params p;
  State s;
  law::State ls;
  plant::TwoLinkPlant arm{plant::TwoLinkPlant::Params::from(kPaperNominalModel, false), {}};
  uint32_t k = 0;
  uint32_t fault_code = 0;
  int32_t fault_node = -1;
  law::Command last;  // the law's command of the last cycle (zero torque when off)

  explicit Rig(const Vec2& q0 = {0.2f, -0.3f},
               const plant::TwoLinkPlant::Params& pp = plant::TwoLinkPlant::Params::from(kPaperNominalModel, false))
      : arm(pp, {}) {
    plant::TwoLinkPlant::State x;
    x.q_rad = {q0[0], q0[1]};
    arm.set_state(x);
  }
  law::Measurement measure() const {
    const auto& x = arm.state();
    return {{static_cast<float>(x.q_rad[0]), static_cast<float>(x.q_rad[1])},
            {static_cast<float>(x.dq_radps[0]), static_cast<float>(x.dq_radps[1])}};
  }
  Output cycle(const CommandFrame* cmd = nullptr) {
    Input in;
    in.k = k;
    in.m = measure();
    in.has_command = cmd != nullptr;
    if (cmd) in.command = *cmd;
    in.fault_code = fault_code;
    in.fault_node = fault_node;
    const Output o = step(p, s, in);
    last = law::Command{};
    if (o.torque_enabled) {
      if (o.arm) {
        EXPECT_EQ(law::arm(*o.law_params, ls, in.m, s.reference.sample(0.0f)), law::Fault::kNone);
      }
      last = law::step(*o.law_params, ls, o.law_t_s, in.m, s.reference.sample(o.law_t_s));
      EXPECT_EQ(last.fault, law::Fault::kNone) << "k " << k;
    }
    arm.step(static_cast<double>(p.period_s), {last.torque_Nm[0], last.torque_Nm[1]});
    ++k;
    return o;
  }
  Output run(int n) {
    Output o;
    for (int i = 0; i < n; ++i) o = cycle();
    return o;
  }
  Output command(Command c, Vec2 q = {}, float D = 0.0f) {
    const CommandFrame f{static_cast<uint16_t>(c), q, D};
    return cycle(&f);
  }
};

// Cycles of a check: ceil((kSamples + 1) / slice).
inline int check_cycles(const Params& p) {
  return (AdmissionChecker::kSamples + 1 + p.check_samples_per_cycle - 1) / p.check_samples_per_cycle;
}

}  // namespace ftsmc::motion::testing
