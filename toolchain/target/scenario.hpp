// The paper's closed-loop scenario, portable: built into the MCU image
// (toolchain/CMakeLists.txt) and into a host executable
// (tests/mcu/ftsmc-mcu-scenario-host) so that the same float code runs on
// two ISAs and the summaries can be compared (tests/mcu/mcu_checks.py scenario).
//
// Firmware rules apply: no heap, no exceptions, float only.
//
// Controller: ftsmc::law::arm/step with kPaperParams and PaperReference,
// sampled every dt with zero-order hold on the torque.
// Plant: a FLOAT model of the true arm (kPaperTrueModel) built from the
// firmware's ftsmc::terms() and solve2(), the paper's disturbance
// u_d = [0.3 sin(t + pi/6), 0.2 sin(t + pi/3)], classic RK4 with sub-steps.
#pragma once

#include <cstdint>

#include "float_plant.hpp"
#include "ftsmc/law.hpp"

#ifndef FTSMC_SCENARIO_DURATION_S
#define FTSMC_SCENARIO_DURATION_S 10.0f
#endif

namespace ftsmc {
namespace mcu {

struct ScenarioConfig {
  law::Params params = law::kPaperParams;
  uint32_t steps = static_cast<uint32_t>(FTSMC_SCENARIO_DURATION_S * 1000.0f + 0.5f);
  float dt_s = 1e-3f;        // controller period, 1 kHz
  uint32_t substeps = 10;    // RK4 sub-steps per controller period
  bool disturbance = true;   // the paper's u_d(t)
  // Periods between the feedback a torque is computed from and the period
  // the plant applies it in (0 = at once; 1 as over the bus: the plant holds
  // the previous period's command, zero before the first). At most
  // law::kMaxDelayPeriods.
  uint32_t delay_samples = 0;
};

struct Summary {
  float v = 0.0f;                // the switching gain of this case
  uint32_t steps = 0;            // controller steps completed without fault
  uint32_t fault_step = 0;       // step index of the fault (if any)
  law::Fault fault = law::Fault::kNone;
  bool plant_ok = true;          // false if solve2() rejected M(q)
  float t_final_s = 0.0f;
  Vec2 e_tf;                     // q~ at t = tf (the sample at t == tf)
  Vec2 de_tf;                    // dq~ at t = tf
  Vec2 max_abs_e_after_tf;       // max |q~| over t > tf
  Vec2 max_abs_de_after_tf;      // max |dq~| over t > tf
  Vec2 max_abs_u;                // max |u| over the run
  Vec2 sum_sq_u;                 // sum of u^2 dt (a trajectory fingerprint)
  Vec2 e_final;                  // q~ at the last sample
  Vec2 q_final;                  // plant state at the end
  Vec2 dq_final;
};

// One controller period of the float plant: RK4 with `substeps` sub-steps,
// the torque held constant. Returns false if M(q) was rejected by solve2().
// The float plant (host_sim/plant/float_plant.hpp).
using PlantState = plant::FloatPlantState;
bool plant_step(const TwoLinkParams& p, bool disturbance, PlantState& x, float t0_s, float dt_s,
                uint32_t substeps, const Vec2& u_Nm);

// The paper's initial state: theta = 70 deg, phi = 50 deg, dtheta = 20 deg/s,
// dphi = -20 deg/s.
PlantState paper_initial_state();

Summary run_scenario(const ScenarioConfig& cfg);

// The two cases the image runs (docs/mcu.md, "The scenario"):
//  * "paper":   kPaperParams as printed (v = 5). v does not meet Theorem 2's
//               bound max ||M0^-1 d|| (about 15 rad/s^2 along this run), the
//               error leaves the sliding surface and the law's range check
//               faults (error_out_of_range at step 2529, as the host's double
//               simulator ftsmc-sim). Reported, expected, compared.
//  * "recommended": v = 19.5 > the bound (ftsmc-sim --pick-v 1.2), bumpless
//               NTSMC layer, sampling-aware TVSMC layer (layer_dt = 1 ms): must
//               complete without fault; the image's exit status is this case's.
//  * "recommended_dc": the recommended case with one period of delay
//               between the law and the plant, as over the bus, and the law's
//               delay compensation for it (delay_periods = 1, period = dt):
//               the compensated step on the target. Reported and compared
//               bit for bit; its fault, if any, is part of the summary, and its
//               error fields are the law's view (the predicted error, law::Command).
constexpr float kBoundedV = 19.5f;
ScenarioConfig paper_case();
ScenarioConfig bounded_v_case();
ScenarioConfig compensated_case();

// Output: one "key=value" line at a time through `put` (no newline in the
// string). Floats are printed with 9 significant digits by a float-only
// formatter (no printf of doubles) and, on a second "<key>.hex=" line, as
// their exact IEEE-754 bits, which the comparison script uses.
using LineSink = void (*)(const char* line, void* ctx);
// Writes "<name>.<key>=value" lines through `put`; floats also as
// "<name>.<key>.hex=<IEEE-754 bits>" (the comparison reads those).
class SummaryLines {
 public:
  SummaryLines(const char* name, LineSink put, void* ctx);
  void u32(const char* key, uint32_t v) const;
  void str(const char* key, const char* v) const;
  void f32(const char* key, float v) const;
  void vec(const char* key, const Vec2& v) const;  // key_0, key_1
  const char* prefix() const { return prefix_; }

 private:
  char prefix_[24] = {};
  LineSink put_;
  void* ctx_;
};

// Every key is prefixed "<name>." .
void write_summary(const char* name, const Summary& s, LineSink put, void* ctx);

// Runs the three cases and prints their summaries; returns the image's exit
// status (the recommended case's). The target's main and the host build
// call this, so both run exactly the same sequence.
int run_image_cases(LineSink put, void* ctx);

// Exit status of a run: 0 without fault, 1 + fault code otherwise, 20 when
// the plant model failed.
int exit_status(const Summary& s);

// Float-only number formatting, exposed for tests. Both write a NUL-terminated
// string into buf (at least 24 bytes) and return its length.
int format_float(float x, char* buf);
int format_u32(uint32_t x, char* buf);
int format_hex32(uint32_t x, char* buf);

}  // namespace mcu
}  // namespace ftsmc
