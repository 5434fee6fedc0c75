// What ftsmc-sim and ftsmc-controller both report about a run: the CSV
// trajectory format and the tracking figures of the summary, computed by
// one piece of code so that the two tools' outputs compare field by field.
#pragma once

#include <cstdint>
#include <string>

#include "ftsmc/law.hpp"

namespace ftsmc::sim {

constexpr const char* kCsvHeader = "t,q1,q2,dq1,dq2,qd1,qd2,dqd1,dqd2,u1,u2,s1,s2,phase\n";

// One CSV row: the controller's view of sample t_s (measured q, dq; the
// reference; the commanded torque; the sliding variable; the phase code).
// %.9g round-trips a float exactly.
void append_csv_row(std::string& csv, double t_s, const law::Measurement& y, const RefSample& r,
                    const Vec2& u_Nm, const Vec2& s, law::Phase phase);

// Service mode (ftsmc-sim --script, ftsmc-controller --service): the same
// columns and the supervisor's of the cycle: its statusword
// (motion::MotionState), the time left to tf [s], the command it took
// (controlword, 0: none) and this cycle's refusal (motion::CommandRefusal,
// motion::MoveRefusal; an admission's verdict in the cycle that ends it).
constexpr const char* kServiceCsvHeader =
    "t,q1,q2,dq1,dq2,qd1,qd2,dqd1,dqd2,u1,u2,s1,s2,phase,state,time_to_tf,command,refusal,move_refusal\n";
struct ServiceColumns {
  uint8_t state = 0;
  float time_to_tf_s = 0.0f;
  uint16_t command = 0;
  uint8_t refusal = 0;
  uint8_t move_refusal = 0;
};
void append_service_csv_row(std::string& csv, double t_s, const law::Measurement& y, const RefSample& r,
                            const Vec2& u_Nm, const Vec2& s, law::Phase phase, const ServiceColumns& m);

// Tracking figures of a run.
struct Tracking {
  double e_tf[2] = {0, 0};         // q - q_d at the sample t = tf
  double de_tf[2] = {0, 0};
  double max_abs_e_after_tf = 0;
  double max_abs_de_after_tf = 0;
  double rms_e_after_tf = 0;
  double max_abs_u = 0;
  double u_jump_at_tf = 0;         // max-norm of u(first NTSMC sample) - u(last TVSMC sample)
  double max_du_elsewhere = 0;     // largest per-sample change of u outside the first 0.1 s and the tf step
  double max_abs_s[2] = {0, 0};    // largest |S| per joint (S1 up to tf, S2 after)
  double frac_in_boundary_layer = 0;  // share of samples with |S| <= 10 eps on both joints
};

// Accumulates Tracking sample by sample.
class TrackingStats {
 public:
  TrackingStats(const law::Params& p, double rate_hz);
  // Sample k at t_s: errors, commanded torque, sliding variable, phase.
  void add(uint32_t k, double t_s, const double (&e)[2], const double (&de)[2], const Vec2& u_Nm,
           const Vec2& s, law::Phase phase);
  // The figures so far (rms and the boundary-layer share need the counts).
  Tracking result() const;

 private:
  Tracking t_;
  uint32_t k_tf_;
  double tf_s_;
  double layer_;
  double sum_e2_ = 0;
  uint32_t n_ = 0, n_after_ = 0, n_in_layer_ = 0;
  Vec2 u_prev_;
  law::Phase prev_phase_ = law::Phase::kDisarmed;
  bool have_prev_ = false;
};

// The tracking part of a summary JSON: "key": value lines, each ending in
// ",\n", two spaces of indent.
std::string tracking_json(const Tracking& t);

}  // namespace ftsmc::sim
