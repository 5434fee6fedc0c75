// The true two-link plant in FLOAT, for the MCU images (Cortex-M4F has a
// single-precision FPU; a double plant would pull in the software double
// helpers __aeabi_d*, which the images' symbol checks forbid) and for the
// host runs that must match them bit for bit (ftsmc-sim --plant float, the
// host builds of the images).
//
// The dynamics are the firmware's terms() and solve2() with the true masses
// (kPaperTrueModel), the paper's disturbance u_d(t), classic RK4 with
// sub-steps and the torque held over one control period. The double plant
// (two_link_plant.hpp) stays the reference of the host simulators; the two
// differ by float rounding only (docs/mcu.md, "The control task on the target").
//
// Portable: no heap, float only, no libm trig (ftsmc::sin_cos).
#pragma once

#include <cstdint>

#include "ftsmc/math.hpp"
#include "ftsmc/model.hpp"
#include "ftsmc/wire_units.hpp"

namespace ftsmc::plant {

struct FloatPlantState {
  Vec2 q_rad;
  Vec2 dq_radps;
};

// The paper's initial state: theta = 70 deg, phi = 50 deg, dtheta = 20 deg/s,
// dphi = -20 deg/s.
FloatPlantState float_paper_initial_state();

// One interval [t0, t0 + dt] of RK4 with `substeps` sub-steps, u held.
// Returns false if M(q) was rejected by solve2() (x is then partly advanced).
bool float_plant_step(const TwoLinkParams& p, bool disturbance, FloatPlantState& x, float t0_s,
                      float dt_s, uint32_t substeps, const Vec2& u_Nm);

// The plant on a fixed control grid: period k covers [k/rate, (k+1)/rate]
// (k / rate is correctly rounded: t = T and t = tf are hit exactly).
class FloatPlant {
 public:
  FloatPlant(const TwoLinkParams& p, bool disturbance, uint32_t substeps, uint32_t rate_hz,
             const FloatPlantState& x0)
      : p_(p), dist_(disturbance), substeps_(substeps == 0 ? 1 : substeps),
        rate_(static_cast<float>(rate_hz == 0 ? 1 : rate_hz)), x0_(x0), x_(x0) {}

  // Advances one control period with u held. False: M(q) rejected.
  bool step(const Vec2& u_Nm) {
    const float t0 = static_cast<float>(steps_) / rate_;
    ++steps_;
    return float_plant_step(p_, dist_, x_, t0, 1.0f / rate_, substeps_, u_Nm);
  }
  void reset() {
    x_ = x0_;
    steps_ = 0;
  }
  const FloatPlantState& state() const { return x_; }
  uint32_t steps() const { return steps_; }

 private:
  TwoLinkParams p_;
  bool dist_;
  uint32_t substeps_;
  float rate_;
  FloatPlantState x0_;
  FloatPlantState x_;
  uint32_t steps_ = 0;
};

// The drive's sampling in float: nearest count / velocity LSB, saturated
// to int32 (roundf is exact on both libms: the same integers on both ISAs).
int32_t encoder_counts_f(float q_rad, const WireUnits& w);
int32_t velocity_raw_f(float dq_radps, const WireUnits& w);
inline float torque_from_raw_f(int16_t raw, const WireUnits& w) {
  return static_cast<float>(raw) * w.torque_lsb_Nm;
}

}  // namespace ftsmc::plant
