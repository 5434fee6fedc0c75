// In-process closed loop: the firmware law (float) sampled at a fixed rate
// with zero-order hold against the true plant (double, RK4 sub-steps).
//
// Sample convention, shared with the CAN rig (ftsmc-drive-sim +
// ftsmc-controller) so that the two can be compared value for value:
//   t_k = k dt                      plant time (double)
//   y_k = sense(x(t_k))             feedback sampled at SYNC k
//   u_k = step(float(k) * dt_f, y_k) controller; armed on y_0
//   over [t_k, t_{k+1}] the plant sees u_{k - delay} (zero for k < delay)
// With --wire, y_k and u go through the bus's integer units
// (ftsmc/wire_units.hpp, plant/drive_io.hpp); over CAN the delay is 1.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ftsmc/baselines.hpp"
#include "ftsmc/law.hpp"
#include "ftsmc/motion/limits.hpp"
#include "ftsmc/motion/supervisor.hpp"
#include "ftsmc/wire_units.hpp"
#include "script.hpp"
#include "trajectory.hpp"
#include "two_link_plant.hpp"

namespace ftsmc::sim {

struct Config {
  law::Params law = law::kPaperParams;
  plant::TwoLinkPlant::Params plant = plant::TwoLinkPlant::Params::from(kPaperTrueModel);
  plant::TwoLinkPlant::State x0 = plant::TwoLinkPlant::paper_initial_state();
  double rate_hz = 1000.0;
  uint32_t delay_samples = 0;
  double duration_s = 10.0;
  bool wire = false;               // quantize feedback and torque as the bus does
  WireUnits wire_units = kDefaultWireUnits;
  uint32_t encoder_cpr = 0;        // >0: quantize position like an encoder (without --wire)
  // The MCU images' float plant (float_plant.hpp) instead of the double one:
  // the host run that the control-task image must match bit for bit on the
  // host (docs/mcu.md). Needs an integer rate_hz and no friction.
  bool float_plant = false;

  // Which controller runs (ftsmc-sim --law). The baselines take their
  // nominal model and error limit from `law` (one source: the same M0 for
  // every controller; run() copies law.nominal and law.max_abs_error_rad
  // into them), NTSMC also K, beta, eps and v.
  baselines::Kind controller = baselines::Kind::kFtsmc;
  baselines::CtcPdParams ctc = baselines::kDefaultCtcPd;
  baselines::BlSmcParams bl = baselines::kDefaultBlSmc;

  // Actuator saturation: the plant sees clamp(u, -limit, limit) per joint;
  // 0 = none. The same for every controller (a fair comparison).
  double torque_limit_Nm = 0.0;
  // Gaussian measurement noise added to the true q and dq before any
  // quantization (standard deviations; 0 = none), from its own seeded stream.
  double noise_q_rad = 0.0;
  double noise_dq_radps = 0.0;
  uint64_t noise_seed = 1;

  // Service mode (ftsmc-sim --script; the paper's law only, integer
  // rate_hz): the cycle is the control task's service step
  // (task/service_step.hpp) on a ControlConfig with this law, these limits
  // and the rate; the supervisor arms on the start pose and holds, and each
  // command of the script reaches it at its cycle through the controller's
  // object dictionary, as an SDO write would. nullptr: the compiled-in
  // reference from t = 0.
  const Script* script = nullptr;
  motion::Limits motion_limits = motion::kDefaultLimits;
  // > 0: run exactly this many samples (a script's end line) instead of
  // duration_s.
  uint32_t samples = 0;
};

// The law's Params as run() uses them: c.law with period_s = 1 / rate_hz
// (in float, as the control task computes its period) when delay
// compensation is on, so that the rate is the one source of the period.
law::Params loop_law(const Config& c);

// The baseline parameters a Config runs with (nominal model, error limit
// and, for NTSMC, K, beta, eps and v taken from c.law).
baselines::CtcPdParams ctc_params(const Config& c);
baselines::BlSmcParams bl_params(const Config& c);
baselines::NtsmcParams ntsmc_params(const Config& c);
// The switching gain of the controller (v, or BL-SMC's k); 0 for CTC-PD,
// which has none (its sliding_bound_ok is false).
double switching_gain(const Config& c);
// validate() of the controller that c runs, as a message ("" when valid)
// and the flag to blame.
std::string validate_controller(const Config& c, std::string& flag);

struct Sample {
  double t_s;
  plant::Vec2d q_rad, dq_radps;    // true plant state at t_k
  law::Measurement y;              // what the controller received at t_k
  Vec2 qd_rad, dqd_radps;          // reference at t_k
  Vec2 u_cmd_Nm;                   // u_k computed from y_k
  Vec2 u_applied_Nm;               // torque the plant sees over [t_k, t_{k+1}]
  Vec2 s;                          // sliding variable of the active phase
  law::Phase phase;
  law::Fault fault;
  plant::Vec2d minv_d;             // M0^-1 d at t_k (true plant, applied torque)
  // Service mode: the supervisor's output of this cycle and the command it
  // took (controlword, 0: none).
  motion::MotionState motion_state = motion::MotionState::kIdle;
  float time_to_tf_s = 0.0f;
  uint16_t command = 0;
  motion::CommandRefusal refusal = motion::CommandRefusal::kNone;
  motion::MoveRefusal move_refusal = motion::MoveRefusal::kNone;
};

// What became of a script command (service mode): its answer as the
// controller's SDO server gives it (0: accepted, else the abort code) and
// the cycle that decided it. A move is answered when its torque check ends;
// a later write before that supersedes its answer (answered false), as a
// new SDO request does on the bus.
struct CommandOutcome {
  int line = 0;
  uint32_t k = 0;
  std::string text;  // format_command()
  bool answered = false;
  uint32_t k_answer = 0;
  uint32_t abort = 0;
};

// Tracking figures (trajectory.hpp, on the true plant state) plus what only
// the simulator can know: the true M0^-1 d and so Theorem 2's bound.
struct Summary : Tracking {
  double max_minv_d[2] = {0, 0};   // largest |M0^-1 d| per joint along the run
  double max_minv_d_after_T[2] = {0, 0};  // the same over t > T (after the reaching phase)
  bool sliding_bound_ok = false;   // v > max(max_minv_d)
  uint32_t samples = 0;
  uint32_t first_fault_sample = 0;
  law::Fault first_fault = law::Fault::kNone;
  bool plant_ok = true;            // false: the float plant's solve2() rejected M(q) (the run stopped there)
  // Service mode: every script command's outcome, and whether a stop ended
  // the run (before the sample of its cycle, as on the bus).
  std::vector<CommandOutcome> outcomes;
  bool stopped = false;
};

// Runs the loop; `on_sample` (may be empty) sees every sample.
Summary run(const Config& c, const std::function<void(const Sample&)>& on_sample);

// Picks v from the uncertainty seen along the trajectory (docs/paper-reproduction.md, section 2, "Picking v"):
// Theorem 2 needs v > ||M0^-1 d||max, and d itself depends on v through the
// accelerations the law commands. Iterates v <- margin * max|M0^-1 d| from
// the configured v until the run meets v >= margin * max|M0^-1 d|
// (at most `max_iter` runs). Returns the v found (or the last tried) and
// the number of runs; `ok` tells whether the margin was met.
struct VPick {
  float v = 0.0f;
  int runs = 0;
  bool ok = false;
  double max_minv_d = 0.0;
};
VPick pick_v(const Config& c, double margin, int max_iter = 12);

std::string summary_json(const Config& c, const Summary& s);

}  // namespace ftsmc::sim
