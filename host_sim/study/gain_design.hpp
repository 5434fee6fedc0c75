// Gain design over a mass interval.
//
// Theorem 2 needs v > ||M0^-1 d|| with the lumped uncertainty (3)
//   d = u_d - (M - M0) qdd - (C - C0) dq - (G - G0).
// M, C dq and G are linear in (m1, m2) (model.hpp: every term is a mass
// times a function of q, dq), so at a fixed state (q, dq, qdd) each
// component of M0^-1 d is affine in (m1, m2, u_d). |affine| is convex and
// the maximum of a convex function over a box is at a vertex: over the mass
// box x the u_d box, the four mass vertices are the exact worst case, and
// the u_d part is |a_i| + sum_j |(M0^-1)_ij| U_j in closed form.
//
// The state is the ideal sliding motion the law enforces, not only the
// reference: with S1 = 0 from t = 0 (alpha(0) = -sigma(0), docs/paper-reproduction.md, section 1)
// each joint's error obeys (tf - t) e' + n (1 - e^{-e}) + alpha(t) = 0,
// independent of the masses and of v; after T it is
// e = ln(1 + b (tf - t)^n) (9); after tf, e = 0 (the reference). So d does
// not depend on v here and no iteration is needed (unlike pick_v, which
// measures the sampled loop, where d depends on v through the commanded
// accelerations). What the vertex argument does NOT cover, and the margin
// must: the sampled loop's departure from the ideal motion (boundary layer,
// delay, noise), and initial states other than x0 (the motion depends on
// x0 nonlinearly; a spread of x0 is checked on the box's corners and centre,
// which is not a proof). The Monte Carlo measures how much margin that takes.
#pragma once

#include "ftsmc/law.hpp"
#include "monte_carlo.hpp"
#include "two_link_plant.hpp"

namespace ftsmc::study {

struct DesignInput {
  law::Params law = law::kPaperParams;  // n, T, tf and the nominal model
  Interval m1_kg{0.5, 0.5};
  Interval m2_kg{0.8, 0.8};
  double ud_bound_Nm[2] = {0.3, 0.2};   // |u_d,i| <= ud_bound_Nm[i]
  plant::TwoLinkPlant::State x0 = plant::TwoLinkPlant::paper_initial_state();
  double q0_spread_rad = 0.0;           // > 0: also the corners of x0 +- spread
  double dq0_spread_radps = 0.0;
  double margin = 1.2;                  // v = margin x bound, rounded up to 0.5
  double duration_s = 10.0;
  double step_s = 1e-3;                 // evaluation step along the motion
  double torque_limit_Nm = 0.0;         // > 0: warn when the ideal motion needs more (Remark 3)
  int grid = 0;                         // > 1: also an N x N mass grid (cross-check of the vertices)
};

struct DesignResult {
  double bound[2] = {0, 0};   // max over t, masses, u_d, x0 of |(M0^-1 d)_i| [rad/s^2]
  double v_bound = 0;         // max(bound): Theorem 2 needs v above it
  double v = 0;               // the designed v
  double margin = 0;          // v / v_bound
  double worst_t_s = 0, worst_m1 = 0, worst_m2 = 0;
  int worst_joint = 0;
  double grid_max = 0;        // max over the grid (and x0 set); <= v_bound if the vertices are the worst
  double peak_torque_Nm = 0;  // max |u| the true plant needs along the ideal motion (worst mass, u_d)
  double peak_torque_t_s = 0;
  bool torque_warning = false;
  int motions = 0;            // ideal motions evaluated (x0 set)
};

DesignResult design(const DesignInput& in);

// True when v meets the bound of the design (v > v_bound).
inline bool meets_bound(const DesignResult& r, double v) { return v > r.v_bound; }

}  // namespace ftsmc::study
