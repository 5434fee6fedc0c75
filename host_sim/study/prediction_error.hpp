// The delay compensation's one-period prediction error along closed-loop
// runs, against the torque it compensates (ftsmc-study prediction;
// docs/study.md, "Why the compensated law loses").
//
// For every sample k of a run with one period of delay and --delay-comp 1,
// the law's own prediction (law::predict: the measurement y_k, the torque
// its history holds for [t_k, t_k+1], the nominal model) is set against the
// true plant state at t_k+1: e_k = |dq_pred - dq(t_k+1)| (max over the
// joints). The part the model mismatch explains is
// m_k = h |(M(q)^-1 - M0(q)^-1) u|, from the true and the nominal plant's
// accelerations for the same state with and without u (the terms in C, G
// and u_d cancel). Both are binned by |u| (max over the joints).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "closed_loop.hpp"

namespace ftsmc::study {

struct PredictionBin {
  double u_lo_Nm = 0.0, u_hi_Nm = 0.0;
  uint64_t n = 0;
  double median_err_radps = 0.0;    // median e_k
  double p95_err_radps = 0.0;       // 95th percentile of e_k
  double median_model_radps = 0.0;  // median m_k
  // What the model term leaves: r_k = max_j |e_kj - m_kj| with the signs
  // kept per joint (e_kj = dq_pred - dq(t_k+1), m_kj = h ((M0^-1 - M^-1) u)_j).
  // Without u_d and quantization it is the scheme's remainder, at most
  // J_k h^2 / 2 with J_k the true acceleration's rate of change over the
  // period (u held; estimated as 1.5 x its secant, as the law's unit test
  // does) plus 4 ulp of |dq| (the float state).
  double max_residual_radps = 0.0;
  uint64_t residual_over_bound = 0;  // samples with r_k above that bound
};

// The bins' upper edges [N m]; the last bin is open.
extern const double kPredictionBinEdges_Nm[6];

// Runs c (which must have delay_samples = 1 and law.delay_periods = 1) and
// bins its samples over t > 0.
std::vector<PredictionBin> prediction_error(const sim::Config& c);

}  // namespace ftsmc::study
