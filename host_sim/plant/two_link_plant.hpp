// The true two-link plant of the paper's section 4, for simulation only.
//
// Written independently of firmware/src/model.cpp (in double) so that the
// two implementations check each other (tests/unit/plant_test.cpp); its
// parameters come from the same source as the controller's
// (ftsmc::kPaperTrueModel). Integrated with classic RK4 and fixed sub-steps;
// the torque is held constant over one step(dt, u) call (zero-order hold).
#pragma once

#include <array>
#include <cstdint>

#include "ftsmc/model.hpp"

namespace ftsmc::plant {

using Vec2d = std::array<double, 2>;

class TwoLinkPlant {
 public:
  struct Params {
    double m1_kg = 0.5;
    double m2_kg = 0.8;
    double l1_m = 1.0;
    double l2_m = 0.8;
    double g_mps2 = 9.81;
    bool disturbance = true;      // the paper's u_d(t)
    uint32_t substeps = 10;       // RK4 steps per step() call
    // Viscous friction at each joint [N m s/rad]; 0 in the paper.
    double friction_Nms = 0.0;
    // u_d(t)_i = ud_amp_Nm[i] sin(t + ud_phase_rad[i]); the paper's values.
    // The study (host_sim/study) draws both per Monte Carlo run.
    double ud_amp_Nm[2] = {0.3, 0.2};
    double ud_phase_rad[2] = {3.14159265358979323846 / 6.0, 3.14159265358979323846 / 3.0};

    static Params from(const TwoLinkParams& p, bool disturbance = true);
  };

  struct State {
    Vec2d q_rad{0.0, 0.0};
    Vec2d dq_radps{0.0, 0.0};
    double t_s = 0.0;
  };

  // The paper's initial state: theta = 70 deg, phi = 50 deg,
  // dtheta = 20 deg/s, dphi = -20 deg/s.
  static State paper_initial_state();

  TwoLinkPlant(const Params& p, const State& s) : p_(p), s_(s) {}

  // Advances by dt_s with the torque u_Nm held constant.
  void step(double dt_s, const Vec2d& u_Nm);

  const State& state() const { return s_; }
  const Params& params() const { return p_; }
  void set_state(const State& s) { s_ = s; }

  // The model terms at a state, in double.
  struct Terms {
    double M11, M12, M22;
    Vec2d Cdq;
    Vec2d G;
  };
  Terms terms(const Vec2d& q, const Vec2d& dq) const;

  // The disturbance u_d(t) = [A1 sin(t + p1), A2 sin(t + p2)], the paper's
  // [0.3 sin(t + pi/6), 0.2 sin(t + pi/3)] by default (Params::ud_*);
  // zero when Params::disturbance is false.
  Vec2d disturbance(double t_s) const;

  // qdd = M^-1 (u + u_d - C dq - G - friction dq).
  Vec2d acceleration(double t_s, const Vec2d& q, const Vec2d& dq, const Vec2d& u_Nm) const;

  double energy_J() const;  // kinetic + potential

 private:
  // acceleration() with u_d given (step() computes it once per distinct time).
  Vec2d acceleration_with(const Vec2d& ud, const Vec2d& q, const Vec2d& dq, const Vec2d& u_Nm) const;

  Params p_;
  State s_;
};

// Bit-for-bit equality (not ==: -0.0 == 0.0, NaN != NaN): where a cached or
// precomputed result may stand in for a fresh computation only for the very
// same input bits (step()'s u_d cache, DriveSim::speculate).
bool same_bits(double a, double b);
bool same_bits(const Vec2d& a, const Vec2d& b);
bool same_bits(const TwoLinkPlant::State& a, const TwoLinkPlant::State& b);

}  // namespace ftsmc::plant
