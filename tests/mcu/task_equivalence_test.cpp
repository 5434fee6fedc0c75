// The control-task image's code (ControlTask + the on-target drive model
// over the in-memory bus, toolchain/target/task_scenario.hpp), run on the
// host, against ftsmc-sim's loop with the same float plant, one sample of
// delay and the wire units (ftsmc-sim --plant float --delay-samples 1
// --wire): every cycle's measurement and torque bit for bit, and the
// printed-parameter case faulting at the same cycle. With mcu_checks.py's
// host-vs-target comparison this ties the target's run to ftsmc-sim.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "closed_loop.hpp"
#include "ftsmc/hal/clock.hpp"
#include "task_scenario.hpp"

using namespace ftsmc;

namespace {

struct Row {
  law::Measurement m;
  Vec2 u;
};

struct Recorder {
  std::vector<Row> rows;
  void enter() {}
  void on_cycle(const CycleRecord& r) { rows.push_back(Row{r.m, r.torque_Nm}); }
};

std::vector<Row> run_task(const ControlConfig& cfg, mcu::TaskSummary& s) {
  Recorder rec;
  hal::ManualClock clock;
  s = mcu::run_task_case(
      cfg, clock,
      [&clock](uint64_t d) { clock.set_us(d > clock.now_us() ? d : clock.now_us() + 1u); },
      static_cast<mcu::NullMeter*>(nullptr), &rec);
  return rec.rows;
}

std::vector<sim::Sample> run_sim(const ControlConfig& cfg, sim::Summary& s) {
  sim::Config c;
  c.law = cfg.law;
  c.rate_hz = cfg.rate_hz;
  c.delay_samples = 1;
  c.wire = true;
  c.float_plant = true;
  c.duration_s = 10.0;
  std::vector<sim::Sample> out;
  s = sim::run(c, [&out](const sim::Sample& x) { out.push_back(x); });
  return out;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(TaskImageOnHost, BusTuningIsBitIdenticalToFtsmcSimWithTheFloatPlantDelayOneAndWire) {
  const ControlConfig cfg = mcu::task_bus_config();
  mcu::TaskSummary ts;
  const std::vector<Row> task = run_task(cfg, ts);
  sim::Summary ss;
  const std::vector<sim::Sample> sim = run_sim(cfg, ss);
  ASSERT_EQ(ts.fault.fault, TaskFault::kNone);
  EXPECT_EQ(mcu::task_exit_status(ts, cfg), 0);
  ASSERT_EQ(task.size(), 10001u);
  ASSERT_EQ(sim.size(), task.size());
  EXPECT_TRUE(ss.plant_ok);
  for (size_t k = 0; k < task.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      ASSERT_TRUE(same_bits(task[k].m.q_rad[i], sim[k].y.q_rad[i])) << "k=" << k << " q" << i;
      ASSERT_TRUE(same_bits(task[k].m.dq_radps[i], sim[k].y.dq_radps[i])) << "k=" << k << " dq" << i;
      ASSERT_TRUE(same_bits(task[k].u[i], sim[k].u_cmd_Nm[i])) << "k=" << k << " u" << i;
    }
  }
}

TEST(TaskImageOnHost, PrintedParametersFaultAtTheSameCycleAsFtsmcSim) {
  const ControlConfig cfg = mcu::task_paper_config();
  mcu::TaskSummary ts;
  const std::vector<Row> task = run_task(cfg, ts);
  sim::Summary ss;
  run_sim(cfg, ss);
  ASSERT_EQ(ts.fault.fault, TaskFault::kLawFault);
  EXPECT_EQ(ts.fault.detail, static_cast<uint32_t>(law::Fault::kErrorOutOfRange));
  EXPECT_EQ(ss.first_fault, law::Fault::kErrorOutOfRange);
  EXPECT_EQ(ts.fault.cycle, ss.first_fault_sample);
  // Every cycle before it was completed and reported.
  EXPECT_EQ(task.size(), ss.first_fault_sample);
}

TEST(TaskImageOnHost, FloatPlantDiffersFromTheDoublePlantOnlyByRounding) {
  // What --plant float costs against the reference plant: the same bus
  // tuning, delay 1, wire. A figure with a bound, not an identity: the two
  // integrate the same ODE in different precisions (docs/mcu.md).
  sim::Config c;
  c.law = mcu::task_bus_config().law;
  c.delay_samples = 1;
  c.wire = true;
  sim::Summary d = sim::run(c, {});
  c.float_plant = true;
  sim::Summary f = sim::run(c, {});
  ASSERT_EQ(d.first_fault, law::Fault::kNone);
  ASSERT_EQ(f.first_fault, law::Fault::kNone);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(f.e_tf[i], d.e_tf[i], 2e-5) << i;  // measured 7e-7, 5e-6
  }
  EXPECT_NEAR(f.max_abs_u, d.max_abs_u, 2e-4 * d.max_abs_u);  // measured 5e-5 relative
}
